#include "robot.h"

#include <math.h>

#include "robot_defaults.h"

odo_t robot_odo;
fieldmap_t robot_map;
nav_t robot_nav;
seq_t robot_seq;
uint8_t robot_obstacle;
uint8_t robot_start_pending;
int16_t robot_pulses_r, robot_pulses_l;
uint16_t robot_cycles;
int16_t robot_x_mm, robot_y_mm, robot_theta_d10;

/* Nearest integer, halves away from zero (the C30 library has no lroundf). */
static int32_t round_mm(float v)
{
    return (int32_t)(v < 0.0f ? v - 0.5f : v + 0.5f);
}

static int16_t sat16(float v)
{
    if (v > 32767.0f) {
        return 32767;
    }
    if (v < -32768.0f) {
        return -32768;
    }
    return (int16_t)round_mm(v);
}

static int16_t clamp16(int32_t v)
{
    return (int16_t)(v > 32767L ? 32767L : (v < -32768L ? -32768L : v));
}

void robot_set_geometry(int32_t axle_um, int32_t ksp_r_e9, int32_t ksp_l_e9)
{
    odo_set_geometry(&robot_odo, (float)axle_um / 1000.0f, (float)ksp_r_e9 * 1e-9f,
                     (float)ksp_l_e9 * 1e-9f);
}

void robot_init(void)
{
    odo_init(&robot_odo, (float)ROBOT_AXLE_UM / 1000.0f, (float)ROBOT_KSP_R_E9 * 1e-9f,
             (float)ROBOT_KSP_L_E9 * 1e-9f);
    map_init(&robot_map);
    nav_init(&robot_nav);
    seq_init(&robot_seq);
    robot_obstacle = 0;
    robot_start_pending = 0;
    robot_pulses_r = 0;
    robot_pulses_l = 0;
    robot_cycles = 0;
    robot_x_mm = 0;
    robot_y_mm = 0;
    robot_theta_d10 = 0;
    (void)map_visit(&robot_map, 0, 0);
}

void robot_stop(void)
{
    if (robot_seq.state == SEQ_RUNNING || robot_seq.state == SEQ_BLOCKED) {
        seq_abort(&robot_seq, &robot_nav);
    }
    robot_start_pending = 0; /* a `#` not started yet does not start either */
    nav_stop(&robot_nav);
}

/* The sensor looks ahead: its obstacle goes on the map that far in front of the robot. Not
 * inlined into robot_cycle: its float temporaries would stay in the cycle's frame under the
 * sequencer's deepest call (docs/dsodo.md "Memory budget"). */
static void __attribute__((noinline)) mark_obstacle(void)
{
    float ahead = (float)ROBOT_SENSOR_AHEAD_MM;
    float x = robot_odo.x_mm + ahead * cosf(robot_odo.theta_rad);
    float y = robot_odo.y_mm + ahead * sinf(robot_odo.theta_rad);
    (void)map_mark(&robot_map, (int32_t)round_mm(x), (int32_t)round_mm(y), MAP_OBSTACLE);
}

void robot_cycle(uint32_t now_ms, int32_t counts_r, int32_t counts_l, uint8_t obstacle)
{
    /* A `#` starts the program here, from the pose before this cycle's update: its first
     * command reaches the wheels with this cycle's PIDs, as if it had started at once (the
     * command handler does not run the sequencer itself: its stack stays shallow, docs/dsodo.md
     * "Memory budget"). */
    if (robot_start_pending) {
        robot_start_pending = 0;
        seq_start(&robot_seq, &robot_nav, &robot_odo, now_ms);
    }
    robot_pulses_r = clamp16(counts_r);
    robot_pulses_l = clamp16(counts_l);
    (void)odo_update(&robot_odo, counts_r, counts_l);
    robot_x_mm = sat16(robot_odo.x_mm);
    robot_y_mm = sat16(robot_odo.y_mm);
    robot_theta_d10 = odo_theta_d10(&robot_odo);
    (void)map_visit(&robot_map, (int32_t)round_mm(robot_odo.x_mm),
                    (int32_t)round_mm(robot_odo.y_mm));

    if (obstacle && !robot_obstacle) {
        mark_obstacle();
    }
    robot_obstacle = obstacle;

    if (++robot_cycles % ROBOT_DISTANCE_EVERY == 0u) {
        nav_distance_tick(&robot_nav, &robot_odo);
    }
    nav_angle_tick(&robot_nav, &robot_odo);
    if (robot_seq.state == SEQ_RUNNING || robot_seq.state == SEQ_BLOCKED) {
        seq_tick(&robot_seq, &robot_nav, &robot_odo, now_ms, obstacle);
    } else if (obstacle && robot_nav.vel_des > 0) {
        /* no sequence to decide: an obstacle ahead stops any forward motion */
        nav_stop(&robot_nav);
        nav_angle_tick(&robot_nav, &robot_odo);
    }
}
