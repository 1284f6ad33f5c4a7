/*
 * Virtual time and the Idle() loop.
 *
 * Firmware code runs in zero virtual time. Idle() is where time passes: it commits the
 * firmware's register accesses, runs the pending interrupts, and when none is pending jumps
 * vmcu_now to the earliest event of any model (or input), fires it, and looks again. When the
 * next event lies beyond the horizon the driver (control link, real-time pacer, C test) is
 * asked for more. Everything is single-threaded and ordered by (time, source registration
 * order), so the same inputs give the same outputs at the same virtual times.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "irq.h"
#include "vmcu.h"
#include "vmcu_sfr.h"
#include "proto_catalog.h"

uint32_t vmcu_fcy = PROTO_FCY_HZ;
vmcu_time_t vmcu_now;
vmcu_time_t vmcu_horizon;
vmcu_stats_t vmcu_stats;
const vmcu_driver_t *vmcu_driver;
void (*vmcu_fatal_hook)(int code, const vmcu_event_t *ev);

#define MAX_SOURCES 32
#define MAX_RESETS 48
/* Events that fire at one instant without end mean a model bug, not firmware behaviour. */
#define SAME_INSTANT_LIMIT 1000000u

static vmcu_source_t *sources[MAX_SOURCES];
static unsigned nsources;
typedef struct {
    void (*fn)(void *ctx);
    void *ctx;
} hook_t;
static hook_t resets[MAX_RESETS], power_ons[MAX_RESETS];
static unsigned nresets, npower_ons;

uint64_t vmcu_cycles_to_ns(vmcu_time_t cycles)
{
    __extension__ typedef unsigned __int128 u128;
    return (uint64_t)(((u128)cycles * 1000000000u) / vmcu_fcy);
}

vmcu_time_t vmcu_ns_to_cycles(uint64_t ns)
{
    __extension__ typedef unsigned __int128 u128;
    return (vmcu_time_t)(((u128)ns * vmcu_fcy + 999999999u) / 1000000000u);
}

vmcu_time_t vmcu_ns_to_cycles_floor(uint64_t ns)
{
    __extension__ typedef unsigned __int128 u128;
    return (vmcu_time_t)(((u128)ns * vmcu_fcy) / 1000000000u);
}

/* The scheduler's queue: every source in a binary min-heap by (next, order), so the earliest
 * event is heap[0] and the runner-up one of its two children. */
static vmcu_source_t *heap[MAX_SOURCES];

static inline int earlier(const vmcu_source_t *a, const vmcu_source_t *b)
{
    return a->next < b->next || (a->next == b->next && a->order < b->order);
}

static inline void place(vmcu_source_t *s, unsigned i)
{
    heap[i] = s;
    s->slot = (uint8_t)i;
}

static void sift_up(unsigned i)
{
    vmcu_source_t *s = heap[i];
    while (i > 0) {
        unsigned p = (i - 1u) / 2u;
        if (!earlier(s, heap[p]))
            break;
        place(heap[p], i);
        i = p;
    }
    place(s, i);
}

static void sift_down(unsigned i)
{
    vmcu_source_t *s = heap[i];
    for (;;) {
        unsigned c = 2u * i + 1u;
        if (c >= nsources)
            break;
        if (c + 1u < nsources && earlier(heap[c + 1u], heap[c]))
            c++;
        if (!earlier(heap[c], s))
            break;
        place(heap[c], i);
        i = c;
    }
    place(s, i);
}

void vmcu_source_add(vmcu_source_t *src)
{
    if (nsources == MAX_SOURCES) {
        fprintf(stderr, "vmcu: too many event sources\n");
        exit(VMCU_EXIT_USAGE);
    }
    src->next = VMCU_NEVER;
    src->order = (uint8_t)nsources;
    sources[nsources] = src;
    place(src, nsources);
    nsources++;
    sift_up(src->slot);
}

void vmcu_source_at(vmcu_source_t *src, vmcu_time_t t)
{
    vmcu_time_t was = src->next;
    src->next = t;
    if (t < was) {
        sift_up(src->slot);
        vmcu_timing_event_at(t);
    } else if (t > was) {
        sift_down(src->slot);
    }
}

/* Every source's next event back to `never` (all of them, or the chip's only). */
static void sources_clear(int world_too)
{
    for (unsigned i = 0; i < nsources; i++)
        if (world_too || !sources[i]->world)
            sources[i]->next = VMCU_NEVER;
    for (unsigned i = 0; i < nsources; i++)
        place(sources[i], i);
    for (unsigned i = nsources / 2u; i-- > 0;)
        sift_down(i);
}

void vmcu_on_reset(void (*fn)(void *ctx), void *ctx)
{
    if (nresets == MAX_RESETS) {
        fprintf(stderr, "vmcu: too many reset hooks\n");
        exit(VMCU_EXIT_USAGE);
    }
    resets[nresets].fn = fn;
    resets[nresets].ctx = ctx;
    nresets++;
}

void vmcu_on_power_on(void (*fn)(void *ctx), void *ctx)
{
    if (npower_ons == MAX_RESETS) {
        fprintf(stderr, "vmcu: too many power-on hooks\n");
        exit(VMCU_EXIT_USAGE);
    }
    power_ons[npower_ons].fn = fn;
    power_ons[npower_ons].ctx = ctx;
    npower_ons++;
}

/* The earliest event and the first source (in registration order) that has it, and the
 * same for the other sources (the runner-up: *t2, index *i2; NEVER, nsources if none). */
static inline vmcu_time_t next_time(unsigned *first, vmcu_time_t *t2, unsigned *i2)
{
    vmcu_source_t *r = NULL;
    if (nsources > 1u)
        r = heap[1];
    if (nsources > 2u && earlier(heap[2], heap[1]))
        r = heap[2];
    *first = heap[0]->order;
    *t2 = r != NULL ? r->next : VMCU_NEVER;
    *i2 = r != NULL ? r->order : nsources;
    return heap[0]->next;
}

#define MAIN_HOLDS 16
static vmcu_time_t main_hold_t0[MAIN_HOLDS], main_hold_t1[MAIN_HOLDS];
static unsigned nmain_holds;

int vmcu_main_hold(vmcu_time_t t0, vmcu_time_t t1)
{
    unsigned k = 0;
    for (unsigned j = 0; j < nmain_holds; j++)
        if (main_hold_t1[j] > vmcu_now) {
            main_hold_t0[k] = main_hold_t0[j];
            main_hold_t1[k] = main_hold_t1[j];
            k++;
        }
    nmain_holds = k;
    if (t1 <= t0 || nmain_holds == MAIN_HOLDS)
        return -1;
    main_hold_t0[nmain_holds] = t0;
    main_hold_t1[nmain_holds] = t1;
    nmain_holds++;
    return vmcu_input_wake(t1);
}

/* 1 if the main loop is stalled now; *until gets the end of the window. */
static int main_held(vmcu_time_t *until)
{
    for (unsigned j = 0; j < nmain_holds; j++)
        if (main_hold_t0[j] <= vmcu_now && vmcu_now < main_hold_t1[j]) {
            *until = main_hold_t1[j];
            return 1;
        }
    return 0;
}

void vmcu_run_until(vmcu_time_t t)
{
    vmcu_horizon = t;
}

/* Move virtual time to t (never backwards). Events at one instant are counted: a source
 * that keeps firing without time passing is a hang, reported as fatal; returns 0 then. */
static int step_to(vmcu_time_t t, unsigned *same_instant)
{
    if (t > vmcu_now) {
        vmcu_now = t;
        *same_instant = 0;
    } else if (++*same_instant > SAME_INSTANT_LIMIT) {
        vmcu_event_t ev = {.type = VMCU_EV_HANG, .t = vmcu_now, .name = "scheduler"};
        vmcu_fatal(VMCU_EXIT_HANG, &ev);
        return 0;
    }
    return 1;
}

vmcu_time_t vmcu_next_event(void)
{
    return nsources ? heap[0]->next : VMCU_NEVER;
}

void vmcu_advance_to(vmcu_time_t t)
{
    unsigned same_instant = 0;
    int bounded = vmcu_driver != NULL;
    for (;;) {
        unsigned si, i2;
        vmcu_time_t t2;
        vmcu_time_t te = next_time(&si, &t2, &i2);
        vmcu_time_t lim = (bounded && vmcu_horizon < t) ? vmcu_horizon : t;
        if (te <= lim) {
            if (!step_to(te, &same_instant))
                return;
            vmcu_stats.events++;
            sources[si]->fire(sources[si]);
            continue;
        }
        if (lim == t) {
            if (t > vmcu_now)
                vmcu_now = t;
            return;
        }
        /* The firmware's code runs past the horizon: hand over there and go on. */
        if (vmcu_now < vmcu_horizon)
            vmcu_now = vmcu_horizon;
        if (!vmcu_driver->reached())
            bounded = 0;
    }
}

static void idle_loop(void);

void vmcu_idle(void)
{
    idle_loop();
    vmcu_in_idle = 0;
    vmcu_timing_dirty();
}

static void idle_loop(void)
{
    vmcu_sfr_boundary();
    vmcu_sfr_idle_entered();
    vmcu_stats.idle_calls++;
    uint64_t woke = vmcu_irq_any() ? vmcu_irq_waking() : 0;
    unsigned same_instant = 0;
    vmcu_time_t stalled_until = 0;
    for (;;) {
        vmcu_time_t until;
        int held = nmain_holds != 0 && main_held(&until);
        if (held)
            stalled_until = until;
        else if (stalled_until != 0 && vmcu_now >= stalled_until)
            return; /* the long main-loop task is over: the loop goes on */
        if (vmcu_wake_request) {
            vmcu_wake_request = 0; /* the watchdog woke the CPU */
            if (!held)
                return;
        }
        uint64_t w = 0;
        if (vmcu_irq_any()) {
            vmcu_in_idle = 0;
            if (vmcu_irq_dispatch() > 0 && !held)
                return;
            /* A source that became pending wakes the CPU even when SR.IPL masks it. */
            w = vmcu_irq_waking();
        }
        if ((w & ~woke) && !held)
            return;
        woke = w;
        unsigned si, i2;
        vmcu_time_t t2;
        vmcu_time_t t = next_time(&si, &t2, &i2);
        if (t > vmcu_horizon) {
            if (vmcu_now < vmcu_horizon) {
                if (!held && stalled_until == 0)
                    vmcu_stats.idle_cycles += vmcu_horizon - vmcu_now;
                vmcu_now = vmcu_horizon;
            }
            if (vmcu_driver == NULL || !vmcu_driver->reached())
                return;
            continue;
        }
        vmcu_time_t before = vmcu_now;
        if (!step_to(t, &same_instant))
            return;
        vmcu_in_idle = !held && stalled_until == 0;
        if (vmcu_in_idle)
            vmcu_stats.idle_cycles += vmcu_now - before;
        /* One source at a time: others due at the same instant come next, in order. */
        vmcu_source_t *src = sources[si];
        vmcu_stats.events++;
        if (!src->local || nmain_holds != 0 || stalled_until != 0 || vmcu_irq_nholds != 0) {
            src->fire(src);
            continue;
        }
        /* A local source: while its events leave every interrupt flag as it was, the checks
         * above would find what they found before and the others' events have not moved, so
         * it stays next for as long as it is before the runner-up. */
        uint64_t p = vmcu_irq_pending_words();
        src->fire(src);
        while (vmcu_irq_pending_words() == p) {
            t = src->next;
            if (!(t < t2 || (t == t2 && si < i2)) || t > vmcu_horizon)
                break;
            vmcu_time_t was = vmcu_now;
            if (!step_to(t, &same_instant))
                return;
            vmcu_stats.idle_cycles += vmcu_now - was; /* only reached while sleeping */
            vmcu_stats.events++;
            src->fire(src);
        }
    }
}

void vmcu_sleep(void)
{
    vmcu_idle();
}

void vmcu_clrwdt(void)
{
    vmcu_stats.clrwdt++;
    vmcu_wdt_clear();
}

void vmcu_fatal(int code, const vmcu_event_t *ev)
{
    vmcu_out(ev);
    unsigned long long ns = (unsigned long long)vmcu_cycles_to_ns(ev->t);
    if (ev->type == VMCU_EV_HANG)
        fprintf(stderr, "vmcu: hang at t=%llu ns: %s (%u dispatches at one instant)\n", ns,
                ev->name, (unsigned)ev->count);
    else if (ev->type == VMCU_EV_TRAP && ev->a == VMCU_TRAP_RESET)
        fprintf(stderr, "vmcu: reset at t=%llu ns (%s) with no restart point: the run ends\n",
                ns, ev->name);
    else if (ev->a == VMCU_TRAP_VECTOR)
        fprintf(stderr, "vmcu: trap at t=%llu ns: interrupt %s has no ISR (_DefaultInterrupt "
                        "resets the device)\n", ns, ev->name);
    else
        fprintf(stderr, "vmcu: trap at t=%llu ns: %s\n", ns, ev->name);
    if (vmcu_fatal_hook != NULL)
        vmcu_fatal_hook(code, ev);
    if (vmcu_driver != NULL && vmcu_driver->fatal != NULL)
        vmcu_driver->fatal();
    exit(code);
}

/* ------------------------------------------------------------------ output log */

static vmcu_event_t *log_ev;
static size_t log_n, log_cap;

void vmcu_out(const vmcu_event_t *ev)
{
    if (log_n == log_cap) {
        size_t cap = log_cap ? log_cap * 2 : 1024;
        vmcu_event_t *p = realloc(log_ev, cap * sizeof *p);
        if (p == NULL) {
            fprintf(stderr, "vmcu: out of memory for the output log\n");
            exit(VMCU_EXIT_USAGE);
        }
        log_ev = p;
        log_cap = cap;
    }
    log_ev[log_n++] = *ev;
    if (log_n >= 4096 && vmcu_driver != NULL && vmcu_driver->drain != NULL)
        vmcu_driver->drain();
}

const vmcu_event_t *vmcu_out_events(size_t *count)
{
    *count = log_n;
    return log_ev;
}

void vmcu_out_clear(void)
{
    log_n = 0;
}

/* ------------------------------------------------------------------ build and reset */

void vmcu_init(uint32_t fcy)
{
    vmcu_fcy = fcy ? fcy : vmcu_board.fcy_hz;
    vmcu_sfr_reset();
    vmcu_inputs_reset(); /* first source: outside changes fire before the models react */
    vmcu_irq_attach();
    vmcu_device.build();
    vmcu_timing_attach();
    vmcu_wdt_attach();
    vmcu_board.wire();
    vmcu_device.wired();
    vmcu_reset();
}

void vmcu_reset(void)
{
    vmcu_now = 0;
    vmcu_horizon = 0;
    vmcu_sfr_reset();
    vmcu_irq_reset();
    vmcu_inputs_reset();
    nmain_holds = 0;
    vmcu_out_clear();
    sources_clear(1);
    for (unsigned i = 0; i < nresets; i++)
        resets[i].fn(resets[i].ctx);
    for (unsigned i = 0; i < npower_ons; i++)
        power_ons[i].fn(power_ons[i].ctx);
    vmcu_timing_reset();
    vmcu_wdt_clear();
    memset(&vmcu_stats, 0, sizeof vmcu_stats);
    vmcu_pins_update();
}

/* A device reset's part of the core (reset.c does the rest): the chip's state to its reset
 * values, the world's left alone. */
void vmcu_device_reset_core(void);
void vmcu_device_reset_core(void)
{
    vmcu_sfr_reset();
    vmcu_irq_reset();
    nmain_holds = 0;
    vmcu_timing_reset();
    sources_clear(0);
    for (unsigned i = 0; i < nresets; i++)
        resets[i].fn(resets[i].ctx);
}

vmcu_pin_t *vmcu_board_pin(const char *name)
{
    for (size_t i = 0; i < vmcu_board.ninputs; i++)
        if (strcmp(vmcu_board.inputs[i].name, name) == 0)
            return vmcu_pin_find(vmcu_board.inputs[i].pin);
    for (size_t i = 0; i < vmcu_board.noutputs; i++)
        if (strcmp(vmcu_board.outputs[i].name, name) == 0)
            return vmcu_pin_find(vmcu_board.outputs[i].pin);
    return vmcu_pin_find(name);
}
