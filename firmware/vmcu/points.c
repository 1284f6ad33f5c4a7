/*
 * What the firmware's timing points call (docs/vmcu.md "Time").
 *
 * A node's firmware is compiled with the compiler's instrumentation, and the point compiler
 * (tools/points.py) writes the points inline: a block point or a data point adds its cost to
 * vmcu_now and compares the new time with vmcu_deadline, and only when the deadline is met
 * calls vmcu_block_reached() or vmcu_mem_reached() with the cost it added. The deadline is
 * the next event of any model or input, the horizon, the end of a DISI — or 0 whenever every
 * point must come here: after a register store (to commit it), in the zero-time mode or
 * while the engine runs (points do not count), and when arrival fuzzing adds a seeded
 * jitter or stretch to every point.
 *
 * Volatile accesses come here whatever the mode, by address: the SFR file's words are the
 * registers (sfr.c), anything else is a variable an ISR shares, a data point.
 */
#define _GNU_SOURCE /* dladdr: the sites of a torn access by name */
#include <dlfcn.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "vmcu.h"
#include "vmcu_sfr.h"
#include "irq.h"

/* The word of the SFR file at p, or -1 (p is firmware data). */
static inline int sfr_word(const void *p)
{
    uintptr_t off = (uintptr_t)p - (uintptr_t)vmcu_sfr_mem;
    return off < sizeof vmcu_sfr_mem ? (int)(off >> 1) : -1;
}

void vmcu_block_reached(unsigned cost);
void vmcu_block_reached(unsigned cost)
{
    vmcu_now -= cost; /* the inline code added it already */
    if (!vmcu_points_on)
        return;
    vmcu_point(vmcu_block_cost_of(cost));
}

/* A fixed cost outside any block (an ISR's context restore before its return, costs.toml
 * [isr]): charged as it is, whatever the run-time block cost. */
void vmcu_cost_reached(unsigned cost);
void vmcu_cost_reached(unsigned cost)
{
    vmcu_now -= cost;
    if (!vmcu_points_on)
        return;
    vmcu_point(cost);
}

/* A data access at p from the firmware's code at site: its point (and, while a wide access is
 * halfway, a look at whether this one touches it). */
static inline void data_point_at(const void *p, const void *site, int store)
{
    if (__builtin_expect(vmcu_points_on, 0)) {
        if (__builtin_expect(vmcu_wide_halfway, 0))
            vmcu_wide_watch(p, site, store);
        vmcu_stats.mem_points++;
        vmcu_point(vmcu_mem_cost());
    }
}

void vmcu_mem_reached(const void *p, unsigned cost);
void vmcu_mem_reached(const void *p, unsigned cost)
{
    vmcu_now -= cost;
    /* The inline point does not say whether it was a load or a store: a watch counts it as
     * one that reads (a store through it is seen as the value changing). */
    data_point_at(p, __builtin_return_address(0), 0);
}

static inline void volatile_access(const void *p, const void *site, int store)
{
    int w = sfr_word(p);
    if (w < 0)
        data_point_at(p, site, store);
    else if (store)
        vmcu_sfr_write((unsigned)w);
    else
        vmcu_sfr_read((unsigned)w);
}

#define VOLATILE(size) \
    void vmcu_vol_read##size(void *p); \
    void vmcu_vol_read##size(void *p) \
    { \
        volatile_access(p, __builtin_return_address(0), 0); \
    } \
    void vmcu_vol_write##size(void *p); \
    void vmcu_vol_write##size(void *p) \
    { \
        volatile_access(p, __builtin_return_address(0), 1); \
    }
VOLATILE(1)
VOLATILE(2)
VOLATILE(4)
VOLATILE(8)
VOLATILE(16)

/* A struct copy (ThreadSanitizer's range access): one data point, as before. */
void vmcu_range_access(void *p, unsigned long size);
void vmcu_range_access(void *p, unsigned long size)
{
    (void)size;
    if (sfr_word(p) < 0)
        data_point_at(p, __builtin_return_address(0), 0);
}

/* ------------------------------------------------------------------ torn accesses
 *
 * The dsPIC30F moves 16 bits at a time: a 32-bit variable is read or written as its low word,
 * then its high word, two instructions with an interrupt possible between them (XC16 orders
 * the halves so). The point compiler sends every 4-byte access of the timed build here
 * (tools/points.py): two data points, and between them what an ISR that runs there does to
 * the value. A read that an ISR's write splits returns the low half from before and the high
 * half from after; a write split by an ISR shows the ISR the new low and the old high half,
 * and an ISR's own write of it then keeps its low half. Each such case is a torn access:
 * reported with both sites and the values, and acted out, so the firmware sees what the chip
 * would give it. 8-byte accesses are pointers on the host (one word on the chip): one point.
 */

int vmcu_wide_halfway;
/* The windows between two halves now open (an ISR in one may open its own). */
typedef struct {
    uint32_t *p;           /* the variable */
    const void *site;      /* the interrupted code's access */
    const void *isr_site;  /* the first access of an ISR to it in the window */
} window_t;
#define WINDOWS 8
static window_t windows[WINDOWS];
static unsigned nwindows;
/* A write whose second half is still to come (the store follows its point), and a load
 * shown a torn value until the next point. */
static struct {
    int pending;
    uint32_t *p;
    uint32_t before;
    const void *site;
} wr;
static uint32_t *restore_p;
static uint32_t restore_v;

/* A site as its offset in the node's object (the harness names it: addr2line), and the
 * function when the object exports one. */
static void site_name(const void *site, char *buf, size_t n)
{
    Dl_info info;
    if (site != NULL && dladdr(site, &info) && info.dli_fbase != NULL) {
        uintptr_t off = (uintptr_t)site - (uintptr_t)info.dli_fbase;
        if (info.dli_sname != NULL)
            snprintf(buf, n, "+0x%lx (%s)", (unsigned long)off, info.dli_sname);
        else
            snprintf(buf, n, "+0x%lx", (unsigned long)off);
    } else {
        snprintf(buf, n, "?");
    }
}

/* The findings' texts stay valid while the event log holds them (a ring of the last ones). */
#define TORN_TEXTS 32
static char torn_text[TORN_TEXTS][320];
static unsigned torn_next;

static void report(int kind, const char *what, const window_t *w, uint32_t before,
                   uint32_t isr, uint32_t seen)
{
    char main_site[112], isr_site[112];
    site_name(w->site, main_site, sizeof main_site);
    site_name(w->isr_site, isr_site, sizeof isr_site);
    char *text = torn_text[torn_next++ % TORN_TEXTS];
    snprintf(text, sizeof torn_text[0],
             "%s: code at %s, ISR at %s; 0x%08x before, 0x%08x from the ISR, 0x%08x seen",
             what, main_site, isr_site, (unsigned)before, (unsigned)isr, (unsigned)seen);
    fprintf(stderr, "vmcu: torn access at t=%llu ns: %s\n",
            (unsigned long long)vmcu_cycles_to_ns(vmcu_now), text);
    vmcu_event_t ev = {.type = VMCU_EV_TORN, .a = (uint8_t)kind, .t = vmcu_now, .name = text};
    vmcu_out(&ev);
}

void vmcu_wide_watch(const void *p, const void *site, int store)
{
    (void)store;
    uintptr_t a = (uintptr_t)p;
    for (unsigned i = 0; i < nwindows; i++) {
        uintptr_t v = (uintptr_t)windows[i].p;
        if (a + 4u > v && a < v + 4u && windows[i].isr_site == NULL)
            windows[i].isr_site = site;
    }
}

/* The point between the two halves, its window watched; what the window saw. */
static window_t between_halves(uint32_t *p, const void *site)
{
    window_t w = {.p = p, .site = site};
    if (nwindows == WINDOWS) { /* ISRs nested this deep: the point without a window */
        vmcu_point(vmcu_mem_cost());
        return w;
    }
    windows[nwindows++] = w;
    vmcu_wide_halfway = 1;
    vmcu_points_update(); /* every point of an ISR that runs here looks at its accesses */
    vmcu_stats.mem_points++;
    vmcu_point(vmcu_window_cost());
    w = windows[--nwindows];
    vmcu_wide_halfway = nwindows != 0;
    vmcu_points_update();
    return w;
}

static void wide_read_at(void *p, unsigned size, const void *site)
{
    if (!vmcu_points_on)
        return;
    if (size != 4u || sfr_word(p) >= 0) {
        volatile_access(p, site, 0);
        return;
    }
    data_point_at(p, site, 0); /* the low half */
    uint32_t *v = p;
    uint32_t before = *v;
    window_t w = between_halves(v, site);
    uint32_t after = *v; /* the high half is read now */
    if (after == before)
        return;
    uint32_t seen = (before & 0xFFFFu) | (after & 0xFFFF0000u);
    if (seen == before || seen == after)
        return; /* the ISR changed only one half: either value is whole */
    report(VMCU_TORN_READ, "a 32-bit read torn by an ISR's write", &w, before, after, seen);
    /* The load that follows reads the mix; the variable holds the ISR's value again at the
     * next point. */
    *v = seen;
    restore_p = v;
    restore_v = after;
    vmcu_timing_dirty();
}

static void wide_write_at(void *p, unsigned size, const void *site)
{
    if (!vmcu_points_on)
        return;
    if (size != 4u || sfr_word(p) >= 0) {
        volatile_access(p, site, 1);
        return;
    }
    vmcu_wide_settle();
    data_point_at(p, site, 1); /* the low half */
    wr.p = p;
    wr.site = site;
    wr.before = *(uint32_t *)p;
    wr.pending = 1; /* the store happens after this returns: the next point does the rest */
    vmcu_timing_dirty();
}

/* A 4-byte access of an unknown address (a volatile one through a pointer: it may be a
 * register). */
void vmcu_wide_read(void *p, unsigned size);
void vmcu_wide_read(void *p, unsigned size)
{
    wide_read_at(p, size, __builtin_return_address(0));
}

void vmcu_wide_write(void *p, unsigned size);
void vmcu_wide_write(void *p, unsigned size)
{
    wide_write_at(p, size, __builtin_return_address(0));
}

/* A 4-byte access of firmware data, from its inline point: the code added both halves' cost
 * and met the deadline, so an interrupt may fall between the halves. Without a deadline in
 * those cycles nothing can run between them, and the inline code goes on (the fast path). */
void vmcu_wide_read_reached(void *p, unsigned cost);
void vmcu_wide_read_reached(void *p, unsigned cost)
{
    vmcu_now -= cost;
    wide_read_at(p, 4u, __builtin_return_address(0));
}

void vmcu_wide_write_reached(void *p, unsigned cost);
void vmcu_wide_write_reached(void *p, unsigned cost)
{
    vmcu_now -= cost;
    wide_write_at(p, 4u, __builtin_return_address(0));
}

static void finish_write(void)
{
    wr.pending = 0;
    uint32_t *v = wr.p;
    uint32_t before = wr.before, value = *v;
    uint32_t half = (value & 0xFFFFu) | (before & 0xFFFF0000u); /* the low half is written */
    int split = half != before && half != value;
    if (split)
        *v = half;
    window_t w = between_halves(v, wr.site);
    if (!split)
        return;
    if (*v != half) {
        /* The ISR wrote it: the code's high half lands on the ISR's low half. */
        uint32_t isr = *v, kept = (isr & 0xFFFFu) | (value & 0xFFFF0000u);
        *v = kept;
        if (kept != isr && kept != value)
            report(VMCU_TORN_LOST, "an ISR's write into a 32-bit write it split", &w, before,
                   isr, kept);
        return;
    }
    *v = value;
    if (w.isr_site != NULL)
        report(VMCU_TORN_WRITE, "an ISR read a half-written 32-bit value", &w, before, value,
               half);
}

void vmcu_wide_settle(void)
{
    if (__builtin_expect(restore_p != NULL, 0)) {
        *restore_p = restore_v;
        restore_p = NULL;
    }
    if (__builtin_expect(wr.pending, 0))
        finish_write();
}

/* ------------------------------------------------------------------ the divide check */

/* The point compiler puts a check of the divisor in front of every host divide of the
 * firmware; a zero divisor calls this instead of the divide (which the host would end with
 * SIGFPE): the math error trap (irq.c). It is called from the middle of the firmware's
 * computation, so it keeps every register the caller may hold a value in (the general
 * registers, the SSE registers and the flags) and aligns the stack itself; the caller has
 * stepped over its red zone. When the handler returns, the caller skips the divide: its
 * result registers keep what they held, as the chip's are undefined after the trap. */
void vmcu_math_error_trap(void);
__asm__(".text\n"
        ".globl vmcu_math_error_trap\n"
        ".hidden vmcu_math_error_trap\n"
        ".type vmcu_math_error_trap, @function\n"
        "vmcu_math_error_trap:\n"
        "\t.cfi_startproc\n"
        "\tpushfq\n"
        "\tpushq %rax\n\tpushq %rcx\n\tpushq %rdx\n\tpushq %rsi\n\tpushq %rdi\n"
        "\tpushq %r8\n\tpushq %r9\n\tpushq %r10\n\tpushq %r11\n"
        "\tpushq %rbp\n"
        "\t.cfi_adjust_cfa_offset 88\n"
        "\tmovq %rsp, %rbp\n"
        "\t.cfi_def_cfa_register %rbp\n"
        "\tandq $-16, %rsp\n"
        "\tsubq $256, %rsp\n"
        "\tmovdqu %xmm0, 0(%rsp)\n\tmovdqu %xmm1, 16(%rsp)\n\tmovdqu %xmm2, 32(%rsp)\n"
        "\tmovdqu %xmm3, 48(%rsp)\n\tmovdqu %xmm4, 64(%rsp)\n\tmovdqu %xmm5, 80(%rsp)\n"
        "\tmovdqu %xmm6, 96(%rsp)\n\tmovdqu %xmm7, 112(%rsp)\n\tmovdqu %xmm8, 128(%rsp)\n"
        "\tmovdqu %xmm9, 144(%rsp)\n\tmovdqu %xmm10, 160(%rsp)\n\tmovdqu %xmm11, 176(%rsp)\n"
        "\tmovdqu %xmm12, 192(%rsp)\n\tmovdqu %xmm13, 208(%rsp)\n\tmovdqu %xmm14, 224(%rsp)\n"
        "\tmovdqu %xmm15, 240(%rsp)\n"
        "\tcall vmcu_math_error\n"
        "\tmovdqu 0(%rsp), %xmm0\n\tmovdqu 16(%rsp), %xmm1\n\tmovdqu 32(%rsp), %xmm2\n"
        "\tmovdqu 48(%rsp), %xmm3\n\tmovdqu 64(%rsp), %xmm4\n\tmovdqu 80(%rsp), %xmm5\n"
        "\tmovdqu 96(%rsp), %xmm6\n\tmovdqu 112(%rsp), %xmm7\n\tmovdqu 128(%rsp), %xmm8\n"
        "\tmovdqu 144(%rsp), %xmm9\n\tmovdqu 160(%rsp), %xmm10\n\tmovdqu 176(%rsp), %xmm11\n"
        "\tmovdqu 192(%rsp), %xmm12\n\tmovdqu 208(%rsp), %xmm13\n\tmovdqu 224(%rsp), %xmm14\n"
        "\tmovdqu 240(%rsp), %xmm15\n"
        "\tmovq %rbp, %rsp\n"
        "\t.cfi_def_cfa_register %rsp\n"
        "\tpopq %rbp\n"
        "\tpopq %r11\n\tpopq %r10\n\tpopq %r9\n\tpopq %r8\n"
        "\tpopq %rdi\n\tpopq %rsi\n\tpopq %rdx\n\tpopq %rcx\n\tpopq %rax\n"
        "\tpopfq\n"
        "\t.cfi_adjust_cfa_offset -88\n"
        "\tret\n"
        "\t.cfi_endproc\n"
        ".size vmcu_math_error_trap, .-vmcu_math_error_trap\n");
