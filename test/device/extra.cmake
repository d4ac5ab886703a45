# The device seam (included from peic_test_area(device integration ...)): the example's
# frames and port as unit tests, and the driver against the simulated device over a
# pseudo-terminal, with the controller over LCM, as processes in real time.
target_link_libraries(serial_protocol_test PRIVATE peic_serial_protocol)
set(_relabel ${CMAKE_CURRENT_BINARY_DIR}/serial_protocol_test_labels.cmake)
file(WRITE ${_relabel} "foreach(t IN LISTS serial_protocol_test_TESTS)\n"
                       "  set_tests_properties(\"\${t}\" PROPERTIES LABELS \"device;unit\")\n"
                       "endforeach()\n")
set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${_relabel})
foreach(t Device.test_furuta_gp_eic_balances_30_s_through_the_serial_port_and_a_corrupt_frame_is_dropped
          Device.test_a_device_that_goes_silent_gets_a_safe_stop_and_every_process_exits_cleanly
          Device.test_a_device_that_comes_back_gets_a_safe_stop_and_the_run_resumes)
  add_test(NAME device.${t}
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/device/device_test.py
            --bin ${PROJECT_BINARY_DIR}/apps --repo ${PROJECT_SOURCE_DIR} ${t})
  # real time: not on cores shared with other tests
  set_tests_properties(device.${t} PROPERTIES LABELS "device;integration;timing" TIMEOUT 300 RUN_SERIAL TRUE
    ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python")  # the build tree's package peic
endforeach()
