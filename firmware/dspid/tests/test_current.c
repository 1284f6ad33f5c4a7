/* ADC mean to mA and the overload timing. */
#include <math.h>

#include "current.h"
#include "test_cases.h"
#include "unit_test.h"

static void run_ms(current_t *c, int ms, int *trips)
{
    for (int n = 0; n < ms; n++) {
        *trips += current_tick_1ms(c);
    }
}

void test_adc_mean_of_16_samples_in_ma(void)
{
    current_t c;
    current_init(&c);
    CHECK_EQ(current_from_adc_sum(&c, 16 * 250), 1000);   /* 250 LSB * 4 mV = 1.000 V = 1 A */
    CHECK_EQ(c.ma, 1000);
    CHECK_EQ(current_from_adc_sum(&c, 16 * 1023), 4092);  /* full scale */
    CHECK_EQ(current_from_adc_sum(&c, 0), 0);
    CHECK_EQ(current_from_adc_sum(&c, 1), 0);             /* 0.25 mA */
    CHECK_EQ(current_from_adc_sum(&c, 2), 1);             /* 0.5 mA rounds up */
    CHECK_EQ(current_from_adc_sum(&c, 16 * 250 + 3), 1001); /* the mean keeps 2 more bits */
}

void test_adc_sum_to_ma_matches_float_model(void)
{
    current_t c;
    current_init(&c);
    for (unsigned sum = 0; sum <= 16u * 1023u; sum++) {
        /* mean LSB * mV per LSB * mA per mV; both factors are exact in binary here */
        double mv = (sum / 16.0) * (CURRENT_VREF_MV / 1024.0);
        double ma = floor(mv * (1000.0 / CURRENT_SENSE_MV_PER_A) + 0.5);
        CHECK_EQ(current_from_adc_sum(&c, (uint16_t)sum), (long long)ma);
    }
}

void test_overload_trips_after_limit_time_not_before(void)
{
    current_t c;
    int trips = 0;
    current_init(&c);
    current_from_adc_sum(&c, 16 * 700);                   /* 2800 mA */
    run_ms(&c, CURRENT_LIMIT_MS, &trips);
    CHECK_EQ(trips, 0);
    CHECK_EQ(c.overload, 0);
    run_ms(&c, 1, &trips);                                /* longer than the limit time */
    CHECK_EQ(trips, 1);
    CHECK_EQ(c.overload, 1);
    run_ms(&c, 500, &trips);
    CHECK_EQ(trips, 1);                                   /* trips once */
}

void test_overload_count_restarts_when_current_drops(void)
{
    current_t c;
    int trips = 0;
    current_init(&c);
    current_from_adc_sum(&c, 16 * 700);
    run_ms(&c, CURRENT_LIMIT_MS, &trips);
    current_from_adc_sum(&c, 16 * 100);                   /* 400 mA for one tick */
    run_ms(&c, 1, &trips);
    current_from_adc_sum(&c, 16 * 700);
    run_ms(&c, CURRENT_LIMIT_MS, &trips);
    CHECK_EQ(trips, 0);
    run_ms(&c, 1, &trips);
    CHECK_EQ(trips, 1);
}

void test_overload_at_exactly_the_limit_never_trips(void)
{
    current_t c;
    int trips = 0;
    current_init(&c);
    current_from_adc_sum(&c, 16 * 625);                   /* exactly 2500 mA */
    CHECK_EQ(c.ma, CURRENT_LIMIT_MA);
    run_ms(&c, 10 * CURRENT_LIMIT_MS, &trips);
    CHECK_EQ(trips, 0);
}

void test_overload_one_ma_over_the_limit_trips(void)
{
    current_t c;
    int trips = 0;
    unsigned sum = 16u * 625u;
    current_init(&c);
    while (current_from_adc_sum(&c, (uint16_t)sum) == CURRENT_LIMIT_MA) {
        sum++;                                             /* the first sum above the limit */
    }
    CHECK_EQ(c.ma, CURRENT_LIMIT_MA + 1);                  /* 1 mA over: every mA is a sum */
    run_ms(&c, CURRENT_LIMIT_MS + 1, &trips);
    CHECK_EQ(trips, 1);
}

void test_overload_rearm_clears_latch(void)
{
    current_t c;
    int trips = 0;
    current_init(&c);
    current_from_adc_sum(&c, 16 * 700);
    run_ms(&c, CURRENT_LIMIT_MS + 1, &trips);
    CHECK_EQ(trips, 1);
    current_rearm(&c);
    CHECK_EQ(c.overload, 0);
    run_ms(&c, CURRENT_LIMIT_MS, &trips);
    CHECK_EQ(trips, 1);
    run_ms(&c, 1, &trips);
    CHECK_EQ(trips, 2);
}
