/* The timed mode, preemption, DISI, busy-waiting, the watchdog and resets in place, on the
 * dsPIC30F4012 (docs/vmcu.md "Time", "Watchdog and resets"). */
#include <stdlib.h>
#include <string.h>

#include "timed.h"
#include "vtest.h"
#include "proto_catalog.h"

/* An 8 ms watchdog (2 ms nominal x 1 x 4), so its tests are short. */
const vmcu_config_t vmcu_firmware_config = {.wdt_on = 1, .wdt_psa = 1, .wdt_psb = 4};

#define WDT_CYCLES (PROTO_FCY_HZ / 500u * 4u)
#define MAX_NOTES 512
static struct {
    int what;
    long value;
    vmcu_time_t t;
} notes[MAX_NOTES];
static unsigned nnotes;

/* The driver's memory: a reset of the firmware leaves these alone. */
int fw_how;
unsigned fw_starts;

void note(int what, long value)
{
    if (nnotes < MAX_NOTES) {
        notes[nnotes].what = what;
        notes[nnotes].value = value;
        notes[nnotes].t = vmcu_now;
    }
    nnotes++;
}

/* The k-th note of a kind (0-based), or NULL. */
static const __typeof__(notes[0]) *nth(int what, unsigned k)
{
    for (unsigned i = 0; i < nnotes && i < MAX_NOTES; i++)
        if (notes[i].what == what && k-- == 0)
            return &notes[i];
    return NULL;
}

static unsigned count(int what)
{
    unsigned n = 0;
    for (unsigned i = 0; i < nnotes && i < MAX_NOTES; i++)
        n += notes[i].what == what;
    return n;
}

/* Exact costs, so latencies can be counted: only register accesses take time. */
static const vmcu_costs_t exact = {.block = 0, .mem = 0, .sfr = 1, .entry = 4, .retfie = 3};

static void timed(const vmcu_costs_t *c)
{
    vmcu_timing_set(1, c, 7);
    vmcu_run_until(at_ns(20000000)); /* 20 ms */
}

/* From power-on again, in the zero-time (0) or the timed (1) mode. */
static void fresh(int timed_mode)
{
    nnotes = 0;
    vmcu_reset();
    if (timed_mode)
        timed(NULL);
    else
        vmcu_run_until(at_ns(20000000));
}

/* ------------------------------------------------------------------ preemption */

static void test_higher_priority_isr_preempts_a_lower_one(void)
{
    timed(NULL);
    fw_nesting(0, 2, 5);
    const unsigned order[] = {N_T2_IN, N_T3_IN, N_T3_OUT, N_T2_OUT};
    unsigned k = 0;
    for (unsigned i = 0; i < nnotes && k < 4; i++)
        if (notes[i].what == (int)order[k])
            k++;
    CHECK_EQ(k, 4);
    CHECK(nth(N_T3_IN, 0)->t < nth(N_T2_OUT, 0)->t);
    CHECK(vmcu_stats.preemptions >= 1);
}

static void test_nstdis_and_equal_priorities_do_not_nest(void)
{
    timed(NULL);
    fw_nesting(1, 2, 5); /* NSTDIS: the T2 ISR runs at priority 7 */
    CHECK(nth(N_T2_OUT, 0) != NULL && nth(N_T3_IN, 0) != NULL);
    CHECK(nth(N_T3_IN, 0)->t > nth(N_T2_OUT, 0)->t);
    nnotes = 0;
    vmcu_reset();
    timed(NULL);
    fw_nesting(0, 3, 3);
    CHECK(nth(N_T2_OUT, 0) != NULL && nth(N_T3_IN, 0) != NULL);
    CHECK(nth(N_T3_IN, 0)->t > nth(N_T2_OUT, 0)->t);
    nnotes = 0;
    vmcu_reset();
    timed(NULL);
    fw_nesting(0, 5, 2); /* the lower one waits for the higher one's exit */
    CHECK(nth(N_T3_IN, 0)->t > nth(N_T2_OUT, 0)->t);
}

static void test_isrs_preempt_the_main_loop_only_in_the_timed_mode(void)
{
    vmcu_run_until(at_ns(20000000));
    CHECK_EQ(fw_main_preempted(2000), 0); /* zero-time: the loop takes no time */
    vmcu_reset();
    timed(NULL);
    unsigned seen = fw_main_preempted(2000);
    CHECK(seen >= 10); /* 2000 turns of about 8 cycles with a 500-cycle timer */
    CHECK(vmcu_now > 2000u * 4u); /* the loop took its cycles */
}

static void test_interrupt_latency_and_retfie_follow_the_cost_table(void)
{
    timed(&exact);
    vmcu_time_t edge = 5000;
    vmcu_input_pin(edge, vmcu_board_pin("heartbeat"), 1);
    fw_latency();
    const __typeof__(notes[0]) *in = nth(N_INT0_IN, 0), *main_again = nth(N_MAIN, 0);
    CHECK(in != NULL && main_again != NULL);
    /* the flag at the edge; the access in progress (1 cycle) completes, then 4 of latency,
     * then XC16's context save of an ISR that calls a function (costs.toml [isr]) */
    const unsigned save = VMCU_BUILT_ISR_SAVE_CALLS, restore = VMCU_BUILT_ISR_RESTORE_CALLS;
    CHECK(in->t >= edge + 4 + save && in->t <= edge + 5 + save);
    /* the ISR's register access (the flag's clear), its context restore, RETFIE, then the
     * main loop */
    CHECK(main_again->t >= in->t + 1 + restore + 3);
    CHECK(main_again->t <= in->t + 1 + restore + 3 + 2);
}

static void test_disi_holds_priorities_below_7(void)
{
    timed(NULL);
    vmcu_input_pin(10500, vmcu_board_pin("heartbeat"), 1); /* INT0, priority 5 */
    vmcu_input_pin(10800, vmcu_board_pin("txen"), 1);      /* INT1, priority 7 */
    fw_disi(2000);
    const __typeof__(notes[0]) *d = nth(N_DISI, 0), *i0 = nth(N_INT0_IN, 0),
                                  *i1 = nth(N_INT1_IN, 0);
    CHECK(d != NULL && i0 != NULL && i1 != NULL);
    CHECK(d->value > 1900 && d->value <= 2000); /* DISICNT counts down */
    CHECK(i1->t < 10800 + 40);                   /* priority 7 is taken at once */
    CHECK(i0->t >= d->t + 2000);                 /* priority 5 waits for the DISI's end */
    CHECK(i0->t < d->t + 2000 + 60);
    /* INTCON2.DISI reads 1 while the DISI holds, 0 after it */
    CHECK(nth(N_DISI_BIT, 0) != NULL && nth(N_DISI_BIT, 0)->value == 1);
    CHECK(nth(N_DISI_BIT, 1) != NULL && nth(N_DISI_BIT, 1)->value == 0);
}

static void test_ipl_is_read_only_with_nesting_disabled(void)
{
    /* nesting on: SR.IPL = 7 holds INT0 (priority 5) off until IPL goes back to 0 */
    timed(NULL);
    vmcu_input_pin(12000, vmcu_board_pin("heartbeat"), 1);
    fw_ipl_section(0);
    CHECK_EQ(nth(N_IPL, 0)->value, 7);
    CHECK(nth(N_INT0_IN, 0) != NULL && nth(N_INT0_IN, 0)->t > nth(N_DONE, 0)->t);
    /* NSTDIS = 1: the store does nothing (DS70046 section 6), INT0 comes inside the section */
    nnotes = 0;
    vmcu_reset();
    timed(NULL);
    vmcu_input_pin(12000, vmcu_board_pin("heartbeat"), 1);
    fw_ipl_section(1);
    CHECK_EQ(nth(N_IPL, 0)->value, 0);
    CHECK(nth(N_INT0_IN, 0) != NULL && nth(N_INT0_IN, 0)->t < nth(N_DONE, 0)->t);
}

static void test_a_read_modify_write_an_isr_shares_is_torn_unless_masked(void)
{
    vmcu_run_until(at_ns(20000000));
    CHECK_EQ(fw_shared_counter(3000, 0), 0); /* zero-time: never torn */
    /* A timer and a loop on one clock lock in phase: the ISR comes at the same point of the
     * loop every time, which may never be between the read and the write. Arrival fuzzing
     * (a seeded jitter) moves it around. */
    static const vmcu_costs_t fuzzed = {.block = 4, .mem = 1, .sfr = 1, .entry = 4,
                                        .retfie = 3, .jitter = 3};
    vmcu_reset();
    timed(&fuzzed);
    long lost = fw_shared_counter(3000, 0);
    if (vmcu_stats.mem_points == 0) {
        /* The sanitizer build has block points only (ASan excludes TSan's instrumentation):
         * no point lies between this read and write. */
        CHECK_EQ(lost, 0);
        printf("  (no data-access timing points in this build: tearing not checked)\n");
        return;
    }
    CHECK(lost < 0); /* increments were lost */
    vmcu_reset();
    timed(&fuzzed);
    CHECK_EQ(fw_shared_counter(3000, 1), 0); /* IEC masking around it */
}

static unsigned torn_events(int kind)
{
    size_t n;
    const vmcu_event_t *ev = vmcu_out_events(&n);
    unsigned k = 0;
    for (size_t i = 0; i < n; i++)
        if (ev[i].type == VMCU_EV_TORN && (kind == 0 || ev[i].a == kind))
            k++;
    return k;
}

static void test_a_32_bit_value_an_isr_writes_is_read_torn_unless_masked(void)
{
    static const vmcu_costs_t fuzzed = {.block = 4, .mem = 1, .sfr = 1, .entry = 4,
                                        .retfie = 3, .jitter = 3};
    vmcu_run_until(at_ns(20000000));
    CHECK_EQ(fw_wide_shared(2000, 1, 0), 0); /* zero-time: never torn */
    CHECK_EQ(torn_events(0), 0);
    vmcu_reset();
    timed(&fuzzed);
    unsigned seen = fw_wide_shared(2000, 1, 0);
    CHECK(seen > 0);                          /* the main loop read mixed values */
    CHECK_EQ(torn_events(VMCU_TORN_READ), seen); /* each one reported */
    size_t n;
    const vmcu_event_t *ev = vmcu_out_events(&n);
    for (size_t i = 0; i < n; i++)
        if (ev[i].type == VMCU_EV_TORN) {
            /* both sites, as offsets in the object: the main loop's read, the ISR's write */
            const char *code = strstr(ev[i].name, "code at +0x");
            const char *isr = strstr(ev[i].name, "ISR at +0x");
            CHECK(code != NULL && isr != NULL);
            if (code != NULL && isr != NULL)
                CHECK(strtoul(code + 9, NULL, 16) != strtoul(isr + 8, NULL, 16));
            break;
        }
    vmcu_reset();
    timed(&fuzzed);
    CHECK_EQ(fw_wide_shared(2000, 1, 1), 0); /* T1IE masked around the read */
    CHECK_EQ(torn_events(0), 0);
}

static void test_a_32_bit_value_an_isr_reads_is_seen_half_written_unless_masked(void)
{
    static const vmcu_costs_t fuzzed = {.block = 4, .mem = 1, .sfr = 1, .entry = 4,
                                        .retfie = 3, .jitter = 3};
    vmcu_run_until(at_ns(20000000));
    timed(&fuzzed);
    unsigned seen = fw_wide_shared(2000, 0, 0);
    CHECK(seen > 0); /* the ISR read half-written values */
    CHECK_EQ(torn_events(VMCU_TORN_WRITE), seen);
    vmcu_reset();
    timed(&fuzzed);
    CHECK_EQ(fw_wide_shared(2000, 0, 1), 0);
    CHECK_EQ(torn_events(0), 0);
}

/* ------------------------------------------------------------------ waiting */

static void test_busy_waiting_on_a_flag_advances_time(void)
{
    vmcu_run_until(at_ns(20000000));
    fw_busy_wait(2999); /* zero-time mode: the wait jumps to the match */
    CHECK_EQ(nth(N_DONE, 0)->t - nth(N_START, 0)->t, 3000);
    nnotes = 0;
    vmcu_reset();
    timed(NULL);
    fw_busy_wait(2999);
    vmcu_time_t took = nth(N_DONE, 0)->t - nth(N_START, 0)->t;
    CHECK(took >= 3000 && took < 3000 + 40);
}

static void test_delay32_waits_its_cycles_and_interrupts_run_meanwhile(void)
{
    for (int mode = 0; mode < 2; mode++) {
        fresh(mode);
        unsigned isrs = fw_delay(10000);
        vmcu_time_t took = nth(N_DONE, 0)->t - nth(N_START, 0)->t;
        CHECK(took >= 10000 && took < 10000 + 200);
        CHECK(isrs >= 9 && isrs <= 11); /* a 1000-cycle timer */
    }
}

/* ------------------------------------------------------------------ watchdog and resets */

static void run_main(int (*fw)(void), int how)
{
    fw_how = how;
    fw_starts = 0;
    vmcu_run_firmware(fw);
}

static const vmcu_event_t *reset_event(void)
{
    return nth_event(VMCU_EV_RESET, 0);
}

static void test_watchdog_resets_a_main_loop_that_stops_clearing_it(void)
{
    for (int mode = 0; mode < 2; mode++) {
        fresh(mode);
        run_main(fw_wdt_main, 1);
        const vmcu_event_t *r = reset_event();
        CHECK(r != NULL);
        CHECK_EQ(r->a, VMCU_RESET_WDT);
        CHECK(r->t >= WDT_CYCLES && r->t < WDT_CYCLES + 100);
        CHECK_EQ(count(N_START), 2);
        CHECK(nth(N_START, 1)->value & 0x0010); /* RCON.WDTO */
        CHECK_EQ(count(N_DONE), 0);             /* the first run never got there */
    }
}

static void test_watchdog_cleared_in_time_never_resets(void)
{
    timed(NULL);
    run_main(fw_wdt_main, 2);
    CHECK_EQ(count_events(VMCU_EV_RESET), 0);
    CHECK_EQ(count(N_DONE), 1);
}

static void test_watchdog_in_idle_wakes_without_a_reset(void)
{
    timed(NULL);
    run_main(fw_wdt_main, 3);
    CHECK_EQ(count_events(VMCU_EV_RESET), 0);
    const __typeof__(notes[0]) *d = nth(N_DONE, 0);
    CHECK(d != NULL);
    CHECK(d->value & 0x0010); /* WDTO */
    CHECK(d->t >= WDT_CYCLES && d->t < WDT_CYCLES + 100);
}

static void check_fresh_start(int cause, uint16_t rcon_bit)
{
    const vmcu_event_t *r = reset_event();
    CHECK(r != NULL);
    CHECK_EQ(r->a, cause);
    CHECK_EQ(count(N_VALUES), 2);
    CHECK_EQ(nth(N_VALUES, 0)->value, 1234000);
    CHECK_EQ(nth(N_VALUES, 1)->value, 1234000); /* .data restored, .bss zeroed */
    CHECK_EQ(nth(N_START, 3)->value, 0x003F);    /* TRISB (RB0-RB5) at its reset value */
    CHECK(nth(N_START, 2)->value & rcon_bit);    /* RCON names the cause */
    CHECK(vmcu_now >= r->t);                     /* time went on */
}

static void test_reset_instruction_restarts_with_fresh_data_and_swr(void)
{
    timed(NULL);
    run_main(fw_reset_main, 1);
    check_fresh_start(VMCU_RESET_SWR, 0x0040);
}

static void test_resets_from_outside_set_their_rcon_bits(void)
{
    static const struct {
        int cause;
        uint16_t bit;
    } cases[] = {{VMCU_RESET_MCLR, 0x0080}, {VMCU_RESET_BOR, 0x0002}, {VMCU_RESET_POR, 0x0001}};
    for (unsigned i = 0; i < 3; i++) {
        nnotes = 0;
        vmcu_reset();
        timed(NULL);
        vmcu_reset_at(40000, cases[i].cause);
        run_main(fw_reset_main, 2);
        check_fresh_start(cases[i].cause, cases[i].bit);
        CHECK_EQ(reset_event()->t, 40000);
        if (cases[i].cause == VMCU_RESET_POR)
            CHECK_EQ(nth(N_START, 2)->value, 0x0003); /* POR | BOR, nothing else */
    }
}

static void test_an_interrupt_without_isr_resets_through_the_default_handler(void)
{
    vmcu_run_until(at_ns(20000000));
    run_main(fw_reset_main, 3);
    CHECK(nth_event(VMCU_EV_TRAP, 0) != NULL);
    check_fresh_start(VMCU_RESET_SWR, 0x0040);
}

static void test_a_division_by_zero_without_a_handler_resets_through_the_default_handler(void)
{
    timed(NULL);
    run_main(fw_reset_main, 4);
    const vmcu_event_t *trap = nth_event(VMCU_EV_TRAP, 0);
    CHECK(trap != NULL);
    CHECK(trap != NULL && trap->a == VMCU_TRAP_VECTOR && strcmp(trap->name, "MathError") == 0);
    check_fresh_start(VMCU_RESET_SWR, 0x0040);
}

static void test_inputs_queued_before_a_reset_still_arrive(void)
{
    timed(NULL);
    vmcu_reset_at(40000, VMCU_RESET_MCLR);
    vmcu_input_pin(90000, vmcu_board_pin("heartbeat"), 1);
    run_main(fw_reset_main, 2);
    CHECK(vmcu_pin_input(vmcu_board_pin("heartbeat")) == 0);
    run_until_ns(4000000); /* 90000 cycles is about 3.05 ms */
    /* the pin went high after the reset: the port reads it */
    CHECK(vmcu_pin_input(vmcu_board_pin("heartbeat")) == 1);
    CHECK_EQ(count_events(VMCU_EV_RESET), 1);
}

static void clear_notes(void)
{
    nnotes = 0;
    vmcu_timing_set(0, NULL, 0);
}

int main(void)
{
    vtest_init();
    vtest_add("higher priority ISR preempts a lower one", test_higher_priority_isr_preempts_a_lower_one);
    vtest_add("NSTDIS and equal priorities do not nest", test_nstdis_and_equal_priorities_do_not_nest);
    vtest_add("ISRs preempt the main loop only in the timed mode", test_isrs_preempt_the_main_loop_only_in_the_timed_mode);
    vtest_add("interrupt latency and RETFIE follow the cost table", test_interrupt_latency_and_retfie_follow_the_cost_table);
    vtest_add("DISI holds priorities below 7", test_disi_holds_priorities_below_7);
    vtest_add("IPL is read-only with nesting disabled", test_ipl_is_read_only_with_nesting_disabled);
    vtest_add("a read-modify-write an ISR shares is torn unless masked", test_a_read_modify_write_an_isr_shares_is_torn_unless_masked);
    vtest_add("a 32-bit value an ISR writes is read torn unless masked", test_a_32_bit_value_an_isr_writes_is_read_torn_unless_masked);
    vtest_add("a 32-bit value an ISR reads is seen half-written unless masked", test_a_32_bit_value_an_isr_reads_is_seen_half_written_unless_masked);
    vtest_add("busy-waiting on a flag advances time", test_busy_waiting_on_a_flag_advances_time);
    vtest_add("__delay32 waits its cycles, interrupts run meanwhile", test_delay32_waits_its_cycles_and_interrupts_run_meanwhile);
    vtest_add("watchdog resets a main loop that stops clearing it", test_watchdog_resets_a_main_loop_that_stops_clearing_it);
    vtest_add("watchdog cleared in time never resets", test_watchdog_cleared_in_time_never_resets);
    vtest_add("watchdog in Idle wakes without a reset", test_watchdog_in_idle_wakes_without_a_reset);
    vtest_add("RESET instruction restarts with fresh data and SWR", test_reset_instruction_restarts_with_fresh_data_and_swr);
    vtest_add("resets from outside set their RCON bits", test_resets_from_outside_set_their_rcon_bits);
    vtest_add("an interrupt without ISR resets through the default handler", test_an_interrupt_without_isr_resets_through_the_default_handler);
    vtest_add("a division by zero without a handler resets through the default handler",
              test_a_division_by_zero_without_a_handler_resets_through_the_default_handler);
    vtest_add("inputs queued before a reset still arrive", test_inputs_queued_before_a_reset_still_arrive);
    return vtest_run("test_vmcu_timed", clear_notes);
}
