/* Supervising the motor controllers (supervise.c): what each poll reply's state bits and each
 * `e` lead to, the deliberate re-arm after a trip, and the watchdog's gate. */
#include "supervise.h"
#include "test_cases.h"
#include "unit_test.h"

#define ERR PROTO_MC_STATE_ERROR
#define HB PROTO_MC_STATE_HB_LOST
#define OVL PROTO_MC_STATE_OVERLOAD
#define STOP PROTO_MC_STATE_STOPPED

/* A setpoint goes (the caller's send_setpoints()) when it may and must. */
static uint8_t would_resend(const sup_t *s)
{
    return (uint8_t)(sup_may_send(s) && sup_must_send(s));
}

void test_sup_a_clean_reply_asks_for_nothing(void)
{
    sup_t s;
    int16_t report = 99;
    sup_init(&s);
    CHECK_EQ(sup_on_state(&s, 0, &report), 0);
    CHECK_EQ(report, ST_OK);
    CHECK(sup_may_send(&s));
    CHECK(!sup_must_send(&s));
    CHECK(!sup_pausing(&s));
    CHECK_EQ(s.stops, 0);
    CHECK_EQ(s.trips, 0);
}

void test_sup_a_latched_status_is_read_with_e(void)
{
    sup_t s;
    int16_t report;
    sup_init(&s);
    CHECK_EQ(sup_on_state(&s, ERR, &report), SUP_DO_READ_STATUS);
    CHECK_EQ(report, ST_OK);             /* the code comes with the `e` reply */
    CHECK_EQ(s.state, ERR);
    CHECK_EQ(sup_on_status(&s, ST_CHECKSUM), 0);
    CHECK(sup_may_send(&s));
    CHECK(!sup_rearming(&s));            /* setpoints go with `S` */
}

void test_sup_a_heartbeat_stop_resends_the_setpoint_once(void)
{
    sup_t s;
    int16_t report;
    sup_init(&s);
    /* the loss is over when the poll comes: only STOPPED (and the latched -40) remain */
    CHECK_EQ(sup_on_state(&s, ERR | STOP, &report), SUP_DO_READ_STATUS);
    CHECK_EQ(report, ST_HEARTBEAT_LOST);
    CHECK_EQ(s.stops, 1);
    CHECK(would_resend(&s));
    CHECK(!sup_pausing(&s));
    /* the `W` did not fit the bus queue: the next poll still says STOPPED, one event */
    CHECK_EQ(sup_on_state(&s, STOP, &report), 0);
    CHECK_EQ(report, ST_OK);
    CHECK_EQ(s.stops, 1);
    sup_sent(&s);
    CHECK(!sup_must_send(&s));
    CHECK_EQ(sup_on_state(&s, 0, &report), 0);
    CHECK(!sup_must_send(&s));
    /* a second loss is a second event */
    (void)sup_on_state(&s, STOP, &report);
    CHECK_EQ(report, ST_HEARTBEAT_LOST);
    CHECK_EQ(s.stops, 2);
}

void test_sup_a_lost_heartbeat_holds_and_pauses_until_it_is_back(void)
{
    sup_t s;
    int16_t report;
    uint8_t k;
    sup_init(&s);
    for (k = 0; k < 3; k++) {            /* reported at every poll while it lasts */
        CHECK_EQ(sup_on_state(&s, ERR | HB | STOP, &report) & SUP_DO_STOP_ROBOT, 0);
        CHECK_EQ(report, ST_HEARTBEAT_LOST);
        CHECK(!sup_may_send(&s));        /* a `W` now would start it the instant it is back */
        CHECK(sup_pausing(&s));          /* the other wheel gets 0 meanwhile */
    }
    CHECK_EQ(s.stops, 1);
    (void)sup_on_state(&s, STOP, &report);
    CHECK(!sup_pausing(&s));
    CHECK(would_resend(&s));             /* back: the setpoint goes again */
}

void test_sup_an_overload_trips_halts_and_stops_the_robot_once(void)
{
    sup_t s;
    int16_t report;
    sup_init(&s);
    CHECK_EQ(sup_on_state(&s, ERR | OVL | STOP, &report),
             SUP_DO_READ_STATUS | SUP_DO_HALT | SUP_DO_STOP_ROBOT);
    CHECK_EQ(report, ST_CURRENT_OVERLOAD);
    CHECK_EQ(s.trips, 1);
    CHECK(!sup_may_send(&s));
    CHECK(sup_pausing(&s));
    CHECK_EQ(sup_on_status(&s, ST_CURRENT_OVERLOAD), 0); /* the `e` that follows: no second trip */
    /* after the `H`: still tripped, nothing new, and a STOPPED never restarts it */
    CHECK_EQ(sup_on_state(&s, OVL, &report), 0);
    CHECK_EQ(report, ST_OK);
    CHECK_EQ(sup_on_state(&s, OVL | STOP, &report), 0);
    CHECK_EQ(s.trips, 1);
    CHECK_EQ(s.stops, 0);
    CHECK(!sup_may_send(&s));
}

void test_sup_navigation_never_re_arms_a_trip(void)
{
    sup_t s;
    int16_t report;
    uint16_t k;
    sup_init(&s);
    (void)sup_on_state(&s, OVL | STOP, &report);
    for (k = 0; k < 500; k++) {          /* 5 s of polls while the setpoints change */
        (void)sup_on_state(&s, (uint8_t)(k & 1u ? OVL : OVL | STOP), &report);
        CHECK(!sup_may_send(&s));
        sup_sent(&s);                    /* what a caller ignoring may_send would do */
        CHECK(!sup_may_send(&s));
    }
    /* even a controller that says it is fine again (someone else re-armed it) stays tripped */
    (void)sup_on_state(&s, 0, &report);
    CHECK(!sup_may_send(&s));
    CHECK_EQ(s.trips, 1);
}

void test_sup_the_re_arm_sends_one_w_and_ignores_the_old_trip_until_then(void)
{
    sup_t s;
    int16_t report;
    sup_init(&s);
    (void)sup_on_state(&s, ERR | OVL | STOP, &report);
    CHECK(!sup_rearming(&s));
    sup_rearm(&s);
    CHECK(sup_may_send(&s));
    CHECK(sup_must_send(&s));            /* even a setpoint of 0 goes: it re-arms the guard */
    CHECK(sup_rearming(&s));             /* as `W`, the one command that re-arms */
    CHECK(!sup_pausing(&s));
    /* the poll before that `W` still shows the trip: not a new one */
    CHECK_EQ(sup_on_state(&s, OVL | STOP, &report), 0);
    CHECK_EQ(report, ST_OK);
    CHECK_EQ(sup_on_status(&s, ST_CURRENT_OVERLOAD), 0);
    CHECK_EQ(s.trips, 1);
    sup_sent(&s);
    CHECK(!sup_rearming(&s));            /* once: later setpoints go with `S` again */
    CHECK_EQ(sup_on_state(&s, 0, &report), 0);
    CHECK(sup_may_send(&s));
    CHECK(!sup_must_send(&s));
    /* tripping again after the re-arm is a second trip */
    CHECK_EQ(sup_on_state(&s, OVL | STOP, &report), SUP_DO_HALT | SUP_DO_STOP_ROBOT);
    CHECK_EQ(s.trips, 2);
    /* a re-arm of a controller that is not tripped changes nothing */
    sup_init(&s);
    sup_rearm(&s);
    CHECK(!sup_must_send(&s));
}

void test_sup_minus_30_read_with_e_is_a_trip_a_w_re_armed_unseen(void)
{
    sup_t s;
    int16_t report;
    sup_init(&s);
    /* tripped between a poll and a `W`: the `W` re-armed it, only the latched -30 tells */
    CHECK_EQ(sup_on_state(&s, ERR, &report), SUP_DO_READ_STATUS);
    CHECK_EQ(sup_on_status(&s, ST_CURRENT_OVERLOAD), SUP_DO_HALT | SUP_DO_STOP_ROBOT);
    CHECK_EQ(s.trips, 1);
    CHECK(!sup_may_send(&s));
    CHECK_EQ(sup_on_status(&s, ST_CURRENT_OVERLOAD), 0);
    CHECK_EQ(s.trips, 1);
}

void test_wdt_gate_clears_only_after_a_check_in(void)
{
    wdt_gate_t g;
    uint16_t k;
    wdt_gate_init(&g);
    CHECK_EQ(wdt_gate_tick(&g), 0);      /* no pass yet */
    wdt_gate_checkin(&g);
    CHECK_EQ(wdt_gate_tick(&g), 1);
    CHECK_EQ(wdt_gate_tick(&g), 0);      /* one clear per check-in */
    wdt_gate_checkin(&g);
    wdt_gate_checkin(&g);
    CHECK_EQ(wdt_gate_tick(&g), 1);
    CHECK_EQ(g.longest, 2);              /* two ticks between those two clears */
    for (k = 0; k < 1000; k++) {         /* a hung loop: never again */
        CHECK_EQ(wdt_gate_tick(&g), 0);
    }
    CHECK_EQ(g.since, 255);              /* saturates */
    wdt_gate_checkin(&g);
    CHECK_EQ(wdt_gate_tick(&g), 1);
    CHECK_EQ(g.longest, 255);
    CHECK_EQ(g.since, 0);
}
