# The Python bindings (python/bindings/peic_module.cpp) under pytest (python3-pytest):
# one ctest entry per test function, with the build tree's package on PYTHONPATH.
foreach(t sklearn_hyperparameters_give_sklearns_predictions fit_and_predict_equal_the_peic_gp_program
          save_load_and_export_header closed_loop_equals_peic_closed_loop_and_step_reproduces_it
          dynamics_of_the_papers_nominal_model_and_a_urdf errors_are_python_exceptions_with_peics_messages
          the_pure_python_part_imports_without_the_compiled_module imported_hyperparameters_and_inducing_points)
  add_test(NAME python.${t}
    COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python/test_bindings.py
            -k test_${t})
  set_tests_properties(python.${t} PROPERTIES LABELS unit TIMEOUT 300
    ENVIRONMENT "PYTHONPATH=${PEIC_PYTHON_DIR};PEIC_BIN_DIR=${PROJECT_BINARY_DIR}/apps;PEIC_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endforeach()
add_test(NAME python.readme_python_example_runs_as_written
  COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python/test_readme.py)
set_tests_properties(python.readme_python_example_runs_as_written PROPERTIES LABELS stability TIMEOUT 600
  ENVIRONMENT "PYTHONPATH=${PEIC_PYTHON_DIR};PEIC_BIN_DIR=${PROJECT_BINARY_DIR}/apps;PEIC_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
# peic_learn --from-log (an LCM run by peic_experiment, and the same run in-process)
foreach(t an_lcm_log_and_the_in_process_run_give_the_same_model a_csv_with_a_gap_or_a_missing_column_is_refused)
  add_test(NAME python.learn_from_log.${t}
    COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python/test_learn_from_log.py
            -k test_${t})
  set_tests_properties(python.learn_from_log.${t} PROPERTIES LABELS integration TIMEOUT 600
    ENVIRONMENT "PYTHONPATH=${PEIC_PYTHON_DIR};PEIC_BIN_DIR=${PROJECT_BINARY_DIR}/apps;PEIC_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endforeach()
