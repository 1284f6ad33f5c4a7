/*
 * The SFR file: host storage for every register, and the synchronisation that turns plain
 * firmware loads and stores into model events.
 *
 * The firmware's register names are plain memory (include/<device>.h: an element of
 * vmcu_sfr_file), as on the chip. Its accesses to them reach the vmcu through the points the
 * point compiler wrote in front of every volatile load and store (tools/points.py,
 * points.c): vmcu_sfr_read(w) before a load of word w, vmcu_sfr_write(w) before a store or a
 * read-modify-write (the compiler's instrumentation names only the store of `REG |= x`, and
 * that instruction is one on the dsPIC30F too, never torn). A read first brings the register
 * up to the current virtual time (TMR2, POSCNT, ADCBUFx, PORTx ...); a write is remembered and
 * committed at the next point — by then the store has happened — where the masks are
 * applied and the register's model runs. So each access is known exactly: no shadow
 * comparison of registers the firmware may or may not have stored to. A FIFO read
 * (UxRXREG, ICxBUF) pops at once (the load still reads what it came for), a
 * transmit-register store (UxTXREG) is pushed at the next point, one push per store, also of
 * the same byte twice. ISR exit and Idle() commit too.
 */
#include <stdio.h>
#include <string.h>

#include "vmcu.h"
#include "vmcu_sfr.h"

#define WORD(addr) (((unsigned)(addr) >> 1) & (VMCU_SFR_WORDS - 1u))

/* One word more than the SFR space: the sentinel, never a register. */
__attribute__((used, externally_visible)) uint16_t vmcu_sfr_mem[VMCU_SFR_WORDS + 1u]; /* firmware */
uint16_t vmcu_sfr_shadow[VMCU_SFR_WORDS + 1u]; /* what the models last saw */
/* The firmware's name for the same storage (include/vmcu_sfr.h), volatile there. */
__asm__(".globl vmcu_sfr_file\n\t.hidden vmcu_sfr_file\n\t.set vmcu_sfr_file, vmcu_sfr_mem");
#define mem vmcu_sfr_mem
#define shadow vmcu_sfr_shadow
static const vmcu_reg_info_t *info[VMCU_SFR_WORDS];
static vmcu_reg_hooks_t hooks[VMCU_SFR_WORDS];
/* The refresh hooks again, densely: they are looked up on every read. */
static void (*refresh_fn[VMCU_SFR_WORDS])(void *ctx, uint16_t addr);
static void *refresh_ctx[VMCU_SFR_WORDS];
/* Each word's kind (enum vmcu_reg_kind), for the access that needs to know. */
static uint8_t kind_of[VMCU_SFR_WORDS];
/* 1: a word of the interrupt controller or the CPU priority (irq.c): a store to it may make
 * an interrupt takeable, so the next timing point looks. Other models tell the points
 * themselves what their writes change (vmcu_source_at, vmcu_irq_raise). */
static uint8_t irq_word[VMCU_SFR_WORDS];

void vmcu_sfr_irq_word(uint16_t addr)
{
    irq_word[WORD(addr)] = 1;
}

/* The store whose effect is still to come: at most one, since every access commits the one
 * before it (an ISR's own accesses are committed at its exit). */
enum { PENDING_NONE = 0, PENDING_WRITE, PENDING_STROBE };
static uint8_t pending_kind;
static unsigned pending_w;
/* A FIFO read pops at once, but the load that follows the point still reads the value it
 * came for: the word shows that value until the next look at the SFR file (stale_w), and
 * its shadow the FIFO's new top. */
#define NONE_STALE VMCU_SFR_WORDS
static unsigned stale_w = NONE_STALE;

static inline void fresh(void)
{
    if (__builtin_expect(stale_w != NONE_STALE, 0)) {
        mem[stale_w] = shadow[stale_w];
        stale_w = NONE_STALE;
    }
}

/* Firmware that touches registers this often without sleeping is polling, which the contract
 * forbids and which would freeze virtual time for ever. */
#define ACCESSES_WITHOUT_IDLE 200000000u
static uint32_t since_idle;
/* Zero-time mode: this many register accesses with neither a write nor an Idle() is a
 * busy-wait (docs/vmcu.md "Time"): the next event happens. */
#define SPIN_ACCESSES 1000u
static uint32_t spin;

void vmcu_reg_hook(uint16_t addr, const vmcu_reg_hooks_t *h)
{
    hooks[WORD(addr)] = *h;
    refresh_fn[WORD(addr)] = h->refresh;
    refresh_ctx[WORD(addr)] = h->ctx;
}

/* A firmware store changed word w: apply the masks and tell the model. */
static void commit_word(unsigned w)
{
    uint16_t old = shadow[w];
    uint16_t val = mem[w];
    if (val == old)
        return;
    const vmcu_reg_info_t *r = info[w];
    if (r == NULL) {
        mem[w] = old; /* unimplemented: reads as before */
        return;
    }
    uint16_t v = (uint16_t)((old & ~r->wmask) | (val & r->wmask));
    v = (uint16_t)((v & ~r->cmask) | (old & val & r->cmask));
    mem[w] = v;
    shadow[w] = v;
    spin = 0;
    if (irq_word[w])
        vmcu_timing_dirty();
    if (hooks[w].write != NULL && v != old)
        hooks[w].write(hooks[w].ctx, (uint16_t)(w << 1), old, v);
}

static __attribute__((noinline)) void commit(void)
{
    unsigned w = pending_w;
    unsigned k = pending_kind;
    pending_kind = PENDING_NONE;
    switch (k) {
    case PENDING_WRITE:
        commit_word(w);
        break;
    case PENDING_STROBE: {
        uint16_t v = mem[w];
        mem[w] = shadow[w]; /* the register reads as before; the byte went to the FIFO */
        spin = 0;
        if (hooks[w].strobe != NULL)
            hooks[w].strobe(hooks[w].ctx, (uint16_t)(w << 1), v);
        break;
    }
    default:
        break;
    }
}

void vmcu_sfr_commit_pending(void)
{
    fresh();
    if (__builtin_expect(pending_kind != PENDING_NONE, 0))
        commit();
}

void vmcu_sfr_boundary(void)
{
    vmcu_wide_settle();
    vmcu_sfr_commit_pending();
}

void vmcu_sfr_idle_entered(void)
{
    since_idle = 0;
    spin = 0;
}

static __attribute__((noinline, cold)) void polling_without_idle(void)
{
    vmcu_event_t ev = {.type = VMCU_EV_TRAP, .a = VMCU_TRAP_NO_IDLE, .t = vmcu_now,
                       .name = "register polling without Idle()"};
    since_idle = 0;
    vmcu_fatal(VMCU_EXIT_HANG, &ev);
}

static __attribute__((noinline)) void busy_wait(void)
{
    spin = 0;
    vmcu_spin_step();
}

/* The access instruction: its cycles (an interrupt may be taken before it) in the timed
 * mode, the busy-wait watch in the zero-time mode; then what came before it is done. */
static inline __attribute__((always_inline)) void sync(void)
{
    vmcu_stats.sfr_accesses++;
    if (__builtin_expect(vmcu_timed, 0)) {
        vmcu_point(vmcu_costs.sfr);
    } else {
        if (__builtin_expect(++since_idle > ACCESSES_WITHOUT_IDLE, 0))
            polling_without_idle();
        if (__builtin_expect(++spin > SPIN_ACCESSES, 0))
            busy_wait();
    }
    vmcu_sfr_commit_pending();
}

static inline __attribute__((always_inline)) void refresh(unsigned w)
{
    /* A model brought up to date that moves its next event earlier, or raises an
     * interrupt, tells the points itself (vmcu_source_at, vmcu_irq_raise). */
    if (refresh_fn[w] != NULL)
        refresh_fn[w](refresh_ctx[w], (uint16_t)(w << 1));
}

static inline void set_pending(unsigned w, unsigned k)
{
    pending_w = w;
    pending_kind = (uint8_t)k;
    vmcu_timing_commit_next();
}

static __attribute__((noinline)) void pop(unsigned w)
{
    uint16_t seen = mem[w];
    if (hooks[w].pop != NULL)
        hooks[w].pop(hooks[w].ctx, (uint16_t)(w << 1));
    if (mem[w] != seen) {
        mem[w] = seen;
        stale_w = w;
    }
}

void vmcu_sfr_read(unsigned w)
{
    sync();
    refresh(w);
    if (__builtin_expect(kind_of[w] == VMCU_REG_POP, 0))
        pop(w);
}

void vmcu_sfr_write(unsigned w)
{
    sync();
    refresh(w); /* a read-modify-write reads it first */
    set_pending(w, kind_of[w] == VMCU_REG_STROBE ? PENDING_STROBE : PENDING_WRITE);
}

/* ------------------------------------------------------------------ tables and peeks */

static const vmcu_device_tables_t *tables;

static void load_tables(void)
{
    if (tables != NULL)
        return;
    tables = vmcu_device.tables;
    for (size_t i = 0; i < tables->nregs; i++) {
        info[WORD(tables->regs[i].addr)] = &tables->regs[i];
        kind_of[WORD(tables->regs[i].addr)] = tables->regs[i].kind;
    }
}

void vmcu_sfr_reset(void)
{
    load_tables();
    memset(mem, 0, sizeof mem);
    memset(shadow, 0, sizeof shadow);
    for (size_t i = 0; i < tables->nregs; i++)
        vmcu_reg_set(tables->regs[i].addr, tables->regs[i].reset);
    pending_kind = PENDING_NONE;
    stale_w = NONE_STALE;
}

const vmcu_reg_info_t *vmcu_reg_find(const char *name)
{
    load_tables();
    for (size_t i = 0; i < tables->nregs; i++)
        if (strcmp(tables->regs[i].name, name) == 0)
            return &tables->regs[i];
    return NULL;
}

int vmcu_reg_peek(const char *name, uint16_t *value, uint16_t *addr)
{
    char reg[32];
    const char *dot = strchr(name, '.');
    size_t n = dot ? (size_t)(dot - name) : strlen(name);
    if (n == 0 || n >= sizeof reg)
        return -1;
    memcpy(reg, name, n);
    reg[n] = '\0';
    const vmcu_reg_info_t *r = vmcu_reg_find(reg);
    if (r == NULL)
        return -1;
    vmcu_sfr_boundary();
    unsigned w = WORD(r->addr);
    if (hooks[w].refresh != NULL)
        hooks[w].refresh(hooks[w].ctx, r->addr);
    uint16_t v = shadow[w];
    if (dot != NULL) {
        const vmcu_field_info_t *f = NULL;
        for (size_t i = 0; i < tables->nfields; i++)
            if (strcmp(tables->fields[i].reg, reg) == 0 &&
                strcmp(tables->fields[i].name, dot + 1) == 0)
                f = &tables->fields[i];
        if (f == NULL)
            return -1;
        v = (uint16_t)((v >> f->lsb) & ((1u << f->width) - 1u));
    }
    *value = v;
    if (addr != NULL)
        *addr = r->addr;
    return 0;
}
