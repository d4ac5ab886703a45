# Every test/<area>/*_test.cpp becomes one GoogleTest executable, labelled
# with its area. An area may add special rules in test/<area>/extra.cmake.
include(GoogleTest)

function(peic_test_area area label)
  file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/*_test.cpp)
  foreach(src ${srcs})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_link_libraries(${name} PRIVATE peic::peic GTest::gtest GTest::gtest_main ${ARGN})
    target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support)
    target_compile_definitions(${name} PRIVATE
      PEIC_SOURCE_DIR="${PROJECT_SOURCE_DIR}" PEIC_BINARY_DIR="${PROJECT_BINARY_DIR}")
    gtest_discover_tests(${name} PROPERTIES LABELS ${label} DISCOVERY_TIMEOUT 120)
    if(name IN_LIST PEIC_UNIT_TESTS_${area})
      # a second label: a list does not pass through gtest_discover_tests' PROPERTIES, so
      # the discovered tests (${name}_TESTS) are relabelled by a file ctest reads after them
      set(_relabel ${CMAKE_CURRENT_BINARY_DIR}/${name}_labels.cmake)
      file(WRITE ${_relabel} "foreach(t IN LISTS ${name}_TESTS)\n"
                             "  set_tests_properties(\"\${t}\" PROPERTIES LABELS \"${label};unit\")\n"
                             "endforeach()\n")
      set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${_relabel})
    endif()
  endforeach()
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/extra.cmake)
    include(${CMAKE_CURRENT_SOURCE_DIR}/${area}/extra.cmake)
  endif()
endfunction()

peic_test_area(core unit)
peic_test_area(gp unit)
peic_test_area(rt unit)
if(PEIC_BUILD_APPS)
  peic_test_area(dynamics unit peic::sim)
  peic_test_area(sim unit peic::sim)
  # The control-law tests are unit tests too; the closed-loop ones only stability tests.
  set(PEIC_UNIT_TESTS_control laws_test gp_residual_test local_gp_residual_test analysis_test config_test error_bound_test
      learning_test design_test)
  peic_test_area(control stability peic::sim)
  peic_test_area(lcm unit peic::lcm)
  peic_test_area(apps integration peic::sim peic::lcm)
  peic_test_area(fuzz unit)  # no *_test.cpp: test/fuzz/extra.cmake (regression replays, fuzz targets)
  if(PEIC_BUILD_PYTHON)
    peic_test_area(python unit)  # no *_test.cpp: test/python/extra.cmake (pytest)
  endif()
  if(PEIC_BUILD_JAVA)
    peic_test_area(java integration)  # no *_test.cpp: test/java/extra.cmake
  endif()
endif()
peic_test_area(walls unit)  # no *_test.cpp: test/walls/extra.cmake
peic_test_area(install install)
