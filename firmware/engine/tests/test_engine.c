/* test_engine: unit tests of the engine's parts that need no firmware: coroutines, the
 * heartbeat generator, the plant's faults, the bus's collision merge, the robot's
 * kinematics (test_kinematics.c) and the motor-controller emulator (test_mcemu.c). */
#include <math.h>
#include <string.h>

#include "bus.h"
#include "coro.h"
#include "heartbeat.h"
#include "plant.h"
#include "test_kinematics.h"
#include "test_mcemu.h"
#include "unit_test.h"

/* ------------------------------------------------------------------ coroutines */

static coro_main_t main_ctx;
static coro_t co;
static int trace[16];
static unsigned ntrace;

/* Deep enough to make the coroutine's own stack matter. */
static int depth(int n)
{
    volatile char pad[256];
    pad[0] = (char)n;
    return n == 0 ? pad[0] : depth(n - 1) + 1;
}

static void body(void *arg)
{
    int *steps = arg;
    for (int i = 0; i < *steps; i++) {
        trace[ntrace++] = 100 + i + depth(50) - 50;
        coro_yield(&main_ctx, &co);
    }
}

static void test_coroutine_runs_between_yields_and_finishes(void)
{
    int steps = 3;
    ntrace = 0;
    CHECK_EQ(coro_init(&co, 1u << 18, body, &steps), 0);
    for (int k = 0; k < 4; k++) {
        coro_resume(&main_ctx, &co);
        trace[ntrace++] = k;
    }
    CHECK(co.finished);
    int want[] = {100, 0, 101, 1, 102, 2, 3};
    CHECK_EQ(ntrace, 7);
    CHECK_MEM(trace, sizeof want, want, sizeof want);
    coro_free(&co);
}

/* ------------------------------------------------------------------ heartbeat */

static void test_heartbeat_pulses_end_on_the_period_and_rise_a_width_before(void)
{
    heartbeat_t hb;
    heartbeat_init(&hb, 1000000, 20000, 0, 1);
    uint64_t rise, fall;
    CHECK(heartbeat_next(&hb, 1000000, &rise, &fall));
    CHECK_EQ(rise, 980000);
    CHECK_EQ(fall, 1000000);
    CHECK(!heartbeat_next(&hb, 1000000, &rise, &fall)); /* period 2 starts after */
    CHECK(heartbeat_next(&hb, 1990000, &rise, &fall));
    CHECK_EQ(rise, 1980000);
}

static void test_heartbeat_jitter_stays_in_range_and_repeats_with_the_seed(void)
{
    uint64_t a[200], b[200];
    for (int run = 0; run < 2; run++) {
        heartbeat_t hb;
        heartbeat_init(&hb, 1000000, 20000, 300000, 42);
        for (int k = 0; k < 200; k++) {
            uint64_t rise, fall;
            CHECK(heartbeat_next(&hb, (uint64_t)(k + 2) * 1000000, &rise, &fall));
            uint64_t end = (uint64_t)(k + 1) * 1000000;
            CHECK(fall <= end && fall >= end - 300000);
            CHECK_EQ(fall - rise, 20000);
            (run ? b : a)[k] = rise;
        }
    }
    CHECK_MEM(a, sizeof a, b, sizeof b);
    CHECK(a[0] != a[1] || a[1] != a[2]); /* it does jitter */
}

static void test_heartbeat_gaps_and_stop_skip_periods(void)
{
    heartbeat_t hb;
    heartbeat_init(&hb, 1000000, 20000, 0, 0);
    CHECK_EQ(heartbeat_gap(&hb, 3, 2), 0); /* periods 3 and 4 */
    heartbeat_gap(&hb, 8, -1);             /* stopped from 8 ... */
    unsigned sent = 0;
    uint64_t rise, fall;
    while (heartbeat_next(&hb, 12000000, &rise, &fall))
        sent++;
    CHECK_EQ(sent, 5); /* 1 2 5 6 7 */
    /* Period 12 was already decided (missed) by the loop: the resume takes the next one. */
    heartbeat_resume(&hb, hb.next_period);
    CHECK(heartbeat_next(&hb, 14000000, &rise, &fall));
    CHECK_EQ(fall, 13000000);
    CHECK_EQ(hb.missed, 7); /* 3 4 8 9 10 11 12 */
}

/* ------------------------------------------------------------------ plant */

static plant_t bench_plant(void)
{
    plant_t pl;
    memset(&pl, 0, sizeof pl);
    pl.p = (plant_params_t){.supply_v = 12, .resistance_ohm = 2, .ke = 0.0165,
                            .inertia = 2.4e-5, .friction = 1.6e-5, .coulomb = 0.004,
                            .gear_ratio = 30, .wheel_diameter_mm = 58, .encoder_cpr = 300,
                            .decoding = 4, .volts_per_amp = 1.0, .generator_ke = 0.0165,
                            .generator_resistance_ohm = 2.0, .has_load_resistance = 1,
                            .load_resistance_ohm = 20.0};
    return pl;
}

static void test_plant_stiction_holds_a_small_duty_and_a_big_one_turns(void)
{
    plant_t pl = bench_plant();
    for (int k = 0; k < 50; k++)
        CHECK_EQ(plant_window(&pl, k, 0.51, 1), 0);
    CHECK(pl.s.w == 0.0);
    int32_t total = 0;
    for (int k = 50; k < 300; k++)
        total += plant_window(&pl, k, 0.9, 1);
    CHECK(total > 1000);
    CHECK(pl.volts > 0.0);
}

static void test_plant_glitch_adds_counts_out_and_lost_a_sends_none(void)
{
    plant_t pl = bench_plant();
    for (int k = 0; k < 100; k++)
        plant_window(&pl, k, 0.9, 1);
    plant_fault_t g = {.kind = PLANT_FAULT_GLITCH, .window = 100, .value = 37};
    plant_add_fault(&pl, &g);
    plant_window(&pl, 100, 0.9, 1);
    int32_t counts_100 = pl.counts;
    CHECK_EQ(pl.counts_out - pl.counts_in, 37);
    plant_fault_t lose = {.kind = PLANT_FAULT_LOSE_A, .window = 101, .windows = 3};
    plant_add_fault(&pl, &lose);
    for (int k = 101; k < 104; k++)
        CHECK_EQ(plant_window(&pl, k, 0.9, 1), 0);
    CHECK(plant_window(&pl, 104, 0.9, 1) > 0);
    CHECK_EQ(pl.nfaults, 0);
    int64_t v;
    CHECK_EQ(plant_counts_out_after(&pl, 100, &v), 0);
    CHECK_EQ(v - pl.history[99], counts_100); /* window 100's counts, glitch included */
}

static void test_plant_load_step_brakes_the_shaft(void)
{
    plant_t a = bench_plant(), b = bench_plant();
    plant_fault_t f = {.kind = PLANT_FAULT_LOAD, .window = 0, .value = 4.0};
    plant_add_fault(&b, &f);
    for (int k = 0; k < 500; k++) {
        plant_window(&a, k, 0.8, 1);
        plant_window(&b, k, 0.8, 1);
    }
    CHECK(b.p.load_resistance_ohm == 4.0);
    CHECK(b.s.w < a.s.w * 0.9);
    plant_fault_t open = {.kind = PLANT_FAULT_LOAD, .window = 500, .value = NAN};
    plant_add_fault(&b, &open);
    plant_window(&b, 500, 0.8, 1);
    CHECK(!b.p.has_load_resistance);
}

static void test_plant_swapped_encoder_and_motor_leads(void)
{
    plant_t good = bench_plant(), enc = bench_plant(), mot = bench_plant();
    plant_fault_t swap = {.kind = PLANT_FAULT_ENCODER_REVERSED, .window = 0, .windows = 200};
    plant_fault_t leads = {.kind = PLANT_FAULT_MOTOR_REVERSED, .window = 0};
    plant_add_fault(&enc, &swap);
    plant_add_fault(&mot, &leads);
    int32_t g = 0, e = 0, m = 0;
    for (int k = 0; k < 200; k++) {
        g += plant_window(&good, k, 0.8, 1);
        e += plant_window(&enc, k, 0.8, 1);
        m += plant_window(&mot, k, 0.8, 1);
    }
    CHECK(g > 1000);
    CHECK_EQ(e, -g);               /* the same motion, counted the other way */
    CHECK(enc.s.w == good.s.w);     /* the shaft turns as on the good board */
    CHECK(m + g >= -1 && m + g <= 1); /* backwards, as the encoder says (floor of -x) */
    CHECK(mot.s.w == -good.s.w);
    CHECK(mot.volts == good.volts); /* the sense sees the current's magnitude */
    CHECK_EQ(enc.nfaults, 1);
    CHECK(plant_window(&enc, 200, 0.8, 1) > 0); /* the swap lasted 200 windows */
    CHECK_EQ(enc.nfaults, 0);
    CHECK_EQ(mot.nfaults, 1);                   /* for ever */
}

/* ------------------------------------------------------------------ bus */

static void test_up_wire_keeps_bytes_in_start_order(void)
{
    bus_t b;
    memset(&b, 0, sizeof b);
    b.nslaves = 2;
    bus_byte_t x = {.start = 500, .done = 1000, .sender = 1, .byte = 0x0F};
    bus_byte_t y = {.start = 100, .done = 600, .sender = 0, .byte = 0xF3};
    bus_up_byte(&b, 1, &x);
    bus_up_byte(&b, 0, &y);
    CHECK_EQ(b.npending, 2);
    CHECK_EQ(b.pending[0].start, 100);
    CHECK_EQ(b.pending[1].sender, 1);
}

int main(void)
{
    RUN_TEST(test_coroutine_runs_between_yields_and_finishes);
    RUN_TEST(test_heartbeat_pulses_end_on_the_period_and_rise_a_width_before);
    RUN_TEST(test_heartbeat_jitter_stays_in_range_and_repeats_with_the_seed);
    RUN_TEST(test_heartbeat_gaps_and_stop_skip_periods);
    RUN_TEST(test_plant_stiction_holds_a_small_duty_and_a_big_one_turns);
    RUN_TEST(test_plant_glitch_adds_counts_out_and_lost_a_sends_none);
    RUN_TEST(test_plant_swapped_encoder_and_motor_leads);
    RUN_TEST(test_plant_load_step_brakes_the_shaft);
    RUN_TEST(test_up_wire_keeps_bytes_in_start_order);
    run_kinematics_tests();
    run_mcemu_tests();
    return unit_report("test_engine");
}
