/*
 * The Q15 PID against an independent model in double precision.
 *
 * Why the tolerance is zero: every Q15 value is k / 2^15; a product of two is a multiple of
 * 2^-30 with |k1 k2| <= 2^30, and the sum of u[n-1] and three products is a multiple of 2^-30
 * below 4 in magnitude, i.e. an integer below 2^32 times 2^-30. A double carries 53 bits, so
 * every sum is exact, and scaling by 2^15 is exact too. Rounding to an integer is then done by
 * the C library on an exact value: floor(x + 0.5) for conventional rounding (x + 0.5 is exact,
 * x having 15 fractional bits) and nearbyint() in the default round-to-nearest-even mode for
 * convergent rounding. The model therefore must agree bit for bit; any difference is a bug.
 */
#include <math.h>

#include "pid.h"
#include "test_cases.h"
#include "unit_test.h"

typedef struct {
    double a, b, c;   /* coefficients as fractions */
    double e1, e2;    /* e[n-1], e[n-2] */
    double u;         /* u[n-1] */
    int conventional;
} float_pid_t;

static double clamp_q15(double x)
{
    const double max = 32767.0 / 32768.0;
    return x > max ? max : (x < -1.0 ? -1.0 : x);
}

static void float_pid_gains(float_pid_t *f, q15_t kp, q15_t ki, q15_t kd)
{
    double p = kp / 32768.0;
    double i = ki / 32768.0;
    double d = kd / 32768.0;
    f->a = clamp_q15(p + i + d);
    f->b = clamp_q15(-(p + 2.0 * d));
    f->c = d;
}

static q15_t float_pid_step(float_pid_t *f, q15_t ref, q15_t meas)
{
    double e = clamp_q15(ref / 32768.0 - meas / 32768.0);
    double x = (f->u + f->a * e + f->b * f->e1 + f->c * f->e2) * 32768.0;
    double r = f->conventional ? floor(x + 0.5) : nearbyint(x);
    r = r > 32767.0 ? 32767.0 : (r < -32768.0 ? -32768.0 : r);
    f->u = r / 32768.0;
    f->e2 = f->e1;
    f->e1 = e;
    return (q15_t)r;
}

/* Random Q15 values that hit the edges (full scale, zero, tiny) a quarter of the time. */
static q15_t random_q15(unsigned *s)
{
    unsigned r = ut_rand(s);
    switch (r & 7u) {
    case 0:
        return Q15_MAX;
    case 1:
        return Q15_MIN;
    case 2:
        return (q15_t)((int)(r >> 8) % 64 - 32);
    default:
        return (q15_t)(uint16_t)(r >> 9);
    }
}

void test_pid_matches_float_model_on_random_cases(void)
{
    unsigned seed = 0x5eed1234u;
    for (int run = 0; run < 400; run++) {
        pid_ctl_t p;
        float_pid_t f = {0, 0, 0, 0, 0, 0, run & 1};
        q15_t kp = random_q15(&seed);
        q15_t ki = (q15_t)(random_q15(&seed) / ((run % 5) + 1));
        q15_t kd = (q15_t)(random_q15(&seed) / ((run % 7) + 1));
        q15_t ref = random_q15(&seed);
        q15_t meas = random_q15(&seed);

        pid_init(&p, (run & 1) ? PID_ROUND_CONVENTIONAL : PID_ROUND_CONVERGENT);
        pid_set_gains(&p, kp, ki, kd);
        float_pid_gains(&f, kp, ki, kd);
        CHECK_EQ(p.abc[0], (long long)(f.a * 32768.0));
        CHECK_EQ(p.abc[1], (long long)(f.b * 32768.0));
        CHECK_EQ(p.abc[2], (long long)(f.c * 32768.0));
        for (int n = 0; n < 500; n++) {
            /* a slowly moving reference with occasional jumps, a noisy measurement */
            if ((ut_rand(&seed) & 63u) == 0) {
                ref = random_q15(&seed);
            }
            if ((ut_rand(&seed) & 3u) == 0) {
                meas = random_q15(&seed);
            }
            p.reference = ref;
            p.measured = meas;
            q15_t want = float_pid_step(&f, ref, meas);
            CHECK_EQ(pid_step(&p), want);
            CHECK_EQ(p.out, want);
        }
    }
}

void test_pid_coefficients_are_summed_then_saturated(void)
{
    pid_ctl_t p;
    pid_init(&p, PID_ROUND_CONVERGENT);
    pid_set_gains(&p, 0x4000, 0x2000, 0x1000); /* 0.5, 0.25, 0.125 */
    CHECK_EQ(p.abc[0], 0x7000);
    CHECK_EQ(p.abc[1], -0x6000);
    CHECK_EQ(p.abc[2], 0x1000);

    pid_set_gains(&p, Q15_MAX, Q15_MAX, Q15_MAX);
    CHECK_EQ(p.abc[0], Q15_MAX);
    /* -(Kp + 2Kd) = -3.0 in the accumulator, saturated on store: -1.0, not -(sat 1.0) */
    CHECK_EQ(p.abc[1], Q15_MIN);
    CHECK_EQ(p.abc[2], Q15_MAX);
}

void test_pid_error_saturates_to_q15(void)
{
    pid_ctl_t p;
    pid_init(&p, PID_ROUND_CONVERGENT);
    p.reference = Q15_MAX;
    p.measured = Q15_MIN;
    pid_step(&p);
    CHECK_EQ(p.hist[1], Q15_MAX);
    p.reference = Q15_MIN;
    p.measured = Q15_MAX;
    pid_step(&p);
    CHECK_EQ(p.hist[1], Q15_MIN);
}

void test_pid_output_saturates_and_unwinds_at_once(void)
{
    pid_ctl_t p;
    q15_t before;
    pid_init(&p, PID_ROUND_CONVERGENT);
    pid_set_gains(&p, 0, 0x0800, 0); /* pure integral, Ki = 1/16 */
    p.reference = 0x4000;
    p.measured = 0;
    for (int n = 0; n < 200; n++) {
        pid_step(&p);
    }
    CHECK_EQ(p.out, Q15_MAX);
    /* a saturated integral does not keep growing: one step of opposite error moves it */
    before = p.out;
    p.reference = 0;
    p.measured = 0x0800;
    pid_step(&p);
    CHECK_EQ(p.out, before - 0x80);
}

void test_pid_convergent_rounding_ties_to_even(void)
{
    pid_ctl_t p;
    pid_init(&p, PID_ROUND_CONVERGENT);
    p.abc[0] = 0x4000; /* 0.5 * one LSB = exactly half an LSB */
    p.reference = 1;
    p.measured = 0;
    p.out = 0;
    CHECK_EQ(pid_step(&p), 0); /* 0.5 -> 0 (even) */
    pid_reset(&p);
    p.out = 1;
    CHECK_EQ(pid_step(&p), 2); /* 1.5 -> 2 (even) */
    pid_reset(&p);
    p.out = -1;
    p.reference = -1;
    CHECK_EQ(pid_step(&p), -2); /* -1.5 -> -2 (even) */
}

void test_pid_conventional_rounding_rounds_half_up(void)
{
    pid_ctl_t p;
    pid_init(&p, PID_ROUND_CONVENTIONAL);
    p.abc[0] = 0x4000;
    p.reference = 1;
    p.measured = 0;
    p.out = 0;
    CHECK_EQ(pid_step(&p), 1); /* 0.5 -> 1 */
    pid_reset(&p);
    p.out = -1;
    p.reference = -1;
    CHECK_EQ(pid_step(&p), -1); /* -1.5 -> -1 (biased towards +) */
}

void test_pid_minus_one_times_minus_one_is_plus_one(void)
{
    pid_ctl_t p;
    pid_init(&p, PID_ROUND_CONVERGENT);
    p.abc[0] = Q15_MIN;
    p.reference = Q15_MIN;
    p.measured = 0;
    /* the 17x17 multiplier gives +1.0 exactly; the store saturates it to 0x7FFF */
    CHECK_EQ(pid_step(&p), Q15_MAX);
}

void test_pid_reset_clears_history_keeps_gains(void)
{
    pid_ctl_t p;
    pid_init(&p, PID_ROUND_CONVERGENT);
    pid_set_gains(&p, 0x1000, 0x0100, 0x0010);
    p.reference = 1000;
    p.measured = 0;
    pid_step(&p);
    pid_step(&p);
    CHECK(p.out != 0);
    pid_reset(&p);
    CHECK_EQ(p.out, 0);
    CHECK_EQ(p.hist[0], 0);
    CHECK_EQ(p.hist[1], 0);
    CHECK_EQ(p.hist[2], 0);
    CHECK_EQ(p.abc[0], 0x1110);
}

void test_gain_k10000_converts_to_rounded_q15(void)
{
    CHECK_EQ(pid_gain_from_k10000(0), 0);
    CHECK_EQ(pid_gain_from_k10000(5000), 16384);   /* 0.5 */
    CHECK_EQ(pid_gain_from_k10000(2500), 8192);    /* 0.25 */
    CHECK_EQ(pid_gain_from_k10000(1), 3);          /* 3.2768 */
    CHECK_EQ(pid_gain_from_k10000(2), 7);          /* 6.5536 */
    CHECK_EQ(pid_gain_from_k10000(9999), 32765);   /* 32764.7232 */
    CHECK_EQ(pid_gain_from_k10000(10000), Q15_MAX); /* 1.0 is not representable */
    CHECK_EQ(pid_gain_from_k10000(32767), Q15_MAX);
    CHECK_EQ(pid_gain_from_k10000(-5000), -16384);
    CHECK_EQ(pid_gain_from_k10000(-10000), Q15_MIN);
    CHECK_EQ(pid_gain_from_k10000(-32768), Q15_MIN);
}

void test_gain_k10000_matches_float_model_for_every_value(void)
{
    for (long k = -32768; k <= 32767; k++) {
        double x = round((double)k * 32768.0 / 10000.0);
        x = x > 32767.0 ? 32767.0 : (x < -32768.0 ? -32768.0 : x);
        CHECK_EQ(pid_gain_from_k10000((int16_t)k), (long long)x);
    }
}

void test_q15_sat_clamps_one_past_either_limit(void)
{
    CHECK_EQ(q15_sat(32767), 32767);
    CHECK_EQ(q15_sat(32768), 32767);
    CHECK_EQ(q15_sat(-32768), -32768);
    CHECK_EQ(q15_sat(-32769), -32768);   /* not wrapped to +32767 */
    CHECK_EQ(q15_sat(INT32_MIN), -32768);
    CHECK_EQ(q15_sat(INT32_MAX), 32767);
}
