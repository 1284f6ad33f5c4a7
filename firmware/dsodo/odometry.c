#include "odometry.h"

#include <math.h>

/* Beyond this |theta| the wrap first removes whole turns by an integer multiple, so a garbage
 * update cannot loop for long; 2^20 rad still converts to int32 turns exactly enough. */
#define WRAP_FAST_RAD 1048576.0f

/* |a| without libm's fabsf (the target's math library is used for sinf/cosf only here). */
static float abs_f(float a)
{
    return a < 0.0f ? -a : a;
}

float odo_wrap_rad(float a)
{
    if (!(a == a)) {
        return 0.0f; /* NaN: no heading can be recovered; restart from 0 rather than poison */
    }
    if (a > WRAP_FAST_RAD || a < -WRAP_FAST_RAD) {
        if (a > 1e9f || a < -1e9f) {
            return 0.0f; /* float has no fractional turns left at this size */
        }
        a -= (float)(int32_t)(a / ODO_TWO_PI) * ODO_TWO_PI;
    }
    while (a >= ODO_PI) {
        a -= ODO_TWO_PI;
    }
    while (a < -ODO_PI) {
        a += ODO_TWO_PI;
    }
    /* a value just below -pi can round up to +pi when 2 pi is added */
    if (a >= ODO_PI) {
        a = -ODO_PI;
    }
    return a;
}

void odo_set_geometry(odo_t *o, float axle_mm, float ksp_r, float ksp_l)
{
    if (axle_mm > 0.0f) {
        o->axle_mm = axle_mm;
    }
    o->ksp_r = ksp_r;
    o->ksp_l = ksp_l;
}

void odo_init(odo_t *o, float axle_mm, float ksp_r, float ksp_l)
{
    o->x_mm = 0.0f;
    o->y_mm = 0.0f;
    o->theta_rad = 0.0f;
    o->axle_mm = 0.0f;
    o->s_min_mm = ODO_S_MIN_MM;
    odo_set_geometry(o, axle_mm, ksp_r, ksp_l);
}

void odo_set_pose(odo_t *o, float x_mm, float y_mm, float theta_rad)
{
    o->x_mm = x_mm;
    o->y_mm = y_mm;
    o->theta_rad = odo_wrap_rad(theta_rad);
}

uint8_t odo_update(odo_t *o, int32_t counts_r, int32_t counts_l)
{
    float s_r, s_l, diff, sum, ds;

    if (counts_r == 0 && counts_l == 0) {
        return ODO_STILL;
    }
    s_r = (float)counts_r * o->ksp_r;
    s_l = (float)counts_l * o->ksp_l;
    diff = s_r - s_l;
    sum = s_r + s_l;
    ds = 0.5f * sum;

    if (abs_f(diff) < o->s_min_mm || diff == 0.0f || !(o->axle_mm > 0.0f)) {
        /* nearly straight: along theta, heading kept */
        o->x_mm += ds * cosf(o->theta_rad);
        o->y_mm += ds * sinf(o->theta_rad);
        return ODO_STRAIGHT;
    }
    if (abs_f(sum) < o->s_min_mm) {
        /* pivot about the centre */
        o->theta_rad = odo_wrap_rad(o->theta_rad + diff / o->axle_mm);
        return ODO_PIVOT;
    }
    {
        /* arc of radius R = dS / dtheta: Lucas' formula in product form (see the header) */
        float dth = diff / o->axle_mm;
        float half = 0.5f * dth;
        float chord = ds * (sinf(half) / half); /* 2 R sin(dtheta/2), signed like dS */
        float mid = o->theta_rad + half;
        o->x_mm += chord * cosf(mid);
        o->y_mm += chord * sinf(mid);
        o->theta_rad = odo_wrap_rad(o->theta_rad + dth);
    }
    return ODO_ARC;
}

int16_t odo_theta_d10(const odo_t *o)
{
    float d = odo_wrap_rad(o->theta_rad) * (1800.0f / ODO_PI);
    int32_t r = d >= 0.0f ? (int32_t)(d + 0.5f) : -(int32_t)(-d + 0.5f);
    while (r >= 1800) {
        r -= 3600;
    }
    while (r < -1800) {
        r += 3600;
    }
    return (int16_t)r;
}
