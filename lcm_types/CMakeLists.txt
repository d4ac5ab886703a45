# Generates C++ headers (package peic) with lcm-gen into the build tree.
file(GLOB PEIC_LCM_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.lcm)
set(PEIC_LCM_OUT ${CMAKE_CURRENT_BINARY_DIR}/include)
set(PEIC_LCM_HEADERS)
foreach(f ${PEIC_LCM_FILES})
  get_filename_component(name ${f} NAME_WE)
  list(APPEND PEIC_LCM_HEADERS ${PEIC_LCM_OUT}/peic/${name}.hpp)
endforeach()
add_custom_command(
  OUTPUT ${PEIC_LCM_HEADERS}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${PEIC_LCM_OUT}
  COMMAND ${LCM_GEN_EXECUTABLE} --cpp --cpp-std c++11 --cpp-hpath ${PEIC_LCM_OUT} ${PEIC_LCM_FILES}
  DEPENDS ${PEIC_LCM_FILES}
  COMMENT "lcm-gen: generating peic LCM types"
  VERBATIM)
add_custom_target(peic_lcm_gen DEPENDS ${PEIC_LCM_HEADERS})
add_library(peic_lcm_types INTERFACE)
add_library(peic::lcm_types ALIAS peic_lcm_types)
set_target_properties(peic_lcm_types PROPERTIES EXPORT_NAME lcm_types)
add_dependencies(peic_lcm_types peic_lcm_gen)
target_include_directories(peic_lcm_types INTERFACE
  $<BUILD_INTERFACE:${PEIC_LCM_OUT}>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/peic/lcm_types>)
install(DIRECTORY ${PEIC_LCM_OUT}/peic DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/peic/lcm_types)
