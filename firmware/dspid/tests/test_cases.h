/* Every test of test_dspid, as an X-macro: X(function_name). */
#ifndef TEST_CASES_H
#define TEST_CASES_H

#define DSPID_TEST_CASES(X)                                        \
    X(test_pid_matches_float_model_on_random_cases)                \
    X(test_pid_coefficients_are_summed_then_saturated)             \
    X(test_pid_error_saturates_to_q15)                             \
    X(test_pid_output_saturates_and_unwinds_at_once)               \
    X(test_pid_convergent_rounding_ties_to_even)                   \
    X(test_pid_conventional_rounding_rounds_half_up)               \
    X(test_pid_minus_one_times_minus_one_is_plus_one)              \
    X(test_pid_reset_clears_history_keeps_gains)                   \
    X(test_gain_k10000_converts_to_rounded_q15)                    \
    X(test_gain_k10000_matches_float_model_for_every_value)        \
    X(test_ramp_accelerates_one_mm_s_per_tick)                     \
    X(test_ramp_decelerates_faster_than_it_accelerates)            \
    X(test_ramp_reversal_brakes_to_zero_then_accelerates)          \
    X(test_ramp_last_step_lands_on_the_target)                     \
    X(test_ramp_backwards_mirrors_forwards)                        \
    X(test_ramp_halt_bypasses_the_ramp)                            \
    X(test_speed_scale_round_trips_mm_s)                           \
    X(test_ic_period_without_overflow_forward)                     \
    X(test_ic_period_with_tmr2_overflow_adds_ffff_minus_prev)      \
    X(test_ic_period_backward_subtracts)                           \
    X(test_ic_wrap_flag_set_after_the_edge_waits_for_next_period)  \
    X(test_ic_missed_wrap_flag_still_gives_modular_period)         \
    X(test_ic_first_capture_only_sets_prev)                        \
    X(test_ic_two_captures_in_one_tick_with_a_wrap_pending_give_no_period) \
    X(test_speed_mean_is_kvel_over_mean_period)                    \
    X(test_speed_mean_of_backward_periods_is_negative)             \
    X(test_speed_holds_then_reads_zero_after_timeout)              \
    X(test_speed_restart_needs_two_edges_for_a_period)             \
    X(test_speed_kvel_default_is_the_rino_wheel)                   \
    X(test_qei_delta_accumulates_both_directions)                  \
    X(test_qei_delta_across_poscnt_wrap)                           \
    X(test_qei_take_reads_and_resets)                              \
    X(test_adc_mean_of_16_samples_in_ma)                           \
    X(test_adc_sum_to_ma_matches_float_model)                      \
    X(test_overload_trips_after_limit_time_not_before)             \
    X(test_overload_count_restarts_when_current_drops)             \
    X(test_overload_at_exactly_the_limit_never_trips)              \
    X(test_overload_one_ma_over_the_limit_trips)                   \
    X(test_q15_sat_clamps_one_past_either_limit)                   \
    X(test_overload_rearm_clears_latch)

#define DSPID_DECLARE_TEST(name) void name(void);
DSPID_TEST_CASES(DSPID_DECLARE_TEST)

#endif /* TEST_CASES_H */
