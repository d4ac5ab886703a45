# model_info_test runs the peic_model_info binary: build it first; it reads its JSON with nlohmann-json.
if(TARGET model_info_test AND TARGET peic_model_info)
  add_dependencies(model_info_test peic_model_info)
  find_package(nlohmann_json 3 CONFIG REQUIRED)
  target_link_libraries(model_info_test PRIVATE nlohmann_json::nlohmann_json)
endif()

# The Python drivers below import peic (peic.programs, peic.launch) and run apps/peic_experiment:
# the build tree's package.
set(PEIC_TEST_PYTHONPATH "PYTHONPATH=${PROJECT_BINARY_DIR}/python")
# Plant and controller as two processes over LCM (Python unittest driver).
set(_peic_proc_tests
  Lockstep.test_lockstep_matches_in_process_simulation
  Lockstep.test_nan_in_state_gives_safe_command
  Lockstep.test_recorded_log_decodes_with_generated_types
  Realtime.test_furuta_400hz_10s_holds_its_rate
  Realtime.test_leg_200hz_10s_holds_its_rate
  Faults.test_killed_plant_gives_zero_command_within_3_periods_and_exit
  Faults.test_killed_controller_plant_watchdog_zeroes_input
  Faults.test_garbage_on_both_channels_is_dropped_and_counted
  HostStall.test_pause_keeps_the_world_with_its_host
  HostStall.test_catch_up_simulates_the_frozen_time_with_zero_input
  FaultProxy.test_drop_1_percent_holds_and_stays_up
  FaultProxy.test_drop_10_percent_holds_and_stays_up
  FaultProxy.test_duplicates_and_reordering_are_ignored
  FaultProxy.test_delay_of_4_periods_trips_the_stale_state_reaction
  FaultProxy.test_flipped_bits_are_dropped_or_range_checked
  Runner.test_results_are_strict_json_for_any_config_name
  Runner.test_undefined_statistics_are_null
  Runner.test_a_run_that_failed_before_its_window_has_no_statistics
  Runner.test_a_robot_file_runs_over_lcm_with_its_figure
  Runner.test_paper_file_errors_name_the_key
  Launcher.test_controller_failing_at_start_leaves_no_process
  Launcher.test_missing_config_leaves_no_process
  Launcher.test_ctrl_c_tears_down_every_child
  Launcher.test_sigterm_tears_down_every_child)
foreach(t ${_peic_proc_tests})
  add_test(NAME processes.${t}
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/apps/processes_test.py
            --bin ${PROJECT_BINARY_DIR}/apps --repo ${PROJECT_SOURCE_DIR} ${t})
  set(_labels integration)
  if(t MATCHES "^Realtime|^Faults|^FaultProxy|^HostStall|^Launcher.test_(ctrl_c|sigterm)")
    list(APPEND _labels timing)
    # real-time cases must not share the 2 cores with other tests
    set_tests_properties(processes.${t} PROPERTIES RUN_SERIAL TRUE)
  endif()
  set_tests_properties(processes.${t} PROPERTIES LABELS "${_labels}" TIMEOUT 180 ENVIRONMENT "${PEIC_TEST_PYTHONPATH}")
endforeach()


# The paper's experiments, shortened (15 s runs): `peic_experiment all` over LCM
# in lockstep, then the orderings of the reproduction issue (label experiment).
add_test(NAME experiment.paper_orderings_15s
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/apps/experiment_test.py
          --bin ${PROJECT_BINARY_DIR}/apps --repo ${PROJECT_SOURCE_DIR} --duration 15)
set_tests_properties(experiment.paper_orderings_15s PROPERTIES LABELS "experiment;integration" TIMEOUT 900
  ENVIRONMENT "${PEIC_TEST_PYTHONPATH}")

# peic_closed_loop's stall options refuse malformed values with a usage error.
foreach(_bad "1,x,2" "1,3" "-1,3,7" "1,3,7,9")
  string(MAKE_C_IDENTIFIER "${_bad}" _id)
  add_test(NAME apps.closed_loop_rejects_stall_${_id}
    COMMAND peic_closed_loop ${PROJECT_SOURCE_DIR}/configs/leg_peic_physical.yaml --stall ${_bad})
  set_tests_properties(apps.closed_loop_rejects_stall_${_id} PROPERTIES LABELS integration
    PASS_REGULAR_EXPRESSION "--stall expects T,HOLD,ZERO")
endforeach()
# ... and run: the physical-model leg PEIC through a 45 ms stall with 1 ms of input latency.
add_test(NAME apps.closed_loop_stall_physical_leg_recovers
  COMMAND peic_closed_loop ${PROJECT_SOURCE_DIR}/configs/leg_peic_physical.yaml --duration 8
          --bem-time-budget-ms 0 --stall 4.8,3,6 --input-delay-substeps 1)
set_tests_properties(apps.closed_loop_stall_physical_leg_recovers PROPERTIES LABELS integration)
# ... a run that fails before its statistics window says so (no 0.0000 +- 0.0000): the
# physical-model leg EIC leaves its joint range at ~0.4 s, the window starts at 3 s.
add_test(NAME apps.closed_loop_no_samples_before_the_window
  COMMAND peic_closed_loop ${PROJECT_SOURCE_DIR}/configs/leg_eic_physical.yaml --duration 2 --stats-from 3
          --bem-time-budget-ms 0)
set_tests_properties(apps.closed_loop_no_samples_before_the_window PROPERTIES LABELS integration
  PASS_REGULAR_EXPRESSION "e_a1\\| = no samples in t >= 3 s \\(failed at t = 0\\.[0-9]+ s\\)"
  FAIL_REGULAR_EXPRESSION "0\\.0000 \\+- 0\\.0000")
# ... and a latency longer than the period is an error, not silently clamped.
add_test(NAME apps.closed_loop_rejects_input_delay_beyond_the_period
  COMMAND peic_closed_loop ${PROJECT_SOURCE_DIR}/configs/leg_peic_physical.yaml --duration 1 --input-delay-substeps 9)
set_tests_properties(apps.closed_loop_rejects_input_delay_beyond_the_period PROPERTIES LABELS integration
  PASS_REGULAR_EXPRESSION "input_delay_substeps 9 is not in \\[0, 5\\]")
include(${CMAKE_CURRENT_SOURCE_DIR}/apps/cli.cmake)

# Videos of runs: peic_replay and peic_experiment --video, decoded again with ffmpeg.
foreach(t test_two_seconds_give_their_frames_and_the_robot_moves_in_each test_a_robot_at_rest_gives_still_frames
          test_a_run_that_became_non_finite_plays_to_its_last_finite_state test_experiment_video_covers_the_whole_run
          test_bad_input_says_what_to_do_and_writes_nothing)
  add_test(NAME replay.${t}
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/apps/replay_test.py
            --bin ${PROJECT_BINARY_DIR}/apps --repo ${PROJECT_SOURCE_DIR} Replay.${t})
  set_tests_properties(replay.${t} PROPERTIES LABELS integration TIMEOUT 300 ENVIRONMENT "${PEIC_TEST_PYTHONPATH}")
endforeach()

# Robots described as data (test/data/robots/): the programs run them unchanged.
foreach(t cartpole_physical_eic_tracks_and_balances_20s pendubot_physical_eic_tracks_and_balances_20s
          cartpole_gp_eic_beats_the_physical_model pendubot_gp_eic_beats_the_physical_model
          tutorial_commands_run_as_written the_papers_robots_as_data_run_as_the_built_ins
          no_source_file_names_the_test_robots)
  add_test(NAME robots.${t}
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/apps/robots_test.py
            --bin ${PROJECT_BINARY_DIR}/apps --repo ${PROJECT_SOURCE_DIR} RobotAsData.test_${t})
  if(t MATCHES "^no_source")
    set_tests_properties(robots.${t} PROPERTIES LABELS unit TIMEOUT 60 ENVIRONMENT "${PEIC_TEST_PYTHONPATH}")
  else()
    set_tests_properties(robots.${t} PROPERTIES LABELS "stability;integration" TIMEOUT 900
      ENVIRONMENT "${PEIC_TEST_PYTHONPATH}")
  endif()
endforeach()

# The envelope check (python/peic/envelope.py) on local threads and on a Dask LocalCluster
# (python3-distributed): 2 cart-pole variants, 2.5 s each, about 10 s. Labels: envelope, integration.
foreach(t test_local_threads_and_a_dask_cluster_give_the_same_envelope test_bad_input_is_refused)
  add_test(NAME envelope.${t}
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/apps/envelope_test.py
            --bin ${PROJECT_BINARY_DIR}/apps --repo ${PROJECT_SOURCE_DIR} Envelope.${t})
  set_tests_properties(envelope.${t} PROPERTIES LABELS "envelope;integration" TIMEOUT 120
    ENVIRONMENT "${PEIC_TEST_PYTHONPATH}")
endforeach()
