# The walls between peic's parts, from the compiler's include closures and the
# programs' linked libraries and symbols (test/walls/walls_test.py).
if(PEIC_BUILD_APPS)
  foreach(t test_core_includes_neither_mujoco_nor_lcm test_sim_never_includes_control
            test_controller_program_has_no_mujoco test_plant_program_never_includes_the_controller
            test_device_driver_has_neither_mujoco_nor_the_controller)
    add_test(NAME walls.${t}
      COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/walls/walls_test.py
              --build ${PROJECT_BINARY_DIR} --source ${PROJECT_SOURCE_DIR} Walls.${t})
    set_tests_properties(walls.${t} PROPERTIES LABELS unit TIMEOUT 300)
  endforeach()
endif()
