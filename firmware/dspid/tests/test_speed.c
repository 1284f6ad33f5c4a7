/* IC2 period measurement, the 1 ms mean and the no-edge timeout. */
#include "speed.h"
#include "test_cases.h"
#include "unit_test.h"

static void capture_two(speed_capture_t *c, uint16_t first, uint16_t second, uint8_t t2if,
                        uint8_t forward)
{
    speed_capture_init(c);
    speed_capture(c, first, 0, forward);
    speed_capture(c, second, t2if, forward);
}

void test_ic_period_without_overflow_forward(void)
{
    speed_capture_t c;
    speed_window_t w;
    capture_two(&c, 1000, 1124, 0, 1);
    speed_capture(&c, 1250, 0, 1);
    w = speed_window_take(&c);
    CHECK_EQ(w.sum, 124 + 126);
    CHECK_EQ(w.n, 2);
    CHECK_EQ(w.edges, 3);
    w = speed_window_take(&c);
    CHECK_EQ(w.n, 0);
    CHECK_EQ(w.sum, 0);
}

void test_ic_period_with_tmr2_overflow_adds_ffff_minus_prev(void)
{
    speed_capture_t c;
    speed_window_t w;
    speed_capture_init(&c);
    speed_capture(&c, 0xFF00, 0, 1);
    CHECK_EQ(speed_capture(&c, 0x0100, 1, 1), 1);  /* the wrap is taken: caller clears T2IF */
    w = speed_window_take(&c);
    CHECK_EQ(w.sum, 0x0100 + (0xFFFF - 0xFF00));   /* seed/AN545: 511 */
    CHECK_EQ(w.n, 1);
}

void test_ic_period_backward_subtracts(void)
{
    speed_capture_t c;
    speed_window_t w;
    capture_two(&c, 5000, 5300, 0, 0);
    w = speed_window_take(&c);
    CHECK_EQ(w.sum, -300);
    speed_capture(&c, 0x0010, 1, 0);               /* backward across a wrap */
    w = speed_window_take(&c);
    CHECK_EQ(w.sum, -(0x0010 + (0xFFFF - 5300)));
}

void test_ic_wrap_flag_set_after_the_edge_waits_for_next_period(void)
{
    speed_capture_t c;
    speed_window_t w;
    speed_capture_init(&c);
    speed_capture(&c, 0xFF00, 0, 1);
    /* edge latched at 0xFFF0, TMR2 wrapped before the ISR read T2IF */
    CHECK_EQ(speed_capture(&c, 0xFFF0, 1, 1), 0);
    CHECK_EQ(speed_capture(&c, 0x0060, 1, 1), 1);
    w = speed_window_take(&c);
    CHECK_EQ(w.sum, 0xF0 + (0x0060 + (0xFFFF - 0xFFF0)));
    CHECK_EQ(w.n, 2);
}

void test_ic_missed_wrap_flag_still_gives_modular_period(void)
{
    speed_capture_t c;
    speed_window_t w;
    capture_two(&c, 0xFFF0, 0x0060, 0, 1);
    w = speed_window_take(&c);
    CHECK_EQ(w.sum, 0x70);
}

void test_ic_first_capture_only_sets_prev(void)
{
    speed_capture_t c;
    speed_window_t w;
    speed_capture_init(&c);
    /* a wrap pending before the first edge is consumed only if the edge came after it */
    CHECK_EQ(speed_capture(&c, 0x0100, 1, 1), 1);
    CHECK_EQ(speed_capture(&c, 0x0200, 0, 1), 0);
    speed_capture_init(&c);
    CHECK_EQ(speed_capture(&c, 0xF000, 1, 1), 0);
    w = speed_window_take(&c);
    CHECK_EQ(w.n, 0);
    CHECK_EQ(w.edges, 1);
    /* the rule's boundary, half the timer's range: a capture below 0x8000 came after the
     * wrap, one at 0x8000 or above before it */
    speed_capture_init(&c);
    CHECK_EQ(speed_capture(&c, 0x7FFF, 1, 1), 1);
    speed_capture_init(&c);
    CHECK_EQ(speed_capture(&c, 0x8000, 1, 1), 0);
}

void test_speed_mean_is_kvel_over_mean_period(void)
{
    speed_meter_t m;
    speed_window_t w = {124 * 30, 30, 30};
    uint8_t restart;
    speed_meter_init(&m, SPEED_KVEL_DEFAULT);
    CHECK_EQ(speed_meter_update(&m, w, &restart), 602);   /* 74634 / 124 = 601.9 */
    CHECK_EQ(restart, 0);
    w.sum = 1000 + 1001 + 1001;                           /* mean 1000.67 -> 1001 */
    w.n = 3;
    CHECK_EQ(speed_meter_update(&m, w, &restart), 75);    /* 74634 / 1001 = 74.56 */
    speed_meter_init(&m, 1000000);                        /* 'L' changes Kvel */
    w.sum = 500;
    w.n = 1;
    CHECK_EQ(speed_meter_update(&m, w, &restart), 2000);
    w.sum = 10;                                           /* saturates to int16 */
    CHECK_EQ(speed_meter_update(&m, w, &restart), 32767);
}

void test_speed_mean_of_backward_periods_is_negative(void)
{
    speed_meter_t m;
    speed_window_t w = {-(124 * 30), 30, 30};
    uint8_t restart;
    speed_meter_init(&m, SPEED_KVEL_DEFAULT);
    CHECK_EQ(speed_meter_update(&m, w, &restart), -602);
    w.sum = 0;                                            /* reversal inside the window */
    w.n = 2;
    CHECK_EQ(speed_meter_update(&m, w, &restart), 0);
}

void test_speed_holds_then_reads_zero_after_timeout(void)
{
    speed_meter_t m;
    speed_window_t moving = {1240, 10, 10};
    speed_window_t none = {0, 0, 0};
    uint8_t restart;
    speed_meter_init(&m, SPEED_KVEL_DEFAULT);
    speed_meter_update(&m, moving, &restart);
    for (int n = 1; n < SPEED_TIMEOUT_MS; n++) {
        CHECK_EQ(speed_meter_update(&m, none, &restart), 602);
        CHECK_EQ(restart, 0);
    }
    CHECK_EQ(speed_meter_update(&m, none, &restart), 0);
    CHECK_EQ(restart, 1);
    CHECK_EQ(speed_meter_update(&m, none, &restart), 0);
    CHECK_EQ(restart, 0); /* only once: a first edge after it must survive */
}

void test_speed_restart_needs_two_edges_for_a_period(void)
{
    speed_capture_t c;
    speed_meter_t m;
    speed_window_t w;
    uint8_t restart;
    speed_capture_init(&c);
    speed_meter_init(&m, SPEED_KVEL_DEFAULT);
    for (int n = 0; n < SPEED_TIMEOUT_MS; n++) {
        speed_meter_update(&m, speed_window_take(&c), &restart);
    }
    CHECK_EQ(restart, 1);
    speed_capture(&c, 0x1000, 0, 1);
    w = speed_window_take(&c);
    CHECK_EQ(speed_meter_update(&m, w, &restart), 0);
    CHECK_EQ(m.idle_ms, 0);
    speed_capture(&c, 0x1000 + 1244, 0, 1);
    w = speed_window_take(&c);
    CHECK_EQ(speed_meter_update(&m, w, &restart), 60);    /* 74634 / 1244 = 59.99 */
}

void test_speed_kvel_default_is_the_rino_wheel(void)
{
    /* 4 counts * 0.005061455 mm * 29491200 / 8 Hz = 74634.19 */
    CHECK_EQ(SPEED_KVEL_DEFAULT, 74634);
    CHECK_EQ(SPEED_TMR2_HZ, 3686400);
}

void test_ic_two_captures_in_one_tick_with_a_wrap_pending_give_no_period(void)
{
    speed_capture_t c;
    speed_window_t w;
    speed_capture_init(&c);
    speed_capture(&c, 0xFF00, 0, 1);
    /* latched just before TMR2 wrapped, the wrap flag already up: the wrap is the next
     * period's, so it stays pending */
    CHECK_EQ(speed_capture(&c, 0xFFF0, 1, 1), 0);
    /* a second edge in the same TMR2 tick: no time passed, no period, the wrap still pending
     * (not a whole timer period of 0xFFFF ticks) */
    CHECK_EQ(speed_capture(&c, 0xFFF0, 1, 1), 0);
    w = speed_window_take(&c);
    CHECK_EQ(w.n, 1);
    CHECK_EQ(w.sum, 0xF0);
    CHECK_EQ(w.edges, 3);
}
