# The programs' command lines, JSON files, readiness file and end of run
# (Python unittest driver, one ctest per case).
set(_peic_cli_tests
  LcmLog.test_summary_flag_before_or_after_the_log
  Usage.test_repeated_single_value_option_is_refused
  Usage.test_unknown_option_is_refused
  Usage.test_help_exits_0_on_stdout
  Usage.test_every_program_takes_quiet_and_verbose
  Usage.test_excluded_and_checked_values_are_usage_errors
  Json.test_quote_and_backslash_in_the_config_name_round_trip
  Json.test_no_state_gives_strict_json_with_nulls
  Json.test_fault_proxy_ready_file_and_summary
  EndOfRun.test_controller_exits_with_the_plant
  Learn.test_refused_fit_writes_no_model_and_an_accepted_one_does
  Design.test_a_feasible_design_is_written_and_runs
  Design.test_an_unmeetable_limit_is_named_with_its_excess_and_nothing_written
  Design.test_a_filtered_bem_derivative_and_a_missing_file_are_refused)
foreach(t ${_peic_cli_tests})
  add_test(NAME cli.${t}
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/apps/cli_test.py
            --bin ${PROJECT_BINARY_DIR}/apps --repo ${PROJECT_SOURCE_DIR} ${t})
  set_tests_properties(cli.${t} PROPERTIES LABELS integration TIMEOUT 120 ENVIRONMENT "${PEIC_TEST_PYTHONPATH}")
endforeach()
# a real-time run: not on cores shared with other tests
set_tests_properties(cli.EndOfRun.test_controller_exits_with_the_plant PROPERTIES RUN_SERIAL TRUE)
# sixteen programs' --help, three runs and two more programs (about 40 s idle)
set_tests_properties(cli.Usage.test_every_program_takes_quiet_and_verbose PROPERTIES TIMEOUT 600)
