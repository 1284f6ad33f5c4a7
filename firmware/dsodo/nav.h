/*
 * Navigation: the seed's three modes with nested PIDs on top of the motor controllers' speed
 * loops.
 *
 *   mode A (NAV_FREE)       free running: mean speed vel_des as set, heading theta_des as set
 *                           ('S', 'O', 'o'); with vel_des 0 the robot pivots in place.
 *   mode B (NAV_CARTESIAN)  go to (x_des, y_des) ('P').
 *   mode C (NAV_POLAR)      go a distance along theta_des ('D'): the target is computed once
 *                           from the pose at the command, then it is driven to as in mode B.
 *
 * Angle loop, every 10 ms (nav_angle_tick): e = wrap(theta_des - theta_mes) in degrees x 10,
 * delta_v = angle PID(e), vel_r = vel_des + delta_v, vel_l = vel_des - delta_v (each within
 * +-NAV_WHEEL_MAX). The seed's DeltaV is "added to VelDes for one wheel and subtracted from the
 * other"; in this frame (theta counter-clockwise positive, dtheta = (S_R - S_L) / b) it is added
 * to the RIGHT wheel: a positive error (theta_des counter-clockwise of theta_mes) speeds the
 * right wheel up and slows the left one, turning the robot counter-clockwise towards theta_des.
 *
 * Distance loop, every 50 ms, modes B/C only (nav_distance_tick): dist_mes = |target - pose|
 * and theta_des = atan2 towards the target; vel_des = distance PID(dist_mes, the reference being
 * 0: the error is the distance still to go), limited to [0, v_max] and multiplied by
 * cos(heading error) - 0 beyond 90 deg - so the robot first turns towards the target, then
 * accelerates. Closer than NAV_FREEZE_MM the heading is frozen (atan2 of a target a few mm away
 * swings wildly and would spin the robot; a target that close at the command is still aimed at
 * once), and since the course can no longer be corrected there the robot only moves while
 * within NAV_FREEZE_TURN_D10 (10 deg) of it. Arrived (latched until the next command; vel_des 0,
 * the angle loop still holds theta_des) when dist_mes < NAV_ARRIVE_MM - or, heading frozen, when
 * the target is no longer ahead (its projection on theta_des <= 0): that is the closest approach,
 * so a lateral miss of more than NAV_ARRIVE_MM inside the freeze circle stops there instead of
 * driving on or turning round.
 *
 * Supervisor PIDs are integer with gains x 10000 (as 'k' and 'J' send them):
 *   out = (kp e + ki sum(e) + kd (e - e_prev)) / 10000, rounded half away from zero,
 * each product in int32 (|e| <= 32767, |gain| <= 32768: |kd (e - e_prev)| <= 2 147 418 112) and
 * the three quotients and remainders combined without ever forming the 32-bit-overflowing sum.
 * sum(e) is clamped to +-out_max x 10000 / |ki| (anti-windup: the integral term alone never
 * exceeds the output limit), the output saturated to +-out_max (0 .. 32767). The first step
 * after a reset has no derivative kick (e_prev := e). No int64: cheap on the 16-bit core.
 *
 * Defaults (nav_init), all settable at run time:
 *   angle PID  kp 1667 (0.1667 mm/s per 0.1 deg: 150 mm/s of delta_v at 90 deg), ki 0, kd 0,
 *              out_max 300 mm/s. P alone is first order with the ideal wheel response (time
 *              constant b pi / (2 kp 1800) = 0.97 s for the Rino's b = 185.2 mm); the integral
 *              winds up on every big turn (a 180 deg turn sums ~3e5), so it is off by default.
 *   distance   kp 10000 (1 mm/s per mm: vel_des reaches v_max = 300 mm/s beyond 300 mm), ki 0,
 *   PID        kd 0, out_max NAV_WHEEL_MAX; the approach is exponential with a 1 s time constant.
 *   v_max 300 mm/s, NAV_ARRIVE_MM 10, NAV_FREEZE_MM 50.
 *
 * Integer arithmetic assumes nothing of int: every product is widened to int32 first.
 */
#ifndef DSODO_NAV_H
#define DSODO_NAV_H

#include <stdint.h>

#include "odometry.h"

#define NAV_ARRIVE_MM 10      /* B/C: arrived closer than this */
#define NAV_FREEZE_MM 50      /* B/C: heading towards the target frozen closer than this */
#define NAV_FREEZE_TURN_D10 100  /* B/C frozen: no speed beyond 10 deg of heading error */
#define NAV_V_MAX 300         /* mm/s, default cruise limit of B/C */
#define NAV_WHEEL_MAX 999     /* mm/s, the motor controllers' 'W' range */
#define NAV_PID_SCALE 10000L  /* gains are x 10000 */
#define NAV_PID_OUT_LIMIT 32767L

#define NAV_ANGLE_KP 1667
#define NAV_ANGLE_KI 0
#define NAV_ANGLE_KD 0
#define NAV_ANGLE_OUT_MAX 300L
#define NAV_DIST_KP 10000
#define NAV_DIST_KI 0
#define NAV_DIST_KD 0
#define NAV_DIST_OUT_MAX ((int32_t)NAV_WHEEL_MAX)

#define NAV_ANGLE_TICK_MS 10
#define NAV_DISTANCE_TICK_MS 50

typedef struct {
    int16_t kp, ki, kd;
    int32_t sum;
    int16_t prev;     /* the last error, clamped to +-32767 */
    int16_t out_max;  /* 0 .. NAV_PID_OUT_LIMIT */
    uint8_t primed;
} nav_pid_t;

/* Gains (x 10000), output limit (clamped to 0 .. NAV_PID_OUT_LIMIT); state reset. */
void nav_pid_init(nav_pid_t *p, int16_t kp, int16_t ki, int16_t kd, int32_t out_max);
/* New gains ('k', 'J'), state kept; the sum is re-clamped on the next step. */
void nav_pid_set_gains(nav_pid_t *p, int16_t kp, int16_t ki, int16_t kd);
/* Sum and previous error cleared; the next step has no derivative term. */
void nav_pid_reset(nav_pid_t *p);
/* One step; error clamped to +-32767. Returns the output within +-out_max. */
int32_t nav_pid_step(nav_pid_t *p, int32_t error);

enum { NAV_STOP = 0, NAV_FREE = 1, NAV_CARTESIAN = 2, NAV_POLAR = 3 };  /* seed modes A, B, C */

/* The members are ordered widest first: on the dsPIC a byte between two words costs a byte of
 * padding (docs/dsodo.md "Memory budget"). */
typedef struct {
    float x_des, y_des;    /* mm, B/C target */
    float dist_mes;        /* mm to the target, B/C; < 0 until the first distance tick */
    int16_t vel_des;       /* mm/s mean speed: mode A as set; B/C from the distance PID */
    int16_t v_max;         /* mm/s cruise limit of B/C (default NAV_V_MAX 300) */
    int16_t theta_des;     /* deg x 10 */
    int16_t delta_v;       /* mm/s, angle PID output */
    int16_t vel_r, vel_l;  /* wheel setpoints for the motor controllers, mm/s, within +-999 */
    uint8_t mode;
    uint8_t arrived;       /* B/C: target reached (dist < NAV_ARRIVE_MM); vel 0 then */
    nav_pid_t angle, dist;
} nav_t;

/* Default gains and limits, theta_des 0, NAV_STOP. After odo_set_pose() call
 * nav_set_heading(n, odo_theta_d10(pose)) or the next mode A turns back to the old heading. */
void nav_init(nav_t *n);
/* vel_des 0, mode STOP: wheel setpoints 0 at once, PIDs reset. Target and theta_des kept. */
void nav_stop(nav_t *n);
/* Mode A at theta_des with this mean speed (clamped to +-NAV_WHEEL_MAX). */
void nav_free_run(nav_t *n, int16_t speed);
/* theta_des, absolute, wrapped to [-1800, 1800). The mode is kept (B/C overwrite theta_des on
 * their next distance tick). */
void nav_set_heading(nav_t *n, int16_t theta_d10);
/* theta_des += delta, wrapped. */
void nav_turn_by(nav_t *n, int16_t delta_d10);
/* Mode B to (x, y) mm: not arrived, distance PID reset, vel_des 0 until the first distance tick. */
void nav_goto(nav_t *n, float x_mm, float y_mm);
/* Mode C: target = pose + dist along theta_des (computed here, once), then as mode B. A
 * negative distance puts the target behind: the robot turns round and drives to it. */
void nav_polar(nav_t *n, const odo_t *pose, int16_t dist_mm);
/* Every 10 ms, see above. In NAV_STOP: delta_v and both wheels 0, PIDs reset. */
void nav_angle_tick(nav_t *n, const odo_t *pose);
/* Every 50 ms, modes B/C only (nothing in A or STOP), see above. */
void nav_distance_tick(nav_t *n, const odo_t *pose);
/* |wrap(theta_des - theta_mes)| <= tol (deg x 10). */
uint8_t nav_heading_reached(const nav_t *n, const odo_t *pose, int16_t tol_d10);

/* Helpers (deg x 10 <-> rad, wrapping), shared with the sequencer and the drivers. */
int16_t nav_wrap_d10(int32_t a_d10);
int16_t nav_rad_to_d10(float rad);
float nav_d10_to_rad(int16_t a_d10);

#endif /* DSODO_NAV_H */
