# Every test/<area>/*_test.cpp becomes one GoogleTest executable, labelled
# with its area. An area may add special rules in test/<area>/extra.cmake.
include(GoogleTest)

function(peic_test_area area label)
  file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/*_test.cpp)
  foreach(src ${srcs})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_link_libraries(${name} PRIVATE peic::peic GTest::gtest GTest::gtest_main ${ARGN})
    target_compile_definitions(${name} PRIVATE
      PEIC_SOURCE_DIR="${PROJECT_SOURCE_DIR}" PEIC_BINARY_DIR="${PROJECT_BINARY_DIR}")
    gtest_discover_tests(${name} PROPERTIES LABELS "${label}" DISCOVERY_TIMEOUT 120)
  endforeach()
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/extra.cmake)
    include(${CMAKE_CURRENT_SOURCE_DIR}/${area}/extra.cmake)
  endif()
endfunction()

peic_test_area(gp unit)
peic_test_area(rt unit)
if(PEIC_BUILD_APPS)
  peic_test_area(dynamics unit peic::sim)
  peic_test_area(sim unit peic::sim)
  peic_test_area(control stability peic::sim)
  peic_test_area(lcm unit peic::lcm)
  peic_test_area(apps integration peic::sim peic::lcm)
endif()
peic_test_area(install install)
