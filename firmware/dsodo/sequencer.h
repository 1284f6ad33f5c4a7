/*
 * The seed's UMBmark sequencer, "like a washing machine timer": up to SEQ_STEPS primitives
 * stored in an array ('s'), run from step 0 ('#'), each advanced by its own completion event and
 * overridden by a higher-priority event - an obstacle seen by a sensor.
 *
 *   'H' halt            nav_stop; the next step at once
 *   'S' p1 speed        nav_free_run(p1) mm/s along theta_des; the next step at once (usually a W)
 *   'D' p1 distance     nav_polar(p1) mm along theta_des; done when arrived
 *   'O' p1 heading      absolute heading p1 deg: pivot in place (mode A, vel 0); done when the
 *                       heading has been within SEQ_HEADING_TOL_D10 (1 deg) for
 *                       SEQ_SETTLE_TICKS (10) consecutive ticks
 *   'o' p1 turn         relative turn by p1 deg, the same way
 *   'T' p1 p2 turn_xy   pivot towards the point (p1, p2) mm (heading computed at the step's
 *                       start), done as O; at the point itself (< NAV_ARRIVE_MM) theta_des is kept
 *   'P' p1 p2 goto_xy   nav_goto(p1, p2) mm; done when arrived
 *   'W' p1 wait         p1 ms, read as unsigned (0 .. 65535); navigation keeps running what it
 *                       was doing
 *   'E' end             nav_stop, DONE; so is running past the last step
 * Angles are wrapped, so any int16 degree value is accepted.
 *
 * Obstacle (seq_tick's 'obstacle', from the sensors): on the first tick with obstacle = 1 while
 * RUNNING the state becomes BLOCKED and the robot stops at once (nav_stop). Once the obstacle
 * has not been seen for SEQ_CLEAR_MS (clear_since_ms is the last tick it was seen) the state is
 * RUNNING again and the interrupted step restarts, its navigation command re-issued:
 *   D  nav_polar from the current pose with the remaining distance (the target's projection on
 *      theta_des), so the target stays where it was along the line;
 *   P  nav_goto again; O, T: the heading recomputed (T from the current pose);
 *   o  turns to the heading computed at its first start (not by p1 again);
 *   W  keeps its remaining time (wait_left_ms), counting again from the resume; the navigation
 *      command it was waiting on (the last non-W step before it, e.g. the S of "S 200, W 3000")
 *      is re-issued the same way, so the robot carries on instead of waiting at a standstill.
 * An obstacle outside RUNNING is ignored.
 *
 * Call seq_tick every 10 ms after nav_angle_tick (and after nav_distance_tick on the ticks that
 * have one): commands it issues take effect on the wheels at the next angle tick, except
 * nav_stop, which zeroes vel_r/vel_l at once.
 */
#ifndef DSODO_SEQUENCER_H
#define DSODO_SEQUENCER_H

#include <stdint.h>

#include "nav.h"
#include "odometry.h"

/* Steps of a program: the catalogue's set_step index 0..15. Twice a UMBmark square (a P and a
 * T per corner and the END: 8); 5 bytes of RAM each (docs/dsodo.md "Memory budget"). */
#define SEQ_STEPS 16
#define SEQ_CLEAR_MS 500u           /* the obstacle must be gone this long before resuming */
#define SEQ_HEADING_TOL_D10 10      /* O, o, T: within 1 deg ... */
#define SEQ_SETTLE_TICKS 10u        /* ... for this many consecutive ticks */

enum {
    SEQ_HALT = 'H',
    SEQ_SPEED = 'S',
    SEQ_DISTANCE = 'D',
    SEQ_HEADING = 'O',
    SEQ_TURN = 'o',
    SEQ_TURN_XY = 'T',
    SEQ_GOTO_XY = 'P',
    SEQ_WAIT = 'W',
    SEQ_END = 'E'
};

enum { SEQ_IDLE = 0, SEQ_RUNNING = 1, SEQ_BLOCKED = 2, SEQ_DONE = 3 };

/* The steps are stored as three arrays, not as an array of {prim, p1, p2}: on the dsPIC such a
 * struct is 6 bytes (p1 on an even address), the arrays take the 5 a step needs. */
typedef struct {
    int16_t p1[SEQ_STEPS], p2[SEQ_STEPS];
    uint8_t prim[SEQ_STEPS];
    uint8_t state, pc;
    uint32_t t_step_ms;     /* when the current step started */
    uint16_t wait_left_ms;  /* a WAIT (at most 65535 ms) interrupted by an obstacle keeps its
                               remaining time */
    uint16_t clear_since_ms; /* the low 16 bits of the last tick the obstacle was seen: the
                                500 ms that must follow are measured wrap-safe in 16 bits */
    uint8_t settled;        /* ticks the heading has been within tolerance */
} seq_t;

/* All steps END, IDLE. */
void seq_init(seq_t *s);
/* Store a step: 0, or -1 for an index >= SEQ_STEPS or an unknown primitive (nothing stored). */
int8_t seq_store(seq_t *s, uint8_t index, uint8_t prim, int16_t p1, int16_t p2);
/* Run from step 0 (its command issued now); the steps are kept for another start. */
void seq_start(seq_t *s, nav_t *n, const odo_t *pose, uint32_t now_ms);
/* nav_stop, IDLE. */
void seq_abort(seq_t *s, nav_t *n);
/* Every 10 ms after nav_angle_tick; see above. Times are wrap-safe (uint32 differences). */
void seq_tick(seq_t *s, nav_t *n, const odo_t *pose, uint32_t now_ms, uint8_t obstacle);

#endif /* DSODO_SEQUENCER_H */
