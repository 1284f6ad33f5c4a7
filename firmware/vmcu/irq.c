/*
 * The interrupt controller: IFSx/IECx/IPCx as the device tables lay them out, the CPU
 * priority from SR.IPL (and CORCON.IPL3), dispatch by priority then natural order, ISR entry
 * and exit (SR.IPL raised to the source's priority, restored as RETFIE does), held-off
 * windows, traps for vectors without an ISR, and the interrupt-storm (hang) detector.
 *
 * In the zero-time mode interrupts are taken only at Idle(): firmware code runs in zero
 * virtual time, so an interrupt that becomes pending while it runs is taken at the same
 * instant when it next sleeps. In the timed mode they are also taken at the firmware's
 * timing points (vmcu_irq_preempt, timing.c): an ISR then preempts the main loop or a
 * lower-priority ISR, with the entry and RETFIE cycles of the cost table, nesting unless
 * INTCON1.NSTDIS, and DISI holding priorities 1-6 off.
 */
#include <stdio.h>
#include <string.h>

#include "irq.h"
#include "vmcu.h"

extern void _DefaultInterrupt(void) __attribute__((weak));
extern void _MathError(void) __attribute__((weak));
extern void _AltMathError(void) __attribute__((weak));

#define HOLDS 8
#define STORM_LIMIT 10000u

typedef struct {
    void (*on_clear)(void *ctx);
    void *ctx;
    vmcu_time_t hold_t0[HOLDS], hold_t1[HOLDS];
    uint8_t nholds;
    vmcu_time_t storm_t;
    uint32_t storm_n;
} irq_state_t;

#define MAX_IRQS 64
#define MAX_WORDS VMCU_IRQ_WORDS

static const vmcu_irq_info_t *irqs;
static size_t nirqs;
static irq_state_t st[MAX_IRQS];
/* The distinct IFS/IEC register pairs, for the quick "anything pending?" test. */
static uint16_t ifs_addr[MAX_WORDS], iec_addr[MAX_WORDS];
static unsigned nwords;
/* Source index of each IFS bit (-1: none), so only pending bits are looked at. */
static int8_t source_of[MAX_WORDS][16];
static uint16_t sr_addr, corcon_addr, intcon1_addr;
uint16_t vmcu_irq_ifs_w[VMCU_IRQ_WORDS], vmcu_irq_iec_w[VMCU_IRQ_WORDS];
unsigned vmcu_irq_nholds;
#define SHADOW(w) (vmcu_sfr_shadow[w])
/* Each source's IPC word index (its priority is read on every dispatch decision). */
static uint16_t ipc_w[MAX_IRQS];

static unsigned priority_of(size_t i)
{
    return (SHADOW(ipc_w[i]) >> irqs[i].ipc_shift) & 7u;
}

static unsigned cpu_priority(void)
{
    unsigned ipl = (vmcu_reg_get(sr_addr) >> 5) & 7u;
    if (corcon_addr != 0 && (vmcu_reg_get(corcon_addr) & 0x0008u))
        ipl |= 8u;
    /* DISI holds priorities 1-6 off (7 still interrupts). */
    if (vmcu_disi_until > vmcu_now && ipl < 6u)
        ipl = 6u;
    return ipl;
}

unsigned vmcu_irq_cpu_priority(void)
{
    return cpu_priority();
}

static inline int held(size_t i)
{
    if (st[i].nholds == 0)
        return 0;
    for (unsigned k = 0; k < st[i].nholds; k++)
        if (st[i].hold_t0[k] <= vmcu_now && vmcu_now < st[i].hold_t1[k])
            return 1;
    return 0;
}

/* With nesting disabled (INTCON1.NSTDIS) SR.IPL is read-only (DS70046 section 6): a store
 * to it keeps the old priority, so a critical section written as "IPL = 7" does nothing on
 * such a device, as on the chip. The other SR bits are written. */
#define SR_IPL 0x00E0u
#define INTCON1_NSTDIS 0x8000u

static void sr_write(void *ctx, uint16_t addr, uint16_t old, uint16_t val)
{
    (void)ctx;
    if (intcon1_addr != 0 && (vmcu_reg_get(intcon1_addr) & INTCON1_NSTDIS) &&
        ((old ^ val) & SR_IPL))
        vmcu_reg_set(addr, (uint16_t)((val & ~SR_IPL) | (old & SR_IPL)));
}

static void ifs_write(void *ctx, uint16_t addr, uint16_t old, uint16_t val)
{
    (void)ctx;
    unsigned cleared = (uint16_t)(old & ~val);
    unsigned k = 0;
    while (k < nwords && ifs_addr[k] != addr)
        k++;
    while (cleared && k < nwords) {
        unsigned b = (unsigned)__builtin_ctz(cleared);
        cleared &= cleared - 1;
        int i = source_of[k][b];
        if (i >= 0 && st[i].on_clear)
            st[i].on_clear(st[i].ctx);
    }
}

void vmcu_irq_attach(void)
{
    const vmcu_device_tables_t *t = vmcu_device.tables;
    irqs = t->irqs;
    nirqs = t->nirqs < MAX_IRQS ? t->nirqs : MAX_IRQS;
    memset(st, 0, sizeof st);
    nwords = 0;
    for (unsigned k = 0; k < VMCU_IRQ_WORDS; k++)
        vmcu_irq_ifs_w[k] = vmcu_irq_iec_w[k] = VMCU_SFR_WORDS;
    for (size_t i = 0; i < nirqs; i++) {
        unsigned k;
        for (k = 0; k < nwords; k++)
            if (ifs_addr[k] == irqs[i].ifs)
                break;
        if (k == nwords && nwords < MAX_WORDS) {
            ifs_addr[nwords] = irqs[i].ifs;
            iec_addr[nwords] = irqs[i].iec;
            memset(source_of[nwords], -1, sizeof source_of[nwords]);
            vmcu_irq_ifs_w[nwords] = (uint16_t)((irqs[i].ifs >> 1) & (VMCU_SFR_WORDS - 1u));
            vmcu_irq_iec_w[nwords] = (uint16_t)((irqs[i].iec >> 1) & (VMCU_SFR_WORDS - 1u));
            nwords++;
            vmcu_reg_hooks_t h = {.write = ifs_write};
            vmcu_reg_hook(irqs[i].ifs, &h);
        }
        if (k < MAX_WORDS)
            source_of[k][irqs[i].ifs_bit & 15u] = (int8_t)i;
        ipc_w[i] = (uint16_t)((irqs[i].ipc >> 1) & (VMCU_SFR_WORDS - 1u));
        vmcu_sfr_irq_word(irqs[i].ifs);
        vmcu_sfr_irq_word(irqs[i].iec);
        vmcu_sfr_irq_word(irqs[i].ipc);
    }
    const vmcu_reg_info_t *sr = vmcu_reg_find("SR");
    const vmcu_reg_info_t *corcon = vmcu_reg_find("CORCON");
    const vmcu_reg_info_t *intcon1 = vmcu_reg_find("INTCON1");
    sr_addr = sr ? sr->addr : 0;
    corcon_addr = corcon ? corcon->addr : 0;
    intcon1_addr = intcon1 ? intcon1->addr : 0;
    if (sr_addr) {
        vmcu_sfr_irq_word(sr_addr);
        vmcu_reg_hooks_t h = {.write = sr_write};
        vmcu_reg_hook(sr_addr, &h);
    }
    if (corcon_addr)
        vmcu_sfr_irq_word(corcon_addr);
    if (intcon1_addr)
        vmcu_sfr_irq_word(intcon1_addr);
}

void vmcu_irq_reset(void)
{
    for (size_t i = 0; i < nirqs; i++) {
        st[i].nholds = 0;
        st[i].storm_n = 0;
        st[i].storm_t = 0;
    }
    vmcu_irq_nholds = 0;
}

int vmcu_irq_find(const char *name)
{
    char buf[32];
    size_t n = strlen(name);
    /* Accept the vector name too: "_U1RXInterrupt" -> "U1RX". */
    if (n > 10 && name[0] == '_' && strcmp(name + n - 9, "Interrupt") == 0 && n - 10 < sizeof buf) {
        memcpy(buf, name + 1, n - 10);
        buf[n - 10] = '\0';
        name = buf;
    }
    for (size_t i = 0; i < nirqs; i++)
        if (strcmp(irqs[i].name, name) == 0)
            return (int)i;
    return -1;
}

const char *vmcu_irq_name(int id)
{
    return (id >= 0 && (size_t)id < nirqs) ? irqs[id].name : "?";
}

void vmcu_irq_raise(int id)
{
    if (id >= 0 && (size_t)id < nirqs) {
        vmcu_reg_bits(irqs[id].ifs, (uint16_t)(1u << irqs[id].ifs_bit), 1);
        vmcu_timing_dirty();
    }
}

int vmcu_irq_flag(int id)
{
    if (id < 0 || (size_t)id >= nirqs)
        return 0;
    return (vmcu_reg_get(irqs[id].ifs) >> irqs[id].ifs_bit) & 1u;
}

void vmcu_irq_on_clear(int id, void (*fn)(void *ctx), void *ctx)
{
    if (id >= 0 && (size_t)id < nirqs) {
        st[id].on_clear = fn;
        st[id].ctx = ctx;
    }
}

int vmcu_irq_hold(int id, vmcu_time_t t0, vmcu_time_t t1)
{
    if (id < 0 || (size_t)id >= nirqs || t1 <= t0)
        return -1;
    irq_state_t *s = &st[id];
    /* Drop windows already over, then add. */
    unsigned k = 0;
    for (unsigned j = 0; j < s->nholds; j++)
        if (s->hold_t1[j] > vmcu_now) {
            s->hold_t0[k] = s->hold_t0[j];
            s->hold_t1[k] = s->hold_t1[j];
            k++;
        }
    vmcu_irq_nholds -= s->nholds - k;
    s->nholds = (uint8_t)k;
    if (s->nholds == HOLDS)
        return -1;
    s->hold_t0[s->nholds] = t0;
    s->hold_t1[s->nholds] = t1;
    s->nholds++;
    vmcu_irq_nholds++;
    vmcu_input_wake(t1); /* be there when the window closes */
    return 0;
}

uint64_t vmcu_irq_waking(void)
{
    uint64_t mask = 0;
    for (unsigned k = 0; k < nwords; k++) {
        unsigned p = SHADOW(vmcu_irq_ifs_w[k]) & SHADOW(vmcu_irq_iec_w[k]);
        while (p) {
            unsigned b = (unsigned)__builtin_ctz(p);
            p &= p - 1;
            int i = source_of[k][b];
            if (i >= 0 && priority_of((size_t)i) > 0 && !held((size_t)i))
                mask |= 1ull << i;
        }
    }
    return mask;
}

/* The highest-priority pending, enabled, unmasked, not held source; -1 if none. */
static int next_vector(unsigned cpu)
{
    int best = -1;
    unsigned best_p = cpu;
    for (unsigned k = 0; k < nwords; k++) {
        unsigned p = SHADOW(vmcu_irq_ifs_w[k]) & SHADOW(vmcu_irq_iec_w[k]);
        while (p) {
            unsigned b = (unsigned)__builtin_ctz(p);
            p &= p - 1;
            int i = source_of[k][b];
            if (i < 0)
                continue;
            unsigned pr = priority_of((size_t)i);
            /* Lower natural order wins a tie: keep the first found unless beaten. */
            if ((pr > best_p || (pr == best_p && best >= 0 && irqs[i].order < irqs[best].order)) &&
                !held((size_t)i)) {
                best = i;
                best_p = pr;
            }
        }
    }
    return best;
}

static void dispatch(int id)
{
    irq_state_t *s = &st[id];
    const vmcu_irq_info_t *q = &irqs[id];
    if (s->storm_t != vmcu_now) {
        s->storm_t = vmcu_now;
        s->storm_n = 0;
    }
    if (++s->storm_n >= STORM_LIMIT) {
        vmcu_event_t ev = {.type = VMCU_EV_HANG, .t = vmcu_now, .name = q->name,
                           .count = s->storm_n};
        vmcu_fatal(VMCU_EXIT_HANG, &ev);
        return;
    }
    void (*isr)(void) = q->isr ? q->isr : _DefaultInterrupt;
    if (isr == NULL) {
        /* XC16's default handler is a RESET instruction: the TRAP names the vector, then the
         * device resets (without a restart point, a C test of the models, the run ends). */
        vmcu_event_t ev = {.type = VMCU_EV_TRAP, .a = VMCU_TRAP_VECTOR, .t = vmcu_now,
                           .name = q->name};
        if (!vmcu_can_reset()) {
            vmcu_fatal(VMCU_EXIT_TRAP, &ev);
            return;
        }
        vmcu_out(&ev);
        fprintf(stderr, "vmcu: interrupt %s has no ISR: _DefaultInterrupt resets the device\n",
                q->name);
        vmcu_device_reset(VMCU_RESET_SWR, "no ISR: _DefaultInterrupt");
    }
    if (vmcu_timed)
        vmcu_advance_to(vmcu_now + vmcu_costs.entry);
    uint16_t sr = vmcu_reg_get(sr_addr);
    unsigned p = priority_of((size_t)id);
    /* NSTDIS: an ISR runs at priority 7, so nothing nests. */
    if (intcon1_addr != 0 && (vmcu_reg_get(intcon1_addr) & 0x8000u))
        p = 7u;
    vmcu_reg_set(sr_addr, (uint16_t)((sr & ~0x00E0u) | ((p & 7u) << 5)));
    vmcu_stats.isr_calls++;
    isr();
    vmcu_sfr_boundary(); /* the ISR's last register store, before RETFIE */
    if (vmcu_timed)
        vmcu_advance_to(vmcu_now + vmcu_costs.retfie);
    /* RETFIE restores SRL (IPL and the ALU flags); the upper byte stays as the ISR left it. */
    vmcu_reg_set(sr_addr, (uint16_t)((vmcu_reg_get(sr_addr) & 0xFF00u) | (sr & 0x00FFu)));
    vmcu_timing_dirty();
}

void vmcu_irq_preempt(void)
{
    while (vmcu_irq_any()) {
        int id = next_vector(cpu_priority());
        if (id < 0)
            return;
        vmcu_stats.preemptions++;
        dispatch(id);
    }
}

int vmcu_irq_dispatch(void)
{
    if (vmcu_irq_any() == 0)
        return 0;
    int n = 0;
    for (;;) {
        int id = next_vector(cpu_priority());
        if (id < 0)
            break;
        dispatch(id);
        n++;
    }
    return n;
}

/* ------------------------------------------------------------------ traps */

#define INTCON1_MATHERR 0x0010u
#define INTCON2_ALTIVT 0x8000u

/* The arithmetic (math) error trap (docs/vmcu.md "Traps"): the firmware's code divided by
 * zero (the point compiler's check in front of every host divide calls this instead of the
 * divide). INTCON1.MATHERR is set and the trap's handler runs at level 11, above every
 * interrupt: _MathError (_AltMathError with INTCON2.ALTIVT), else _DefaultInterrupt, else
 * XC16's default handler, a RESET. A handler that returns without clearing MATHERR would be
 * entered again at once, forever: that is a hang. */
__attribute__((used)) void vmcu_math_error(void)
{
    vmcu_sfr_boundary();
    if (intcon1_addr != 0)
        vmcu_reg_set(intcon1_addr, (uint16_t)(vmcu_reg_get(intcon1_addr) | INTCON1_MATHERR));
    const vmcu_reg_info_t *intcon2 = vmcu_reg_find("INTCON2");
    int alt = intcon2 != NULL && (vmcu_reg_get(intcon2->addr) & INTCON2_ALTIVT);
    void (*handler)(void) = alt ? _AltMathError : _MathError;
    if (handler == NULL)
        handler = _DefaultInterrupt;
    if (handler == NULL) {
        vmcu_event_t ev = {.type = VMCU_EV_TRAP, .a = VMCU_TRAP_VECTOR, .t = vmcu_now,
                           .name = "MathError"};
        if (!vmcu_can_reset()) {
            vmcu_fatal(VMCU_EXIT_TRAP, &ev);
            return;
        }
        vmcu_out(&ev);
        fprintf(stderr, "vmcu: math error trap (a division by zero) without a handler: "
                        "_DefaultInterrupt resets the device\n");
        vmcu_device_reset(VMCU_RESET_SWR, "math error trap: _DefaultInterrupt");
    }
    if (vmcu_timed)
        vmcu_advance_to(vmcu_now + vmcu_costs.entry);
    /* Level 11: the CPU priority is above 7, which CORCON.IPL3 says; SR.IPL reads 7. */
    uint16_t sr = vmcu_reg_get(sr_addr);
    uint16_t corcon = corcon_addr ? vmcu_reg_get(corcon_addr) : 0;
    vmcu_reg_set(sr_addr, (uint16_t)(sr | 0x00E0u));
    if (corcon_addr)
        vmcu_reg_set(corcon_addr, (uint16_t)(corcon | 0x0008u));
    vmcu_stats.isr_calls++;
    handler();
    vmcu_sfr_boundary();
    if (vmcu_timed)
        vmcu_advance_to(vmcu_now + vmcu_costs.retfie);
    vmcu_reg_set(sr_addr, (uint16_t)((vmcu_reg_get(sr_addr) & 0xFF00u) | (sr & 0x00FFu)));
    if (corcon_addr)
        vmcu_reg_set(corcon_addr,
                     (uint16_t)((vmcu_reg_get(corcon_addr) & ~0x0008u) | (corcon & 0x0008u)));
    if (intcon1_addr != 0 && (vmcu_reg_get(intcon1_addr) & INTCON1_MATHERR)) {
        vmcu_event_t ev = {.type = VMCU_EV_HANG, .t = vmcu_now,
                           .name = "MathError: the trap handler returned without clearing "
                                   "INTCON1.MATHERR (it is entered again, forever)",
                           .count = 1};
        vmcu_fatal(VMCU_EXIT_HANG, &ev);
    }
    vmcu_timing_dirty();
}
