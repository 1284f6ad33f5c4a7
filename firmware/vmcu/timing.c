/*
 * Execution time: the timed mode's cost accounting, preemption at timing points, DISI, the
 * delay built-ins and busy-waiting (docs/vmcu.md "Time").
 *
 * In the zero-time mode (the default) firmware code takes no virtual time and interrupts
 * are taken only in Idle(). In the timed mode the compiler's instrumentation (points.c)
 * calls vmcu_point() at every basic block and every load or store of firmware data, and
 * the SFR accessors do at every register access: each adds its cost to vmcu_now. When the
 * new time reaches the deadline (the next event, the horizon, the end of a DISI, or 0 when
 * a register write may have made an interrupt takeable) the slow path fires what is due
 * and takes every pending interrupt whose priority is above the CPU's, by calling its ISR
 * right there: the ISR preempts the code that was running, as on silicon.
 */
#include <stdio.h>
#include <stdlib.h>

#include "irq.h"
#include "vmcu.h"
#include "vmcu_sfr.h"

/* Cycles of the dsPIC30F (Family Reference Manual, "Interrupts": a one-cycle instruction
 * completes, then 4 cycles of latency to the ISR's first instruction; RETFIE takes 3).
 * A basic block of host code stands for about four dsPIC30F instructions (a 16-bit CPU
 * needs two for much that a 64-bit one does in one); each load or store of firmware data
 * and each register access is one more. docs/vmcu.md discusses the table and its limits. */
const vmcu_costs_t vmcu_costs_default = {.block = VMCU_BUILT_BLOCK, .mem = VMCU_BUILT_MEM,
                                         .sfr = 1, .entry = 4, .retfie = 3, .jitter = 0,
                                         .stretch = 0};

int vmcu_timed;
int vmcu_points_on;
static int switched_out;
vmcu_costs_t vmcu_costs;
/* 0 until the timed mode is set up: a point the firmware's constructors pass before that
 * comes to the slow path and finds the points off. */
vmcu_time_t vmcu_deadline;
int vmcu_sched_dirty = 1;
/* Every point takes the slow path: points off, or arrival fuzzing's seeded extra cycles. */
static int force_slow = 1;
/* The deadline as last computed (the next event, the horizon, a DISI's end). */
static vmcu_time_t next_cached;
vmcu_time_t vmcu_disi_until;
int vmcu_in_idle;
int vmcu_wake_request;

static uint64_t rng_state;
static uint16_t disicnt_addr;

static uint64_t rng_next(void)
{
    /* splitmix64: one state word, every seed a full-period stream */
    uint64_t z = (rng_state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

unsigned vmcu_block_cost_of(unsigned c)
{
    c = c - VMCU_BUILT_BLOCK + vmcu_costs.block;
    if (vmcu_costs.jitter != 0)
        c += (unsigned)(rng_next() % ((uint64_t)vmcu_costs.jitter + 1u));
    return c;
}

unsigned vmcu_mem_cost(void)
{
    unsigned c = vmcu_costs.mem;
    if (vmcu_costs.stretch != 0) {
        uint64_t r = rng_next();
        if ((r & 63u) == 0)
            c += (unsigned)((r >> 6) % ((uint64_t)vmcu_costs.stretch + 1u));
    }
    return c;
}

unsigned vmcu_window_cost(void)
{
    /* The window between the two halves of an access wider than 16 bits is the critical
     * window itself: under arrival fuzzing the main loop's are stretched every time (a
     * one-cycle window is found once in tens of thousands of tries otherwise); an ISR's, at
     * one in 64 as any data access (stretching each would leave the CPU no time). */
    if (vmcu_costs.stretch == 0 || vmcu_irq_cpu_priority() != 0)
        return vmcu_mem_cost();
    return vmcu_costs.mem + (unsigned)(rng_next() % ((uint64_t)vmcu_costs.stretch + 1u));
}

/* HIL_VMCU_SLOW_POINTS=1: every point takes the slow path, as under arrival fuzzing. The
 * inline fast path must change nothing but speed (tests/test_vmcu_golden.py checks it). */
static int slow_points_asked(void)
{
    static int asked = -1;
    if (asked < 0) {
        const char *e = getenv("HIL_VMCU_SLOW_POINTS");
        asked = e != NULL && e[0] == '1';
    }
    return asked;
}

void vmcu_points_update(void)
{
    vmcu_points_on = vmcu_timed && !switched_out;
    /* Costs other than the built-in ones are charged by the slow path (vmcu_block_cost_of). */
    force_slow = !vmcu_points_on || vmcu_costs.jitter != 0 || vmcu_costs.stretch != 0 ||
                 vmcu_costs.block != VMCU_BUILT_BLOCK || vmcu_costs.mem != VMCU_BUILT_MEM ||
                 slow_points_asked() || vmcu_wide_halfway;
    vmcu_timing_dirty();
}

int vmcu_timing_set(int timed, const vmcu_costs_t *costs, uint64_t seed)
{
    if (timed && &vmcu_zero_time_build != NULL)
        return -1; /* no points in this firmware: it would take no time, or half of it */
    vmcu_timed = timed != 0;
    vmcu_costs = costs != NULL ? *costs : vmcu_costs_default;
    rng_state = seed;
    vmcu_points_update();
    return 0;
}

void vmcu_timing_switched_out(int out)
{
    switched_out = out;
    vmcu_points_update();
}

void vmcu_timing_reset(void)
{
    vmcu_disi_until = 0;
    vmcu_in_idle = 0;
    vmcu_wake_request = 0;
    vmcu_timing_dirty();
}

void vmcu_timing_event_at(vmcu_time_t t)
{
    /* The cached deadline stays the earliest of everything, so the points need not look at
     * every source again: only a new earliest event moves it. */
    if (t < next_cached) {
        next_cached = t;
        if (t < vmcu_deadline)
            vmcu_deadline = force_slow ? 0 : t;
    }
}

static void deadline_update(void)
{
    vmcu_time_t d = vmcu_next_event();
    if (vmcu_driver != NULL && vmcu_horizon + 1u < d)
        d = vmcu_horizon + 1u;
    if (vmcu_disi_until > vmcu_now && vmcu_disi_until < d)
        d = vmcu_disi_until;
    next_cached = d;
    vmcu_sched_dirty = 0;
    vmcu_deadline = force_slow ? 0 : d;
}

/* A point costing more than this is library work, interruptible within its cycles
 * (vmcu_point_slow); a plain block or access is not. */
#define VMCU_INTERRUPTIBLE_COST 32u

void vmcu_point_slow(vmcu_time_t t)
{
    /* An access wider than 16 bits under way finishes first (its second half may take time
     * and interrupts); this point's own cost comes after it. */
    vmcu_time_t cost = t - vmcu_now;
    vmcu_wide_settle();
    t = vmcu_now + cost;
    vmcu_stats.fw_cycles += cost;
    /* A register store since the last point: it is done now (and may run a model). */
    vmcu_sfr_commit_pending();
    if (!vmcu_sched_dirty && t < next_cached) {
        vmcu_now = t;
        vmcu_deadline = force_slow ? 0 : next_cached;
        return;
    }
    if (cost > VMCU_INTERRUPTIBLE_COST) {
        /* A block with library work (costs.toml [library], [calls]): on the chip the
         * routine is interruptible at every instruction, so an interrupt that becomes
         * pending in its cycles is taken then, and the rest of the routine's cycles follow
         * the ISR. */
        vmcu_time_t left = cost;
        while (left > 0) {
            vmcu_time_t s = vmcu_next_event();
            if (vmcu_driver != NULL && vmcu_horizon + 1u < s)
                s = vmcu_horizon + 1u;
            vmcu_time_t step = s > vmcu_now ? s - vmcu_now : 1u;
            if (step > left)
                step = left;
            vmcu_advance_to(vmcu_now + step);
            left -= step;
            vmcu_irq_preempt();
        }
        deadline_update();
        return;
    }
    vmcu_advance_to(t);
    vmcu_irq_preempt();
    deadline_update();
}

/* ------------------------------------------------------------------ built-ins */

void vmcu_delay_cycles(uint32_t n)
{
    vmcu_sfr_commit_pending(); /* what the firmware stored just before takes effect first */
    vmcu_timing_dirty();
    vmcu_time_t end = vmcu_now + n;
    if (vmcu_timed) {
        /* An interruptible loop: step from event to event so interrupts are taken on time. */
        while (vmcu_now < end) {
            vmcu_time_t s = vmcu_next_event();
            if (vmcu_driver != NULL && vmcu_horizon + 1u < s)
                s = vmcu_horizon + 1u;
            if (s > end)
                s = end;
            if (s <= vmcu_now)
                s = vmcu_now + 1u;
            vmcu_point_slow(s);
        }
        return;
    }
    /* Zero-time mode: the main loop is busy for n cycles; interrupts run meanwhile. */
    if (n == 0 || vmcu_main_hold(vmcu_now, end) != 0)
        return;
    vmcu_idle();
}

void vmcu_disi(unsigned cycles)
{
    /* DISI #n holds priorities 1-6 off for n + 1 cycles. */
    vmcu_sfr_commit_pending();
    vmcu_disi_until = vmcu_now + (cycles & 0x3FFFu) + 1u;
    vmcu_timing_dirty();
}

static void disicnt_write(void *ctx, uint16_t addr, uint16_t old, uint16_t val)
{
    (void)ctx;
    (void)addr;
    (void)old;
    /* Writing DISICNT extends or (with 0) ends a DISI in progress, and does not start one. */
    if (vmcu_disi_until > vmcu_now)
        vmcu_disi_until = val ? vmcu_now + (val & 0x3FFFu) : vmcu_now;
    vmcu_timing_dirty();
}

static void disicnt_refresh(void *ctx, uint16_t addr)
{
    (void)ctx;
    vmcu_time_t left = vmcu_disi_until > vmcu_now ? vmcu_disi_until - vmcu_now - 1u : 0;
    vmcu_reg_set(addr, (uint16_t)(left > 0x3FFFu ? 0x3FFFu : left));
}

/* INTCON2.DISI (bit 14, read-only): 1 while a DISI instruction holds interrupts off. */
#define INTCON2_DISI 0x4000u

static void intcon2_refresh(void *ctx, uint16_t addr)
{
    (void)ctx;
    uint16_t v = vmcu_reg_get(addr);
    v = (uint16_t)(vmcu_disi_until > vmcu_now ? v | INTCON2_DISI : v & ~INTCON2_DISI);
    vmcu_reg_set(addr, v);
}

void vmcu_timing_attach(void)
{
    const vmcu_reg_info_t *r = vmcu_reg_find("DISICNT");
    disicnt_addr = r ? r->addr : 0;
    if (disicnt_addr != 0) {
        vmcu_reg_hooks_t h = {.refresh = disicnt_refresh, .write = disicnt_write};
        vmcu_reg_hook(disicnt_addr, &h);
    }
    const vmcu_reg_info_t *i2 = vmcu_reg_find("INTCON2");
    if (i2 != NULL) {
        vmcu_reg_hooks_t h = {.refresh = intcon2_refresh};
        vmcu_reg_hook(i2->addr, &h);
    }
}

/* Zero-time mode: the firmware reads registers over and over without sleeping or writing
 * (a busy-wait such as `while (!IFS0bits.T1IF);`): let the next event happen. */
void vmcu_spin_step(void)
{
    vmcu_time_t t = vmcu_next_event();
    if (t == VMCU_NEVER || (vmcu_driver != NULL && t > vmcu_horizon))
        t = vmcu_driver != NULL ? vmcu_horizon + 1u : VMCU_NEVER;
    if (t == VMCU_NEVER)
        return;
    vmcu_advance_to(t > vmcu_now ? t : vmcu_now);
}
