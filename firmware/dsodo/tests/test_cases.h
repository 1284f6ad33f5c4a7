/* Every test of test_dsodo, as an X-macro: X(function_name). */
#ifndef TEST_CASES_H
#define TEST_CASES_H

#define DSODO_TEST_CASES(X)                                              \
    X(test_odo_init_starts_at_origin_with_default_s_min)                 \
    X(test_odo_zero_counts_are_still_and_change_nothing)                 \
    X(test_odo_straight_moves_exactly_along_theta)                       \
    X(test_pivot_changes_heading_only)                                   \
    X(test_odo_arc_circle_of_known_radius_closes_after_two_pi)           \
    X(test_odo_arc_matches_lucas_formula)                                \
    X(test_odo_nearly_straight_arc_keeps_float_precision)                \
    X(test_odo_s_min_boundaries_pick_the_case)                           \
    X(test_odo_default_s_min_keeps_a_single_rino_count)                  \
    X(test_odo_theta_wraps_to_minus_pi_plus_pi)                          \
    X(test_odo_theta_d10_rounds_to_tenths_of_a_degree)                   \
    X(test_odo_geometry_change_applies_to_later_updates)                 \
    X(test_map_cells_take_1250_bytes)                                    \
    X(test_map_starts_unknown_without_range)                             \
    X(test_map_negative_coordinates_floor_then_normalise)                \
    X(test_map_visits_count_and_saturate_at_ten)                         \
    X(test_map_staying_in_a_cell_counts_once_reentering_again)           \
    X(test_map_obstacle_and_targets_not_overwritten_by_visits)           \
    X(test_map_range_refuses_a_point_5_m_from_the_min)                   \
    X(test_map_points_beyond_int8_cells_are_off_the_map)                 \
    X(test_map_row_packs_low_nibble_first)                               \
    X(test_map_set_and_get_ignore_bad_indices_and_values)                \
    X(test_map_shift_gives_the_first_column_and_row)                     \
    X(test_pid_proportional_gain_is_x10000)                              \
    X(test_pid_rounds_half_away_from_zero)                               \
    X(test_pid_integral_sums_the_error)                                  \
    X(test_pid_derivative_has_no_kick_on_the_first_step)                 \
    X(test_pid_all_terms_add)                                            \
    X(test_pid_output_saturates_to_out_max)                              \
    X(test_pid_anti_windup_unwinds_at_once)                              \
    X(test_pid_no_int32_overflow_at_the_extremes)                        \
    X(test_pid_matches_int64_model_on_random_cases)                      \
    X(test_pid_reset_clears_state_keeps_gains)                           \
    X(test_nav_init_is_stopped_with_default_gains)                       \
    X(test_nav_default_angle_gain_gives_150_mm_s_at_90_deg)              \
    X(test_nav_mode_a_turns_towards_a_ccw_heading_with_the_right_wheel)  \
    X(test_nav_wheel_setpoints_stay_within_999)                          \
    X(test_nav_stop_zeroes_the_wheels_at_once)                           \
    X(test_nav_headings_wrap)                                            \
    X(test_nav_heading_reached_within_tolerance)                         \
    X(test_nav_distance_pid_reaches_v_max_beyond_300_mm)                 \
    X(test_nav_mode_b_converges_to_the_target)                           \
    X(test_nav_mode_b_target_behind_pivots_before_driving)               \
    X(test_nav_mode_c_target_is_computed_once)                           \
    X(test_nav_arrival_latches_until_the_next_command)                   \
    X(test_nav_heading_freezes_near_the_target)                          \
    X(test_nav_distance_tick_does_nothing_in_modes_a_and_stop)           \
    X(test_seq_init_ends_everywhere_and_store_checks_its_input)          \
    X(test_seq_end_stops_and_is_done)                                    \
    X(test_seq_halt_and_speed_advance_at_once)                           \
    X(test_seq_wait_completes_after_its_time_driving_on)                 \
    X(test_seq_heading_completes_after_ten_settled_ticks)                \
    X(test_seq_relative_turn_adds_to_the_heading)                        \
    X(test_seq_turn_xy_faces_the_point)                                  \
    X(test_seq_distance_and_goto_complete_when_arrived)                  \
    X(test_seq_obstacle_blocks_and_resumes_after_500_ms)                 \
    X(test_seq_obstacle_during_distance_keeps_the_target)                \
    X(test_seq_wait_keeps_its_remaining_time)                            \
    X(test_seq_obstacle_is_ignored_unless_running)                       \
    X(test_seq_abort_stops_and_idles)                                    \
    X(test_seq_square_path_closes_within_20_mm)                          \
    X(test_sup_a_clean_reply_asks_for_nothing)                           \
    X(test_sup_a_latched_status_is_read_with_e)                          \
    X(test_sup_a_heartbeat_stop_resends_the_setpoint_once)               \
    X(test_sup_a_lost_heartbeat_holds_and_pauses_until_it_is_back)       \
    X(test_sup_an_overload_trips_halts_and_stops_the_robot_once)         \
    X(test_sup_navigation_never_re_arms_a_trip)                          \
    X(test_sup_the_re_arm_sends_one_w_and_ignores_the_old_trip_until_then) \
    X(test_sup_minus_30_read_with_e_is_a_trip_a_w_re_armed_unseen)       \
    X(test_wdt_gate_clears_only_after_a_check_in)                        \
    X(test_tx_ring_holds_size_minus_one_and_drops_whole_packets)         \
    X(test_tx_ring_wraps_at_any_size)                                    \
    X(test_tx_ring_packets_are_proto_encode_bytes)                       \
    X(test_tx_ring_refuses_a_packet_that_does_not_fit_whole)

#define DSODO_DECLARE_TEST(name) void name(void);
DSODO_TEST_CASES(DSODO_DECLARE_TEST)

#endif /* TEST_CASES_H */
