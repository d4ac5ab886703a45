# model_info_test runs the peic_model_info binary: build it first.
if(TARGET model_info_test AND TARGET peic_model_info)
  add_dependencies(model_info_test peic_model_info)
endif()

# Plant and controller as two processes over LCM (Python unittest driver).
# Realtime.test_leg_200hz_10s_holds_its_rate is not registered yet: the leg's
# physical PEIC has too little margin for real-time command jitter and falls
# in about 1 run of 6 (issue "Real-time processes", still open).
set(_peic_proc_tests
  Lockstep.test_lockstep_matches_in_process_simulation
  Lockstep.test_nan_in_state_gives_safe_command
  Lockstep.test_recorded_log_decodes_with_generated_types
  Realtime.test_furuta_400hz_10s_holds_its_rate
  Faults.test_killed_plant_gives_zero_command_within_3_periods_and_exit
  Faults.test_killed_controller_plant_watchdog_zeroes_input
  Faults.test_garbage_on_both_channels_is_dropped_and_counted)
foreach(t ${_peic_proc_tests})
  add_test(NAME processes.${t}
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/apps/processes_test.py
            --bin ${PROJECT_BINARY_DIR}/apps --repo ${PROJECT_SOURCE_DIR} ${t})
  set(_labels integration)
  if(t MATCHES "^Realtime|^Faults")
    list(APPEND _labels timing)
    # real-time cases must not share the 2 cores with other tests
    set_tests_properties(processes.${t} PROPERTIES RUN_SERIAL TRUE)
  endif()
  set_tests_properties(processes.${t} PROPERTIES LABELS "${_labels}" TIMEOUT 180)
endforeach()

