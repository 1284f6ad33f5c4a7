/* Dead reckoning: Lucas' straight, pivot and arc cases, S_min, theta wrap and readout. */
#include <math.h>

#include "odometry.h"
#include "test_cases.h"
#include "unit_test.h"

#define PI_D 3.14159265358979323846

void test_odo_init_starts_at_origin_with_default_s_min(void)
{
    odo_t o;
    odo_init(&o, 200.0f, 0.005f, 0.006f);
    CHECK(o.x_mm == 0.0f && o.y_mm == 0.0f && o.theta_rad == 0.0f);
    CHECK(o.axle_mm == 200.0f && o.ksp_r == 0.005f && o.ksp_l == 0.006f);
    CHECK(o.s_min_mm == ODO_S_MIN_MM);
}

void test_odo_zero_counts_are_still_and_change_nothing(void)
{
    odo_t o;
    odo_init(&o, 200.0f, 0.5f, 0.5f);
    odo_set_pose(&o, 10.0f, 20.0f, 1.0f);
    CHECK_EQ(odo_update(&o, 0, 0), ODO_STILL);
    CHECK(o.x_mm == 10.0f && o.y_mm == 20.0f && o.theta_rad == 1.0f);
}

void test_odo_straight_moves_exactly_along_theta(void)
{
    odo_t o;
    float th = 0.5235988f; /* 30 deg */
    odo_init(&o, 200.0f, 0.5f, 0.5f);
    odo_set_pose(&o, 100.0f, -50.0f, th);
    CHECK_EQ(odo_update(&o, 100, 100), ODO_STRAIGHT);
    CHECK_NEAR(o.x_mm, 100.0 + 50.0 * cos((double)th), 1e-4);
    CHECK_NEAR(o.y_mm, -50.0 + 50.0 * sin((double)th), 1e-4);
    CHECK(o.theta_rad == th);
    /* backwards */
    CHECK_EQ(odo_update(&o, -100, -100), ODO_STRAIGHT);
    CHECK_NEAR(o.x_mm, 100.0, 1e-4);
    CHECK_NEAR(o.y_mm, -50.0, 1e-4);
}

void test_pivot_changes_heading_only(void)
{
    odo_t o;
    odo_init(&o, 200.0f, 0.5f, 0.5f);
    odo_set_pose(&o, 30.0f, 40.0f, 0.25f);
    CHECK_EQ(odo_update(&o, 100, -100), ODO_PIVOT);
    CHECK(o.x_mm == 30.0f && o.y_mm == 40.0f);
    CHECK_NEAR(o.theta_rad, 0.25 + (50.0 - -50.0) / 200.0, 1e-6);
    /* the other way: clockwise */
    CHECK_EQ(odo_update(&o, -100, 100), ODO_PIVOT);
    CHECK_NEAR(o.theta_rad, 0.25, 1e-6);
}

/* 1000 equal arcs of 2 pi / 1000 each: a full circle of radius b (S_R + S_L) / (2 (S_R - S_L)),
 * centre (0, R) for a counter-clockwise start along +x. */
void test_odo_arc_circle_of_known_radius_closes_after_two_pi(void)
{
    odo_t o;
    double b = 0.1 * 20.0 * 1000.0 / (2.0 * PI_D);
    double r = b * (6.0 + 4.0) / (2.0 * (6.0 - 4.0));
    int i;
    odo_init(&o, (float)b, 0.1f, 0.1f);
    for (i = 0; i < 500; i++) {
        CHECK_EQ(odo_update(&o, 60, 40), ODO_ARC);
    }
    CHECK_NEAR(o.x_mm, 0.0, 1e-4 * r);
    CHECK_NEAR(o.y_mm, 2.0 * r, 1e-4 * r);
    CHECK_NEAR(fabs((double)o.theta_rad), PI_D, 1e-4);
    for (i = 0; i < 500; i++) {
        odo_update(&o, 60, 40);
    }
    /* closes on itself within 1e-3 of the radius (0.044 mm = 5.6e-5 R measured: theta rounds
     * the same way on every equal step, 2.6e-5 rad after the turn) */
    CHECK_NEAR(o.x_mm, 0.0, 1e-4 * r);
    CHECK_NEAR(o.y_mm, 0.0, 1e-4 * r);
    CHECK_NEAR(o.theta_rad, 0.0, 1e-4);
    /* and clockwise, with the wheels swapped */
    odo_init(&o, (float)b, 0.1f, 0.1f);
    for (i = 0; i < 250; i++) {
        odo_update(&o, 40, 60);
    }
    CHECK_NEAR(o.x_mm, r, 1e-4 * r);
    CHECK_NEAR(o.y_mm, -r, 1e-4 * r);
    CHECK_NEAR(o.theta_rad, -PI_D / 2.0, 1e-5);
}

/* Lucas' literal formula in double precision against the single-float product form. */
static void lucas_double(double *x, double *y, double *th, double sr, double sl, double b)
{
    double dth = (sr - sl) / b;
    double r = b * (sr + sl) / (2.0 * (sr - sl));
    *x += r * (sin(dth + *th) - sin(*th));
    *y += r * (cos(*th) - cos(dth + *th));
    *th += dth;
}

void test_odo_arc_matches_lucas_formula(void)
{
    static const int32_t cr[] = {500, 123, -300, 1000, 59, 4000};
    static const int32_t cl[] = {100, 456, -100, -200, 60, 3999};
    unsigned k;
    for (k = 0; k < sizeof cr / sizeof cr[0]; k++) {
        odo_t o;
        double x = 100.0, y = -200.0, th = 2.5;
        odo_init(&o, 180.0f, 0.0505f, 0.0495f);
        odo_set_pose(&o, 100.0f, -200.0f, 2.5f);
        CHECK_EQ(odo_update(&o, cr[k], cl[k]), ODO_ARC);
        lucas_double(&x, &y, &th, cr[k] * (double)0.0505f, cl[k] * (double)0.0495f, 180.0);
        CHECK_NEAR(o.x_mm, x, 1e-4);
        CHECK_NEAR(o.y_mm, y, 1e-4);
        CHECK_NEAR(cos((double)o.theta_rad), cos(th), 1e-6);
        CHECK_NEAR(sin((double)o.theta_rad), sin(th), 1e-6);
    }
}

/* Nearly straight arcs (dtheta 5e-7 rad, R 10 km): the literal difference of sines computed in
 * float is off by 180 mm after these 5 m; the product form only by what summing 1000 floats
 * costs anyway (0.05 mm in x and y, 2.4e-5 rad of theta: the same rounding on every step). */
void test_odo_nearly_straight_arc_keeps_float_precision(void)
{
    odo_t o;
    double x = 0.0, y = 0.0, th = 0.7;
    int i;
    /* 1000 updates of 5 mm whose wheels differ by 0.1 um each */
    odo_init(&o, 200.0f, 0.0050001f, 0.005f);
    odo_set_pose(&o, 0.0f, 0.0f, 0.7f);
    o.s_min_mm = 1e-5f;
    for (i = 0; i < 1000; i++) {
        CHECK_EQ(odo_update(&o, 1000, 1000), ODO_ARC);
        lucas_double(&x, &y, &th, 1000 * (double)0.0050001f, 1000 * (double)0.005f, 200.0);
    }
    CHECK_NEAR(o.x_mm, x, 0.1);
    CHECK_NEAR(o.y_mm, y, 0.1);
    CHECK_NEAR(o.theta_rad, th, 5e-5);
}

void test_odo_s_min_boundaries_pick_the_case(void)
{
    odo_t o;
    odo_init(&o, 100.0f, 0.25f, 0.25f);
    o.s_min_mm = 0.5f;
    /* |S_R - S_L| = 0.25 < S_min: straight, the difference ignored */
    CHECK_EQ(odo_update(&o, 11, 10), ODO_STRAIGHT);
    CHECK(o.theta_rad == 0.0f);
    CHECK_NEAR(o.x_mm, 2.625, 1e-6);
    /* exactly S_min is no longer straight */
    CHECK_EQ(odo_update(&o, 12, 10), ODO_ARC);
    CHECK_NEAR(o.theta_rad, 0.5 / 100.0, 1e-7);
    /* |S_R + S_L| = 0.25 < S_min: pivot; exactly S_min: an arc */
    CHECK_EQ(odo_update(&o, 10, -9), ODO_PIVOT);
    CHECK_EQ(odo_update(&o, -9, 10), ODO_PIVOT);
    CHECK_EQ(odo_update(&o, 11, -9), ODO_ARC);
    CHECK_EQ(odo_update(&o, -11, 9), ODO_ARC);
    /* both small: straight wins (checked first) */
    CHECK_EQ(odo_update(&o, 1, 0), ODO_STRAIGHT);
}

void test_odo_default_s_min_keeps_a_single_rino_count(void)
{
    odo_t o;
    odo_init(&o, 200.0f, 0.005061455f, 0.005061455f);
    CHECK_EQ(odo_update(&o, 60, 59), ODO_ARC);
    CHECK_NEAR(o.theta_rad, 0.005061455 / 200.0, 1e-9);
    /* and a 0.1 % calibration difference at equal counts, 300 mm/s */
    odo_init(&o, 200.0f, 0.005061455f * 1.001f, 0.005061455f);
    CHECK_EQ(odo_update(&o, 593, 593), ODO_ARC);
    CHECK(o.theta_rad > 0.0f);
    CHECK_EQ(odo_update(&o, 1, -1), ODO_PIVOT);
}

void test_odo_theta_wraps_to_minus_pi_plus_pi(void)
{
    odo_t o;
    int i;
    double want;
    odo_init(&o, 100.0f, 0.5f, 0.5f);
    odo_set_pose(&o, 0.0f, 0.0f, 3.0f);
    odo_update(&o, 30, -30); /* +0.3 rad */
    CHECK_NEAR(o.theta_rad, 3.3 - 2.0 * PI_D, 1e-6);
    odo_update(&o, -30, 30);
    CHECK_NEAR(o.theta_rad, 3.0, 1e-6);
    /* pi itself is -pi; just below -pi is just below +pi */
    odo_set_pose(&o, 0.0f, 0.0f, ODO_PI);
    CHECK(o.theta_rad == -ODO_PI);
    odo_set_pose(&o, 0.0f, 0.0f, -ODO_PI);
    CHECK(o.theta_rad == -ODO_PI);
    odo_set_pose(&o, 0.0f, 0.0f, -3.2f);
    CHECK_NEAR(o.theta_rad, -3.2 + 2.0 * PI_D, 1e-6);
    odo_set_pose(&o, 0.0f, 0.0f, 100.0f);
    CHECK_NEAR(o.theta_rad, 100.0 - 16.0 * 2.0 * PI_D, 1e-5);
    odo_set_pose(&o, 0.0f, 0.0f, 1e7f);
    CHECK(o.theta_rad >= -ODO_PI && o.theta_rad < ODO_PI);
    /* 1000 pivots of 0.1 rad: always in range, 100 rad in all */
    odo_set_pose(&o, 0.0f, 0.0f, 0.0f);
    for (i = 0; i < 1000; i++) {
        odo_update(&o, 10, -10);
        CHECK(o.theta_rad >= -ODO_PI && o.theta_rad < ODO_PI);
    }
    want = 100.0 - 16.0 * 2.0 * PI_D;
    CHECK_NEAR(o.theta_rad, want, 1e-4);
}

void test_odo_theta_d10_rounds_to_tenths_of_a_degree(void)
{
    odo_t o;
    odo_init(&o, 100.0f, 0.5f, 0.5f);
    odo_set_pose(&o, 0.0f, 0.0f, (float)(12.34 * PI_D / 180.0));
    CHECK_EQ(odo_theta_d10(&o), 123);
    odo_set_pose(&o, 0.0f, 0.0f, (float)(12.36 * PI_D / 180.0));
    CHECK_EQ(odo_theta_d10(&o), 124);
    odo_set_pose(&o, 0.0f, 0.0f, (float)(-12.34 * PI_D / 180.0));
    CHECK_EQ(odo_theta_d10(&o), -123);
    odo_set_pose(&o, 0.0f, 0.0f, (float)(-12.36 * PI_D / 180.0));
    CHECK_EQ(odo_theta_d10(&o), -124);
    odo_set_pose(&o, 0.0f, 0.0f, (float)(90.0 * PI_D / 180.0));
    CHECK_EQ(odo_theta_d10(&o), 900);
    /* half a tenth rounds away from zero */
    odo_set_pose(&o, 0.0f, 0.0f, (float)(0.0501 * PI_D / 180.0));
    CHECK_EQ(odo_theta_d10(&o), 1);
    odo_set_pose(&o, 0.0f, 0.0f, (float)(-0.0501 * PI_D / 180.0));
    CHECK_EQ(odo_theta_d10(&o), -1);
    /* 179.96 deg rounds to 180.0, which is -180.0 */
    odo_set_pose(&o, 0.0f, 0.0f, (float)(179.96 * PI_D / 180.0));
    CHECK_EQ(odo_theta_d10(&o), -1800);
    odo_set_pose(&o, 0.0f, 0.0f, -ODO_PI);
    CHECK_EQ(odo_theta_d10(&o), -1800);
    odo_set_pose(&o, 0.0f, 0.0f, (float)(179.94 * PI_D / 180.0));
    CHECK_EQ(odo_theta_d10(&o), 1799);
}

void test_odo_geometry_change_applies_to_later_updates(void)
{
    odo_t o;
    odo_init(&o, 100.0f, 0.5f, 0.5f);
    odo_update(&o, 100, 100);
    CHECK_NEAR(o.x_mm, 50.0, 1e-6);
    odo_set_geometry(&o, 200.0f, 1.0f, 1.0f);
    CHECK_NEAR(o.x_mm, 50.0, 1e-6); /* the pose is kept */
    odo_update(&o, 100, 100);
    CHECK_NEAR(o.x_mm, 150.0, 1e-5);
    odo_update(&o, 20, -20); /* 40 mm of difference over the new 200 mm axle */
    CHECK_NEAR(o.theta_rad, 0.2, 1e-6);
    /* per wheel: the right wheel's constant alone changes */
    odo_set_geometry(&o, 200.0f, 2.0f, 1.0f);
    odo_set_pose(&o, 0.0f, 0.0f, 0.0f);
    odo_update(&o, 10, -20); /* S_R 20, S_L -20: pivot */
    CHECK(o.x_mm == 0.0f);
    CHECK_NEAR(o.theta_rad, 0.2, 1e-6);
    /* an axle that is not positive is refused */
    odo_set_geometry(&o, 0.0f, 1.0f, 1.0f);
    CHECK(o.axle_mm == 200.0f);
    odo_set_geometry(&o, -5.0f, 1.0f, 1.0f);
    CHECK(o.axle_mm == 200.0f);
    CHECK(o.ksp_r == 1.0f);
}
