# LCM tests beyond the glob (included from peic_test_area(lcm unit ...)).
# The command-path allocation test counts with the shared interposed malloc family.
target_link_libraries(publish_alloc_test PRIVATE peic_alloc_counter)
# The log-decoding test runs the peic_lcm_log program on a log it writes.
if(TARGET log_decode_test AND TARGET peic_lcm_log)
  add_dependencies(log_decode_test peic_lcm_log)
  target_compile_definitions(log_decode_test PRIVATE PEIC_LCM_LOG_EXE="$<TARGET_FILE:peic_lcm_log>")
endif()
