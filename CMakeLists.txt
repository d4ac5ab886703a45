cmake_minimum_required(VERSION 3.22)
project(peic VERSION 0.1.0 DESCRIPTION "GP-enhanced EIC/PEIC control of underactuated balance robots" LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(PEIC_BUILD_TESTS "Build the tests" ON)
option(PEIC_BUILD_BENCH "Build the benchmarks" ON)
option(PEIC_BUILD_APPS "Build the programs (needs MuJoCo and LCM)" ON)
option(PEIC_BUILD_PYTHON "Build the Python bindings peic._peic (needs the programs; pybind11)" ON)

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(GNUInstallDirs)
include(PeicDependencies)   # finds every dependency, names the Debian package when one is missing

add_compile_options(-Wall -Wextra -Wno-unused-parameter)
# Sanitizers for the hardening runs (scripts/test-sanitize): address,undefined
# (the default run) or thread (--thread; ThreadSanitizer cannot be combined with
# address or leak, but may be with undefined).
set(PEIC_SANITIZE "" CACHE STRING "Comma-separated -fsanitize= list (empty: none), e.g. address,undefined or thread")
if(PEIC_SANITIZE)
  string(REPLACE "," ";" _peic_sanitizers "${PEIC_SANITIZE}")
  if("thread" IN_LIST _peic_sanitizers AND ("address" IN_LIST _peic_sanitizers OR "leak" IN_LIST _peic_sanitizers))
    message(FATAL_ERROR "PEIC_SANITIZE=${PEIC_SANITIZE}: ThreadSanitizer cannot be combined with address or leak; "
                        "use -DPEIC_SANITIZE=thread in a separate build directory (scripts/test-sanitize --thread)")
  endif()
  add_compile_options(-fsanitize=${PEIC_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${PEIC_SANITIZE})
endif()
# libFuzzer targets (test/fuzz/, scripts/fuzz): clang only; instruments the whole
# build with ASan+UBSan and libFuzzer's coverage (the fuzz_* binaries link -fsanitize=fuzzer).
option(PEIC_FUZZ "Build the libFuzzer targets fuzz_* (needs clang)" OFF)
if(PEIC_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "PEIC_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++ "
                        "-DCMAKE_C_COMPILER=clang (Debian package clang), or run scripts/fuzz")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()
# Off by default so binaries stay portable; on, Eigen's exp and the GP queries
# vectorize with the host's AVX (bench/README.md has the figures).
option(PEIC_MARCH_NATIVE "Compile the whole project with -march=native (binaries run only on this CPU type)" OFF)
if(PEIC_MARCH_NATIVE)
  add_compile_options(-march=native)
endif()

# ---- peic::core: errors, the robot description, the shared run settings of an
# experiment file, the real-time helpers (rt/). Both processes of a run link it
# (Eigen, yaml-cpp and threads only; no Ceres, no MuJoCo, no LCM). ----
file(GLOB PEIC_BASE_SOURCES CONFIGURE_DEPENDS src/core/*.cpp src/rt/*.cpp)
# peic::version() and peic::source_revision(): a generated source (no compile definition
# reaches a consumer), rewritten on every build only when the revision changed.
set(PEIC_VERSION_SOURCE ${CMAKE_CURRENT_BINARY_DIR}/generated/version.cpp)
add_custom_target(peic_revision
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR} -DPEIC_VERSION=${PROJECT_VERSION}
          -DIN=${CMAKE_CURRENT_SOURCE_DIR}/src/core/version.cpp.in -DOUT=${PEIC_VERSION_SOURCE}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/peic_revision.cmake
  BYPRODUCTS ${PEIC_VERSION_SOURCE}
  COMMENT "peic: source revision"
  VERBATIM)
add_library(peic_core STATIC ${PEIC_BASE_SOURCES} ${PEIC_VERSION_SOURCE})
add_dependencies(peic_core peic_revision)
add_library(peic::core ALIAS peic_core)
set_target_properties(peic_core PROPERTIES POSITION_INDEPENDENT_CODE ON EXPORT_NAME core)
target_include_directories(peic_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(peic_core PUBLIC Eigen3::Eigen Threads::Threads PRIVATE yaml-cpp)

# ---- core library peic::peic: gp/, dynamics/, control/, rt/ (no MuJoCo, no LCM) ----
file(GLOB PEIC_CORE_SOURCES CONFIGURE_DEPENDS
  src/dynamics/*.cpp src/gp/*.cpp src/control/*.cpp)
# The GP query kernels for each ISA the library dispatches to at run time (src/gp/predict.cpp);
# elsewhere than x86-64 only the portable path is built.
set(PEIC_X86_64 OFF)
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  set(PEIC_X86_64 ON)
  set_source_files_properties(src/gp/kernels_avx2.cpp PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma")
  # -Wno-maybe-uninitialized: GCC 12's own avx512fintrin.h (_mm512_undefined_* in the
  # intrinsics' definitions, GCC bug 105593, fixed in GCC 13), not this code
  set_source_files_properties(src/gp/kernels_avx512.cpp PROPERTIES
    COMPILE_OPTIONS "-mavx512f;-mavx2;-mfma;-Wno-maybe-uninitialized")
else()
  list(FILTER PEIC_CORE_SOURCES EXCLUDE REGEX "src/gp/kernels_avx")
endif()
add_library(peic STATIC ${PEIC_CORE_SOURCES})
if(NOT PEIC_X86_64)
  target_compile_definitions(peic PRIVATE PEIC_GP_NO_SIMD=1)
endif()
add_library(peic::peic ALIAS peic)
set_target_properties(peic PROPERTIES POSITION_INDEPENDENT_CODE ON EXPORT_NAME peic)
target_include_directories(peic PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_include_directories(peic PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(peic PUBLIC peic_core Eigen3::Eigen Ceres::ceres Threads::Threads
                           PRIVATE ${PEIC_URDFDOM_TARGETS} yaml-cpp)

# ---- LCM message types (generated with lcm-gen into the build tree) ----
add_subdirectory(lcm_types)

# A part of peic as the static library peic::NAME (target TARGET): the sources of
# src/DIR/*.cpp, public headers under include/peic/, private ones under src/.
function(peic_part target name dir)
  file(GLOB _sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/${dir}/*.cpp)
  add_library(${target} STATIC ${_sources})
  add_library(peic::${name} ALIAS ${target})
  set_target_properties(${target} PROPERTIES POSITION_INDEPENDENT_CODE ON EXPORT_NAME ${name})
  target_include_directories(${target} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
    PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
endfunction()

if(PEIC_BUILD_APPS)
  # ---- peic::sim: the MuJoCo plant (never includes control/) ----
  peic_part(peic_sim sim sim)
  # core: the robot description and the run settings (sim/plant_setup.hpp); the
  # rigid-body chain of dynamics/rigid_body.hpp is header-only (Eigen).
  target_link_libraries(peic_sim PUBLIC peic_core Eigen3::Eigen mujoco::mujoco PRIVATE yaml-cpp)

  # ---- peic::render: videos of runs, MuJoCo's renderer headless (EGL) into ffmpeg ----
  peic_part(peic_render render render)
  target_link_libraries(peic_render PUBLIC peic_core mujoco::mujoco PRIVATE OpenGL::EGL)

  # ---- peic::experiment: in-process closed loop (controller + MuJoCo plant + sensors) ----
  # Sits above control/ and sim/ so that neither includes the other.
  peic_part(peic_experiment_lib experiment experiment)
  target_link_libraries(peic_experiment_lib PUBLIC peic::peic peic::sim PRIVATE yaml-cpp)

  # ---- peic::lcm: LCM glue (message conversion, transport) ----
  peic_part(peic_lcm lcm lcm)
  target_link_libraries(peic_lcm PUBLIC peic_core peic_lcm_types PkgConfig::LCM Eigen3::Eigen)

  add_subdirectory(apps)
  add_subdirectory(examples/device_driver)
  if(PEIC_BUILD_PYTHON)
    add_subdirectory(python)
  endif()
endif()

# Heap-allocation counter (interposed malloc family) shared by tests and benchmarks.
if(PEIC_BUILD_TESTS OR PEIC_BUILD_BENCH)
  add_library(peic_alloc_counter OBJECT test/support/alloc_counter.cpp)
  target_include_directories(peic_alloc_counter INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/test/support)
endif()
if(PEIC_BUILD_TESTS)
  enable_testing()
  add_subdirectory(test)
endif()
if(PEIC_BUILD_BENCH AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()
# The documentation site (target docs, not in ALL; test docs.*): the C++ API and the Python package
if(PEIC_BUILD_APPS AND PEIC_BUILD_PYTHON)
  add_subdirectory(docs)
endif()

# ---- install: headers, libraries, generated LCM headers, models, configs, the CMake
# package (one export set per component, cmake/peicConfig.cmake.in) and peic.pc ----
include(CMakePackageConfigHelpers)
install(DIRECTORY include/peic DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
# component core: peic::core, peic::peic (Eigen, Ceres, urdfdom, yaml-cpp)
install(TARGETS peic_core peic EXPORT peicCoreTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
set(PEIC_COMPONENTS core lcm)
if(PEIC_BUILD_APPS)
  # component lcm: peic::lcm_types, peic::lcm (LCM); sim: peic::sim (MuJoCo); render:
  # peic::render (MuJoCo, EGL); experiment: peic::experiment (core and sim)
  install(TARGETS peic_lcm_types peic_lcm EXPORT peicLcmTargets
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install(TARGETS peic_sim EXPORT peicSimTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install(TARGETS peic_render EXPORT peicRenderTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install(TARGETS peic_experiment_lib EXPORT peicExperimentTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
  list(APPEND PEIC_COMPONENTS sim render experiment)
else()
  install(TARGETS peic_lcm_types EXPORT peicLcmTargets)
endif()
foreach(_c ${PEIC_COMPONENTS})
  string(SUBSTRING ${_c} 0 1 _first)
  string(TOUPPER ${_first} _first)
  string(SUBSTRING ${_c} 1 -1 _rest)
  set(_C ${_first}${_rest})
  install(EXPORT peic${_C}Targets NAMESPACE peic:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/peic)
endforeach()
install(DIRECTORY models configs DESTINATION ${CMAKE_INSTALL_DATADIR}/peic)
# The Python module peic.launch (starts and tears down a run's processes; peic_experiment uses it).
install(DIRECTORY python/peic DESTINATION lib/python3/dist-packages
  PATTERN __pycache__ EXCLUDE)
configure_package_config_file(cmake/peicConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/peicConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/peic)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/peicConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/peicConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/peicConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/peic)
# pkg-config: the core (peic::peic and peic::core), relocatable (the prefix from the file's place)
file(RELATIVE_PATH PEIC_PC_PREFIX_FROM_PCFILEDIR /${CMAKE_INSTALL_LIBDIR}/pkgconfig /)
string(REGEX REPLACE "/$" "" PEIC_PC_PREFIX_FROM_PCFILEDIR "${PEIC_PC_PREFIX_FROM_PCFILEDIR}")
configure_file(cmake/peic.pc.in ${CMAKE_CURRENT_BINARY_DIR}/peic.pc @ONLY)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/peic.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
