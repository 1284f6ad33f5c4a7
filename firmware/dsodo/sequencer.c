#include "sequencer.h"

#include <math.h>

static uint8_t known_primitive(uint8_t prim)
{
    switch (prim) {
    case SEQ_HALT:
    case SEQ_SPEED:
    case SEQ_DISTANCE:
    case SEQ_HEADING:
    case SEQ_TURN:
    case SEQ_TURN_XY:
    case SEQ_GOTO_XY:
    case SEQ_WAIT:
    case SEQ_END:
        return 1;
    default:
        return 0;
    }
}

/* Degrees (any int16) to wrapped degrees x 10. */
static int16_t deg_to_d10(int16_t deg)
{
    return nav_wrap_d10((int32_t)(deg % 360) * 10L);
}

/* D resumed: the target's distance ahead along theta_des from the current pose. */
static int16_t remaining_mm(const nav_t *n, const odo_t *pose)
{
    float th = nav_d10_to_rad(n->theta_des);
    float ahead = (n->x_des - pose->x_mm) * cosf(th) + (n->y_des - pose->y_mm) * sinf(th);
    if (ahead >= 32767.0f) {
        return 32767;
    }
    if (ahead <= -32767.0f) {
        return -32767;
    }
    return (int16_t)(ahead >= 0.0f ? (int32_t)(ahead + 0.5f) : -(int32_t)(-ahead + 0.5f));
}

static void finish(seq_t *s, nav_t *n)
{
    nav_stop(n);
    s->state = SEQ_DONE;
}

/* The navigation command of step i (none for W and E); 1 if the step completes at once. On a
 * resume D goes on with its remaining distance and o keeps the heading it already set. */
static uint8_t command(const seq_t *s, uint8_t i, nav_t *n, const odo_t *pose, uint8_t resume)
{
    int16_t p1 = s->p1[i];

    switch (s->prim[i]) {
    case SEQ_HALT:
        nav_stop(n);
        return 1;
    case SEQ_SPEED:
        nav_free_run(n, p1);
        return 1;
    case SEQ_DISTANCE:
        nav_polar(n, pose, resume ? remaining_mm(n, pose) : p1);
        return 0;
    case SEQ_HEADING:
        nav_free_run(n, 0);
        nav_set_heading(n, deg_to_d10(p1));
        return 0;
    case SEQ_TURN:
        nav_free_run(n, 0);
        if (!resume) {
            nav_turn_by(n, deg_to_d10(p1));
        }
        return 0;
    case SEQ_TURN_XY: {
        float dx = (float)p1 - pose->x_mm;
        float dy = (float)s->p2[i] - pose->y_mm;
        nav_free_run(n, 0);
        if (dx * dx + dy * dy >= (float)NAV_ARRIVE_MM * (float)NAV_ARRIVE_MM) {
            nav_set_heading(n, nav_rad_to_d10(atan2f(dy, dx)));
        }
        return 0;
    }
    case SEQ_GOTO_XY:
        nav_goto(n, (float)p1, (float)s->p2[i]);
        return 0;
    default: /* SEQ_WAIT, SEQ_END: no navigation command */
        return 0;
    }
}

/* A W resumed after an obstacle: navigation had been doing what the last step before it with a
 * navigation command had started (e.g. the S of "S 200, W 3000"); that command again. */
static void resume_wait(const seq_t *s, nav_t *n, const odo_t *pose)
{
    uint8_t i = s->pc;
    while (i > 0) {
        i--;
        if (s->prim[i] != SEQ_WAIT) {
            (void)command(s, i, n, pose, 1);
            return;
        }
    }
}

/* Start (or, resume = 1, restart after an obstacle) the current step; 1 if it completes at
 * once and the next one follows. */
static uint8_t issue(seq_t *s, nav_t *n, const odo_t *pose, uint32_t now_ms, uint8_t resume)
{
    uint8_t prim = s->prim[s->pc];
    s->t_step_ms = now_ms;
    s->settled = 0;
    if (prim == SEQ_END) {
        finish(s, n);
        return 0;
    }
    if (prim == SEQ_WAIT) {
        if (resume) {
            resume_wait(s, n, pose); /* wait_left_ms is what was left at the block */
        } else {
            s->wait_left_ms = (uint16_t)s->p1[s->pc];
        }
        return 0;
    }
    return command(s, s->pc, n, pose, resume);
}

/* Issue steps from pc on until one has to wait for its completion (or the program ends). */
static void run_from_pc(seq_t *s, nav_t *n, const odo_t *pose, uint32_t now_ms, uint8_t resume)
{
    uint8_t guard;
    for (guard = 0; guard <= SEQ_STEPS; guard++) {
        if (s->pc >= SEQ_STEPS) {
            finish(s, n);
            return;
        }
        if (!issue(s, n, pose, now_ms, resume)) {
            return;
        }
        s->pc++;
        resume = 0;
    }
}

static uint8_t step_done(seq_t *s, const nav_t *n, const odo_t *pose, uint32_t now_ms)
{
    switch (s->prim[s->pc]) {
    case SEQ_DISTANCE:
    case SEQ_GOTO_XY:
        return n->arrived;
    case SEQ_HEADING:
    case SEQ_TURN:
    case SEQ_TURN_XY:
        if (nav_heading_reached(n, pose, SEQ_HEADING_TOL_D10)) {
            if (s->settled < 255u) {
                s->settled++;
            }
        } else {
            s->settled = 0;
        }
        return (uint8_t)(s->settled >= SEQ_SETTLE_TICKS);
    case SEQ_WAIT:
        return (uint8_t)((uint32_t)(now_ms - s->t_step_ms) >= s->wait_left_ms);
    default:
        return 1;
    }
}

void seq_init(seq_t *s)
{
    uint8_t i;
    for (i = 0; i < SEQ_STEPS; i++) {
        s->prim[i] = SEQ_END;
        s->p1[i] = 0;
        s->p2[i] = 0;
    }
    s->state = SEQ_IDLE;
    s->pc = 0;
    s->t_step_ms = 0;
    s->wait_left_ms = 0;
    s->clear_since_ms = 0;
    s->settled = 0;
}

int8_t seq_store(seq_t *s, uint8_t index, uint8_t prim, int16_t p1, int16_t p2)
{
    if (index >= SEQ_STEPS || !known_primitive(prim)) {
        return -1;
    }
    s->prim[index] = prim;
    s->p1[index] = p1;
    s->p2[index] = p2;
    return 0;
}

void seq_start(seq_t *s, nav_t *n, const odo_t *pose, uint32_t now_ms)
{
    s->pc = 0;
    s->state = SEQ_RUNNING;
    s->wait_left_ms = 0;
    s->clear_since_ms = (uint16_t)now_ms;
    run_from_pc(s, n, pose, now_ms, 0);
}

void seq_abort(seq_t *s, nav_t *n)
{
    nav_stop(n);
    s->state = SEQ_IDLE;
}

void seq_tick(seq_t *s, nav_t *n, const odo_t *pose, uint32_t now_ms, uint8_t obstacle)
{
    if (s->state == SEQ_RUNNING) {
        if (obstacle) {
            s->state = SEQ_BLOCKED;
            s->clear_since_ms = (uint16_t)now_ms;
            nav_stop(n);
            if (s->pc < SEQ_STEPS && s->prim[s->pc] == SEQ_WAIT) {
                uint32_t spent = (uint32_t)(now_ms - s->t_step_ms);
                s->wait_left_ms = spent >= s->wait_left_ms
                                      ? 0u
                                      : (uint16_t)(s->wait_left_ms - (uint16_t)spent);
            }
            return;
        }
        if (s->pc >= SEQ_STEPS) {
            finish(s, n);
        } else if (step_done(s, n, pose, now_ms)) {
            s->pc++;
            run_from_pc(s, n, pose, now_ms, 0);
        }
    } else if (s->state == SEQ_BLOCKED) {
        if (obstacle) {
            s->clear_since_ms = (uint16_t)now_ms;
            return;
        }
        if ((uint16_t)((uint16_t)now_ms - s->clear_since_ms) >= SEQ_CLEAR_MS) {
            s->state = SEQ_RUNNING;
            run_from_pc(s, n, pose, now_ms, 1);
        }
    }
}
