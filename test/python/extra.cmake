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
# peic.GaussianProcess (scikit-learn's estimator checks, GaussianProcessRegressor to 1e-9) and
# peic.Plant (a loop closed in Python equals run_closed_loop)
foreach(t scikit_learn_estimator_checks exact_gp_equals_gaussian_process_regressor_with_the_same_kernel
          clone_pickle_pipeline_and_cross_validation sparse_fits_and_two_outputs bad_parameters_say_what_is_wrong
          a_loop_closed_in_python_equals_run_closed_loop plant_of_a_robot_file_and_bad_input)
  add_test(NAME python.estimator.${t}
    COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python/test_estimator.py
            -k test_${t})
  set_tests_properties(python.estimator.${t} PROPERTIES LABELS unit TIMEOUT 300
    ENVIRONMENT "PYTHONPATH=${PEIC_PYTHON_DIR};PEIC_BIN_DIR=${PROJECT_BINARY_DIR}/apps;PEIC_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endforeach()
# Live views: the printed LCM URL, --lcm-url, scripts/lcm-spy
set(_live a_subscriber_attaches_to_a_live_run_through_the_printed_url lcm_url_runs_on_the_given_url_and_prints_it)
if(PEIC_BUILD_JAVA)
  list(APPEND _live lcm_spy_starts_on_this_java_with_peics_jar)
endif()
foreach(t ${_live})
  add_test(NAME python.live_view.${t}
    COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python/test_live_view.py
            -k test_${t})
  set_tests_properties(python.live_view.${t} PROPERTIES LABELS integration TIMEOUT 300
    ENVIRONMENT "PYTHONPATH=${PEIC_PYTHON_DIR};PEIC_SOURCE_DIR=${PROJECT_SOURCE_DIR};PEIC_LCM_TYPES_JAR=${PEIC_LCM_TYPES_JAR}")
endforeach()
# pip install . into a fresh venv (offline, Debian's setuptools), used from elsewhere; its stubs read by mypy
add_test(NAME python.pip_install_into_a_fresh_venv_works_offline_and_from_anywhere
  COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python/test_install.py)
set_tests_properties(python.pip_install_into_a_fresh_venv_works_offline_and_from_anywhere PROPERTIES
  LABELS install TIMEOUT 1200 ENVIRONMENT "PEIC_SOURCE_DIR=${PROJECT_SOURCE_DIR};PEIC_BUILD_DIR=${PROJECT_BINARY_DIR}")
# examples/*.ipynb executed with nbclient (python3-nbclient, python3-ipykernel), their outputs checked
foreach(t table_i_notebook new_robot_notebook gp_vs_sklearn_notebook)
  add_test(NAME python.examples.${t}
    COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python/test_notebooks.py
            -k test_${t})
  set_tests_properties(python.examples.${t} PROPERTIES LABELS integration TIMEOUT 900
    ENVIRONMENT "PYTHONPATH=${PEIC_PYTHON_DIR};PEIC_SOURCE_DIR=${PROJECT_SOURCE_DIR};PYDEVD_DISABLE_FILE_VALIDATION=1")
endforeach()
