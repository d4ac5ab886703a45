# Generates C++ headers (package peic) with lcm-gen into the build tree.
file(GLOB PEIC_LCM_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.lcm)
set(PEIC_LCM_OUT ${CMAKE_CURRENT_BINARY_DIR}/include)
set(PEIC_LCM_TYPE_NAMES)  # lcmt_robot_state, ... (one type per file)
foreach(f ${PEIC_LCM_FILES})
  get_filename_component(name ${f} NAME_WE)
  list(APPEND PEIC_LCM_TYPE_NAMES ${name})
endforeach()
list(TRANSFORM PEIC_LCM_TYPE_NAMES REPLACE "(.+)" "${PEIC_LCM_OUT}/peic/\\1.hpp" OUTPUT_VARIABLE PEIC_LCM_HEADERS)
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

# Java classes of the same types, packaged as a jar (lcm-gen --java; Debian liblcm-java,
# default-jdk-headless): with it on CLASSPATH, lcm-spy and lcm-logplayer-gui decode peic's
# channels. Built when a JDK and lcm.jar are there (scripts/setup installs both).
option(PEIC_BUILD_JAVA "Build the Java LCM types jar (needs a JDK and liblcm-java)" ON)
if(PEIC_BUILD_JAVA)
  find_package(Java 1.8 COMPONENTS Development QUIET)
  find_file(PEIC_LCM_JAR lcm.jar PATHS /usr/share/java NO_DEFAULT_PATH)
  if(NOT Java_FOUND OR NOT PEIC_LCM_JAR)
    message(FATAL_ERROR "Java LCM types: install the Debian packages default-jdk-headless and liblcm-java "
                        "(scripts/setup), or configure with -DPEIC_BUILD_JAVA=OFF")
  endif()
  include(UseJava)
  set(PEIC_LCM_JAVA_OUT ${CMAKE_CURRENT_BINARY_DIR}/java)
  list(TRANSFORM PEIC_LCM_TYPE_NAMES REPLACE "(.+)" "${PEIC_LCM_JAVA_OUT}/peic/\\1.java"
       OUTPUT_VARIABLE PEIC_LCM_JAVA_SOURCES)
  add_custom_command(
    OUTPUT ${PEIC_LCM_JAVA_SOURCES}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${PEIC_LCM_JAVA_OUT}
    COMMAND ${LCM_GEN_EXECUTABLE} --java --jpath ${PEIC_LCM_JAVA_OUT} ${PEIC_LCM_FILES}
    DEPENDS ${PEIC_LCM_FILES}
    COMMENT "lcm-gen: generating peic LCM types (Java)"
    VERBATIM)
  add_jar(peic_lcm_types_java SOURCES ${PEIC_LCM_JAVA_SOURCES} INCLUDE_JARS ${PEIC_LCM_JAR}
          OUTPUT_NAME peic_lcm_types OUTPUT_DIR ${CMAKE_CURRENT_BINARY_DIR})
  set(PEIC_LCM_TYPES_JAR ${CMAKE_CURRENT_BINARY_DIR}/peic_lcm_types.jar CACHE INTERNAL "peic's LCM types, Java")
  install_jar(peic_lcm_types_java DESTINATION ${CMAKE_INSTALL_DATADIR}/java)
endif()
