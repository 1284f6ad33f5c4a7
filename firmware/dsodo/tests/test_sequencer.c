/* The UMBmark sequencer: each primitive's completion, the end, obstacles and a square path. */
#include <math.h>
#include <stdlib.h>

#include "sequencer.h"
#include "sim.h"
#include "test_cases.h"
#include "unit_test.h"

static double dist_to(const odo_t *o, double x, double y)
{
    double dx = (double)o->x_mm - x;
    double dy = (double)o->y_mm - y;
    return sqrt(dx * dx + dy * dy);
}

/* ticks until the sequencer leaves step 'pc' (or stops running), at most max_ms */
static uint32_t run_step(sim_t *s, uint8_t pc, uint32_t max_ms)
{
    uint32_t start = s->now_ms;
    while (s->now_ms - start < max_ms && s->seq->state == SEQ_RUNNING && s->seq->pc == pc) {
        sim_tick(s, 0);
    }
    return s->now_ms - start;
}

void test_seq_init_ends_everywhere_and_store_checks_its_input(void)
{
    seq_t q;
    uint8_t i;
    seq_init(&q);
    CHECK_EQ(q.state, SEQ_IDLE);
    for (i = 0; i < SEQ_STEPS; i++) {
        CHECK_EQ(q.prim[i], SEQ_END);
    }
    CHECK_EQ(seq_store(&q, 0, SEQ_GOTO_XY, 1000, -200), 0);
    CHECK_EQ(q.prim[0], 'P');
    CHECK_EQ(q.p1[0], 1000);
    CHECK_EQ(q.p2[0], -200);
    CHECK_EQ(seq_store(&q, SEQ_STEPS - 1, SEQ_WAIT, 5, 0), 0);
    CHECK_EQ(seq_store(&q, SEQ_STEPS, SEQ_WAIT, 5, 0), -1);
    CHECK_EQ(seq_store(&q, 255, SEQ_HALT, 0, 0), -1);
    CHECK_EQ(seq_store(&q, 1, 'X', 0, 0), -1);
    CHECK_EQ(seq_store(&q, 1, 0, 0, 0), -1);
    CHECK_EQ(q.prim[1], SEQ_END);
}

void test_seq_end_stops_and_is_done(void)
{
    sim_t s;
    seq_t q;
    seq_init(&q);
    sim_init(&s, &q);
    nav_free_run(&s.nav, 200);
    seq_start(&q, &s.nav, &s.odo, s.now_ms);
    CHECK_EQ(q.state, SEQ_DONE);
    CHECK_EQ(s.nav.mode, NAV_STOP);
    CHECK_EQ(s.nav.vel_r, 0);
    /* running past the last of the SEQ_STEPS steps ends as well */
    seq_init(&q);
    {
        uint8_t i;
        for (i = 0; i < SEQ_STEPS; i++) {
            seq_store(&q, i, SEQ_SPEED, (int16_t)(10 * i), 0);
        }
    }
    seq_start(&q, &s.nav, &s.odo, s.now_ms);
    CHECK_EQ(q.state, SEQ_DONE);
    CHECK_EQ(s.nav.mode, NAV_STOP);
    /* and the last step waiting, then the end of the array */
    seq_init(&q);
    seq_store(&q, SEQ_STEPS - 1, SEQ_WAIT, 100, 0);
    {
        uint8_t i;
        for (i = 0; i < SEQ_STEPS - 1; i++) {
            seq_store(&q, i, SEQ_HALT, 0, 0);
        }
    }
    seq_start(&q, &s.nav, &s.odo, s.now_ms);
    CHECK_EQ(q.pc, SEQ_STEPS - 1);
    CHECK(sim_run_until_done(&s, 200));
    CHECK_EQ(q.state, SEQ_DONE);
}

void test_seq_halt_and_speed_advance_at_once(void)
{
    sim_t s;
    seq_t q;
    seq_init(&q);
    seq_store(&q, 0, SEQ_HALT, 0, 0);
    seq_store(&q, 1, SEQ_SPEED, 250, 0);
    seq_store(&q, 2, SEQ_WAIT, 1000, 0);
    sim_init(&s, &q);
    seq_start(&q, &s.nav, &s.odo, s.now_ms);
    CHECK_EQ(q.state, SEQ_RUNNING);
    CHECK_EQ(q.pc, 2);
    CHECK_EQ(s.nav.mode, NAV_FREE);
    CHECK_EQ(s.nav.vel_des, 250);
}

void test_seq_wait_completes_after_its_time_driving_on(void)
{
    sim_t s;
    seq_t q;
    seq_init(&q);
    seq_store(&q, 0, SEQ_SPEED, 200, 0);
    seq_store(&q, 1, SEQ_WAIT, 500, 0);
    seq_store(&q, 2, SEQ_HALT, 0, 0);
    sim_init(&s, &q);
    seq_start(&q, &s.nav, &s.odo, s.now_ms);
    while (s.now_ms < 490) {
        sim_tick(&s, 0);
    }
    CHECK_EQ(q.pc, 1);
    CHECK_EQ(s.nav.vel_r, 200);
    sim_tick(&s, 0);
    CHECK_EQ(s.now_ms, 500);
    CHECK_EQ(q.state, SEQ_DONE);
    CHECK_EQ(s.nav.vel_r, 0);
    CHECK_NEAR(s.odo.x_mm, 200.0 * 0.49, 0.1);   /* 49 ticks at 200 mm/s */
    /* a wait is unsigned: -1 is 65535 ms */
    seq_init(&q);
    seq_store(&q, 0, SEQ_WAIT, -1, 0);
    seq_start(&q, &s.nav, &s.odo, s.now_ms);
    CHECK_EQ(q.wait_left_ms, 65535);
}

void test_seq_heading_completes_after_ten_settled_ticks(void)
{
    sim_t s;
    seq_t q;
    uint32_t t_reached = 0;
    seq_init(&q);
    seq_store(&q, 0, SEQ_HEADING, 90, 0);
    sim_init(&s, &q);
    seq_start(&q, &s.nav, &s.odo, s.now_ms);
    CHECK_EQ(s.nav.mode, NAV_FREE);
    CHECK_EQ(s.nav.vel_des, 0);
    CHECK_EQ(s.nav.theta_des, 900);
    while (q.state == SEQ_RUNNING && s.now_ms < 20000) {
        sim_tick(&s, 0);
        if (t_reached == 0 && nav_heading_reached(&s.nav, &s.odo, 10)) {
            t_reached = s.now_ms;
        }
    }
    CHECK_EQ(q.state, SEQ_DONE);
    CHECK(t_reached != 0);
    CHECK(s.now_ms - t_reached >= 90);   /* the 10th consecutive tick in tolerance */
    CHECK(abs(odo_theta_d10(&s.odo) - 900) <= 10);
    CHECK(dist_to(&s.odo, 0.0, 0.0) < 0.01);   /* pivoted in place */
}

void test_seq_relative_turn_adds_to_the_heading(void)
{
    sim_t s;
    seq_t q;
    seq_init(&q);
    seq_store(&q, 0, SEQ_TURN, -120, 0);
    seq_store(&q, 1, SEQ_TURN, 400, 0);   /* +40 deg after wrapping */
    sim_init(&s, &q);
    odo_set_pose(&s.odo, 0.0f, 0.0f, 30.0f * ODO_PI / 180.0f);
    nav_set_heading(&s.nav, odo_theta_d10(&s.odo));
    seq_start(&q, &s.nav, &s.odo, s.now_ms);
    CHECK_EQ(s.nav.theta_des, -900);
    CHECK_EQ(run_step(&s, 0, 20000) < 20000, 1);
    CHECK(abs(odo_theta_d10(&s.odo) + 900) <= 10);
    CHECK_EQ(s.nav.theta_des, -500);
    CHECK(sim_run_until_done(&s, 20000));
    CHECK(abs(odo_theta_d10(&s.odo) + 500) <= 10);
}

void test_seq_turn_xy_faces_the_point(void)
{
    sim_t s;
    seq_t q;
    seq_init(&q);
    seq_store(&q, 0, SEQ_TURN_XY, -1000, 1000);
    seq_store(&q, 1, SEQ_TURN_XY, 0, 0);    /* at the point itself: heading kept */
    sim_init(&s, &q);
    seq_start(&q, &s.nav, &s.odo, s.now_ms);
    CHECK_EQ(s.nav.theta_des, 1350);
    CHECK(sim_run_until_done(&s, 20000));
    CHECK(abs(odo_theta_d10(&s.odo) - 1350) <= 10);
    CHECK(dist_to(&s.odo, 0.0, 0.0) < 0.01);
}

void test_seq_distance_and_goto_complete_when_arrived(void)
{
    sim_t s;
    seq_t q;
    uint32_t t;
    seq_init(&q);
    seq_store(&q, 0, SEQ_HEADING, 45, 0);
    seq_store(&q, 1, SEQ_DISTANCE, 500, 0);
    seq_store(&q, 2, SEQ_GOTO_XY, 0, 600);
    seq_store(&q, 3, SEQ_WAIT, 100, 0);
    sim_init(&s, &q);
    seq_start(&q, &s.nav, &s.odo, s.now_ms);
    CHECK(run_step(&s, 0, 20000) < 20000);
    CHECK_EQ(q.pc, 1);
    CHECK_EQ(s.nav.mode, NAV_POLAR);
    t = run_step(&s, 1, 20000);
    CHECK(t < 20000);
    CHECK(s.nav.arrived || q.pc == 2);
    CHECK(dist_to(&s.odo, 500.0 * cos(ODO_PI / 4.0), 500.0 * sin(ODO_PI / 4.0)) < NAV_ARRIVE_MM);
    CHECK_EQ(q.pc, 2);
    CHECK_EQ(s.nav.mode, NAV_CARTESIAN);
    CHECK(run_step(&s, 2, 20000) < 20000);
    CHECK(dist_to(&s.odo, 0.0, 600.0) < NAV_ARRIVE_MM);
    CHECK_EQ(q.pc, 3);
    CHECK(sim_run_until_done(&s, 1000));
}

void test_seq_obstacle_blocks_and_resumes_after_500_ms(void)
{
    sim_t s;
    seq_t q;
    float x_blocked;
    seq_init(&q);
    seq_store(&q, 0, SEQ_GOTO_XY, 1000, 0);
    sim_init(&s, &q);
    seq_start(&q, &s.nav, &s.odo, s.now_ms);
    while (s.now_ms < 1000) {
        sim_tick(&s, 0);
    }
    CHECK(s.nav.vel_r > 0);
    /* the first tick with the obstacle stops the robot */
    sim_tick(&s, 1);
    CHECK_EQ(q.state, SEQ_BLOCKED);
    CHECK_EQ(s.nav.vel_r, 0);
    CHECK_EQ(s.nav.vel_l, 0);
    x_blocked = s.odo.x_mm;
    while (s.now_ms < 1300) {
        sim_tick(&s, 1);
    }
    CHECK_EQ(q.clear_since_ms, 1300);
    /* clear: still blocked for 500 ms, then the goto again */
    while (s.now_ms < 1790) {
        sim_tick(&s, 0);
        CHECK_EQ(q.state, SEQ_BLOCKED);
    }
    CHECK(s.odo.x_mm == x_blocked);
    sim_tick(&s, 0);
    CHECK_EQ(s.now_ms, 1800);
    CHECK_EQ(q.state, SEQ_RUNNING);
    CHECK_EQ(q.pc, 0);
    CHECK_EQ(s.nav.mode, NAV_CARTESIAN);
    /* an obstacle seen again restarts the 500 ms */
    sim_tick(&s, 1);
    CHECK_EQ(q.state, SEQ_BLOCKED);
    sim_tick(&s, 0);
    sim_tick(&s, 1);
    while (s.now_ms < 1830 + 490) {   /* seen last at 1830 */
        sim_tick(&s, 0);
        CHECK_EQ(q.state, SEQ_BLOCKED);
    }
    sim_tick(&s, 0);
    CHECK_EQ(q.state, SEQ_RUNNING);
    CHECK(sim_run_until_done(&s, 20000));
    CHECK(dist_to(&s.odo, 1000.0, 0.0) < NAV_ARRIVE_MM);
}

void test_seq_obstacle_during_distance_keeps_the_target(void)
{
    sim_t s;
    seq_t q;
    int i;
    seq_init(&q);
    seq_store(&q, 0, SEQ_HEADING, -90, 0);
    seq_store(&q, 1, SEQ_DISTANCE, 800, 0);
    sim_init(&s, &q);
    seq_start(&q, &s.nav, &s.odo, s.now_ms);
    run_step(&s, 0, 20000);
    CHECK_EQ(q.pc, 1);
    while (s.odo.y_mm > -300.0f) {
        sim_tick(&s, 0);
    }
    for (i = 0; i < 20; i++) {
        sim_tick(&s, 1);
    }
    CHECK_EQ(q.state, SEQ_BLOCKED);
    for (i = 0; i < 50; i++) {
        sim_tick(&s, 0);
    }
    CHECK_EQ(q.state, SEQ_RUNNING);
    CHECK_EQ(s.nav.mode, NAV_POLAR);
    CHECK_NEAR(s.nav.y_des, -800.0, 2.0);   /* the remaining distance, not 800 more */
    CHECK(sim_run_until_done(&s, 20000));
    CHECK(dist_to(&s.odo, 0.0, -800.0) < NAV_ARRIVE_MM);
}

void test_seq_wait_keeps_its_remaining_time(void)
{
    sim_t s;
    seq_t q;
    seq_init(&q);
    seq_store(&q, 0, SEQ_SPEED, 100, 0);
    seq_store(&q, 1, SEQ_WAIT, 1000, 0);
    seq_store(&q, 2, SEQ_HALT, 0, 0);
    sim_init(&s, &q);
    seq_start(&q, &s.nav, &s.odo, s.now_ms);   /* t = 0 */
    while (s.now_ms < 290) {
        sim_tick(&s, 0);
    }
    sim_tick(&s, 1);                           /* t = 300: 700 ms left */
    CHECK_EQ(q.state, SEQ_BLOCKED);
    CHECK_EQ(q.wait_left_ms, 700);
    while (s.now_ms < 400) {
        sim_tick(&s, 1);
    }
    while (s.now_ms < 900) {                   /* clear since 400: resumes at 900 */
        sim_tick(&s, 0);
    }
    CHECK_EQ(q.state, SEQ_RUNNING);
    CHECK_EQ(q.pc, 1);
    CHECK_EQ(s.nav.mode, NAV_FREE);            /* the S it was waiting on, again */
    CHECK_EQ(s.nav.vel_des, 100);
    while (s.now_ms < 1590) {
        sim_tick(&s, 0);
        CHECK_EQ(q.state, SEQ_RUNNING);
    }
    sim_tick(&s, 0);                           /* 900 + 700 */
    CHECK_EQ(q.state, SEQ_DONE);
    CHECK_NEAR(s.odo.x_mm, 100.0 * (0.29 + 0.69), 0.1);
}

void test_seq_obstacle_is_ignored_unless_running(void)
{
    sim_t s;
    seq_t q;
    seq_init(&q);
    sim_init(&s, &q);
    sim_tick(&s, 1);
    CHECK_EQ(q.state, SEQ_IDLE);
    seq_start(&q, &s.nav, &s.odo, s.now_ms);
    sim_tick(&s, 1);
    CHECK_EQ(q.state, SEQ_DONE);
}

void test_seq_abort_stops_and_idles(void)
{
    sim_t s;
    seq_t q;
    seq_init(&q);
    seq_store(&q, 0, SEQ_SPEED, 300, 0);
    seq_store(&q, 1, SEQ_WAIT, 5000, 0);
    sim_init(&s, &q);
    seq_start(&q, &s.nav, &s.odo, s.now_ms);
    sim_tick(&s, 0);
    CHECK_EQ(s.nav.vel_r, 300);
    seq_abort(&q, &s.nav);
    CHECK_EQ(q.state, SEQ_IDLE);
    CHECK_EQ(s.nav.vel_r, 0);
    CHECK_EQ(s.nav.mode, NAV_STOP);
    sim_tick(&s, 0);
    CHECK_EQ(s.nav.vel_r, 0);
    /* the steps are kept for another start */
    seq_start(&q, &s.nav, &s.odo, s.now_ms);
    CHECK_EQ(s.nav.vel_des, 300);
}

void test_seq_square_path_closes_within_20_mm(void)
{
    static const int16_t corner[4][2] = {{1000, 0}, {1000, 1000}, {0, 1000}, {0, 0}};
    static const int16_t heading[4] = {0, 900, -1800, -900};
    sim_t s;
    seq_t q;
    uint8_t i, k = 0;
    seq_init(&q);
    for (i = 0; i < 4; i++) {
        seq_store(&q, k++, SEQ_TURN_XY, corner[i][0], corner[i][1]);
        seq_store(&q, k++, SEQ_GOTO_XY, corner[i][0], corner[i][1]);
    }
    seq_store(&q, k++, SEQ_HEADING, 0, 0);
    sim_init(&s, &q);
    seq_start(&q, &s.nav, &s.odo, s.now_ms);
    for (i = 0; i < 4; i++) {
        run_step(&s, (uint8_t)(2 * i), 30000);
        /* faced the corner (from where the last P arrived, so within a degree or so) */
        CHECK(abs(nav_wrap_d10((int32_t)s.nav.theta_des - heading[i])) <= 20);
        CHECK(abs(nav_wrap_d10((int32_t)odo_theta_d10(&s.odo) - heading[i])) <= 30);
        run_step(&s, (uint8_t)(2 * i + 1), 30000);
        CHECK(dist_to(&s.odo, corner[i][0], corner[i][1]) < NAV_ARRIVE_MM);
    }
    CHECK(sim_run_until_done(&s, 30000));
    CHECK(dist_to(&s.odo, 0.0, 0.0) < 20.0);
    CHECK(abs(odo_theta_d10(&s.odo)) <= 10);
    CHECK(s.now_ms < 60000);
}
