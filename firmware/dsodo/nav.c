#include "nav.h"

#include <math.h>

#define D10_PER_RAD (1800.0f / ODO_PI)
#define RAD_PER_D10 (ODO_PI / 1800.0f)
#define ERROR_MAX 32767L

static int32_t clamp32(int32_t v, int32_t lo, int32_t hi)
{
    return v < lo ? lo : (v > hi ? hi : v);
}

int16_t nav_wrap_d10(int32_t a_d10)
{
    int32_t a = a_d10 % 3600L;
    if (a >= 1800L) {
        a -= 3600L;
    } else if (a < -1800L) {
        a += 3600L;
    }
    return (int16_t)a;
}

int16_t nav_rad_to_d10(float rad)
{
    float d = odo_wrap_rad(rad) * D10_PER_RAD; /* within +-1800.0x */
    int32_t r = d >= 0.0f ? (int32_t)(d + 0.5f) : -(int32_t)(-d + 0.5f);
    return nav_wrap_d10(r);
}

float nav_d10_to_rad(int16_t a_d10)
{
    return (float)a_d10 * RAD_PER_D10;
}

/* ---- PID ---------------------------------------------------------------------------------- */

void nav_pid_reset(nav_pid_t *p)
{
    p->sum = 0;
    p->prev = 0;
    p->primed = 0;
}

void nav_pid_set_gains(nav_pid_t *p, int16_t kp, int16_t ki, int16_t kd)
{
    p->kp = kp;
    p->ki = ki;
    p->kd = kd;
}

void nav_pid_init(nav_pid_t *p, int16_t kp, int16_t ki, int16_t kd, int32_t out_max)
{
    nav_pid_set_gains(p, kp, ki, kd);
    p->out_max = (int16_t)clamp32(out_max, 0, NAV_PID_OUT_LIMIT);
    nav_pid_reset(p);
}

int32_t nav_pid_step(nav_pid_t *p, int32_t error)
{
    int32_t e = clamp32(error, -ERROR_MAX, ERROR_MAX);
    int32_t out_max = clamp32(p->out_max, 0, NAV_PID_OUT_LIMIT);
    int32_t ki = p->ki;
    int32_t de, tp, ti, td, q, r;

    if (!p->primed) {
        p->prev = (int16_t)e;
        p->primed = 1;
    }
    de = e - p->prev; /* |de| <= 65534 */
    p->prev = (int16_t)e; /* |e| <= ERROR_MAX */

    if (ki != 0) {
        /* |ki sum| <= out_max * 10000 <= 327 670 000: fits, and the term alone stays within
         * +-out_max */
        int32_t lim = out_max * NAV_PID_SCALE / (ki < 0 ? -ki : ki);
        p->sum = clamp32(clamp32(p->sum, -lim, lim) + e, -lim, lim);
    } else {
        p->sum = 0;
    }

    tp = (int32_t)p->kp * e;  /* <= 32768 * 32767 */
    ti = ki * p->sum;         /* <= 327 670 000 */
    td = (int32_t)p->kd * de; /* <= 32768 * 65534 = 2 147 418 112 */

    /* (tp + ti + td) / 10000 without forming the sum: quotients (<= 214 749 each) and
     * remainders (|r| < 30 000) separately, then normalised so that q = trunc(total / 10000)
     * and r is the remainder with the sign of the total */
    q = tp / NAV_PID_SCALE + ti / NAV_PID_SCALE + td / NAV_PID_SCALE;
    r = tp % NAV_PID_SCALE + ti % NAV_PID_SCALE + td % NAV_PID_SCALE;
    q += r / NAV_PID_SCALE;
    r %= NAV_PID_SCALE;
    if (q > 0 && r < 0) {
        q--;
        r += NAV_PID_SCALE;
    } else if (q < 0 && r > 0) {
        q++;
        r -= NAV_PID_SCALE;
    }
    /* round half away from zero */
    if (r >= NAV_PID_SCALE / 2) {
        q++;
    } else if (r <= -NAV_PID_SCALE / 2) {
        q--;
    }
    return clamp32(q, -out_max, out_max);
}

/* ---- navigation --------------------------------------------------------------------------- */

void nav_init(nav_t *n)
{
    n->mode = NAV_STOP;
    n->vel_des = 0;
    n->v_max = NAV_V_MAX;
    n->theta_des = 0;
    n->x_des = 0.0f;
    n->y_des = 0.0f;
    n->dist_mes = -1.0f;
    n->delta_v = 0;
    n->vel_r = 0;
    n->vel_l = 0;
    n->arrived = 0;
    nav_pid_init(&n->angle, NAV_ANGLE_KP, NAV_ANGLE_KI, NAV_ANGLE_KD, NAV_ANGLE_OUT_MAX);
    nav_pid_init(&n->dist, NAV_DIST_KP, NAV_DIST_KI, NAV_DIST_KD, NAV_DIST_OUT_MAX);
}

void nav_stop(nav_t *n)
{
    n->mode = NAV_STOP;
    n->vel_des = 0;
    n->delta_v = 0;
    n->vel_r = 0;
    n->vel_l = 0;
    nav_pid_reset(&n->angle);
    nav_pid_reset(&n->dist);
}

void nav_free_run(nav_t *n, int16_t speed)
{
    n->mode = NAV_FREE;
    n->vel_des = (int16_t)clamp32(speed, -NAV_WHEEL_MAX, NAV_WHEEL_MAX);
    n->arrived = 0;
}

void nav_set_heading(nav_t *n, int16_t theta_d10)
{
    n->theta_des = nav_wrap_d10(theta_d10);
}

void nav_turn_by(nav_t *n, int16_t delta_d10)
{
    n->theta_des = nav_wrap_d10((int32_t)n->theta_des + delta_d10);
}

static void start_target(nav_t *n, uint8_t mode, float x_mm, float y_mm)
{
    n->mode = mode;
    n->x_des = x_mm;
    n->y_des = y_mm;
    n->dist_mes = -1.0f; /* not aimed yet: the first distance tick aims even inside the freeze */
    n->arrived = 0;
    n->vel_des = 0;
    nav_pid_reset(&n->dist);
}

void nav_goto(nav_t *n, float x_mm, float y_mm)
{
    start_target(n, NAV_CARTESIAN, x_mm, y_mm);
}

void nav_polar(nav_t *n, const odo_t *pose, int16_t dist_mm)
{
    float th = nav_d10_to_rad(n->theta_des);
    float d = (float)dist_mm;
    start_target(n, NAV_POLAR, pose->x_mm + d * cosf(th), pose->y_mm + d * sinf(th));
}

static int16_t heading_error(const nav_t *n, const odo_t *pose)
{
    return nav_wrap_d10((int32_t)n->theta_des - odo_theta_d10(pose));
}

void nav_angle_tick(nav_t *n, const odo_t *pose)
{
    int32_t dv;
    if (n->mode == NAV_STOP) {
        n->vel_des = 0;
        n->delta_v = 0;
        n->vel_r = 0;
        n->vel_l = 0;
        nav_pid_reset(&n->angle);
        nav_pid_reset(&n->dist);
        return;
    }
    dv = nav_pid_step(&n->angle, heading_error(n, pose));
    dv = clamp32(dv, -NAV_WHEEL_MAX, NAV_WHEEL_MAX);
    n->delta_v = (int16_t)dv;
    n->vel_r = (int16_t)clamp32((int32_t)n->vel_des + dv, -NAV_WHEEL_MAX, NAV_WHEEL_MAX);
    n->vel_l = (int16_t)clamp32((int32_t)n->vel_des - dv, -NAV_WHEEL_MAX, NAV_WHEEL_MAX);
}

static void arrive(nav_t *n)
{
    n->arrived = 1;
    n->vel_des = 0;
    nav_pid_reset(&n->dist);
}

void nav_distance_tick(nav_t *n, const odo_t *pose)
{
    float dx, dy, dist;
    uint8_t aimed, near;
    int32_t e, v, v_max;
    int16_t herr, turn_limit;

    if (n->mode != NAV_CARTESIAN && n->mode != NAV_POLAR) {
        return;
    }
    dx = n->x_des - pose->x_mm;
    dy = n->y_des - pose->y_mm;
    dist = sqrtf(dx * dx + dy * dy);
    aimed = (uint8_t)(n->dist_mes >= 0.0f);
    n->dist_mes = dist;
    if (n->arrived) {
        n->vel_des = 0;
        return;
    }
    if (dist < (float)NAV_ARRIVE_MM) {
        arrive(n);
        return;
    }
    near = (uint8_t)(dist < (float)NAV_FREEZE_MM);
    if (!near || !aimed) {
        n->theta_des = nav_rad_to_d10(atan2f(dy, dx));
    } else {
        /* frozen: once the target is no longer ahead this is the closest approach */
        float th = nav_d10_to_rad(n->theta_des);
        if (dx * cosf(th) + dy * sinf(th) <= 0.0f) {
            arrive(n);
            return;
        }
    }

    e = dist >= (float)ERROR_MAX ? ERROR_MAX : (int32_t)(dist + 0.5f);
    v = nav_pid_step(&n->dist, e);
    v_max = clamp32(n->v_max, 0, NAV_WHEEL_MAX);
    v = clamp32(v, 0, v_max);

    /* turn towards the target first: cos(error) of the speed, none beyond 90 deg (beyond
     * 10 deg inside the freeze circle, where the heading can no longer be corrected) */
    herr = heading_error(n, pose);
    turn_limit = near ? NAV_FREEZE_TURN_D10 : 900;
    if (herr >= turn_limit || herr <= -turn_limit) {
        v = 0;
    } else {
        v = (int32_t)((float)v * cosf(nav_d10_to_rad(herr)) + 0.5f);
    }
    n->vel_des = (int16_t)v;
}

uint8_t nav_heading_reached(const nav_t *n, const odo_t *pose, int16_t tol_d10)
{
    int16_t e = heading_error(n, pose);
    int32_t a = e < 0 ? -(int32_t)e : e;
    return (uint8_t)(a <= tol_d10);
}
