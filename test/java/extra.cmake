# The Java LCM types jar (lcm_types/CMakeLists.txt) against peic_lcm_log, on logs written
# deterministically: java_sample_log's (lcm::LogFile) and a run's own state record.
add_executable(java_sample_log ${CMAKE_CURRENT_SOURCE_DIR}/java/write_sample_log.cpp)
target_link_libraries(java_sample_log PRIVATE peic::lcm_types PkgConfig::LCM)
add_test(NAME java.the_jar_decodes_a_log_as_peic_lcm_log_does
  COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/java/test_java_types.py)
set_tests_properties(java.the_jar_decodes_a_log_as_peic_lcm_log_does PROPERTIES LABELS integration TIMEOUT 300
  ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;PEIC_SOURCE_DIR=${PROJECT_SOURCE_DIR};PEIC_BIN_DIR=${PROJECT_BINARY_DIR}/apps;PEIC_LCM_TYPES_JAR=${PEIC_LCM_TYPES_JAR};PEIC_LCM_JAR=${PEIC_LCM_JAR};PEIC_JAVA_SAMPLE_LOG=$<TARGET_FILE:java_sample_log>")
