# peic_bench: one Google Benchmark executable from every bench/*.cpp.
#   ninja -C build peic_bench && ./build/bench/peic_bench --benchmark_filter=Gp
# PEIC_NATIVE compiles the benchmark's own code with -march=native; the GP queries and
# the control step are the library's (src/gp/predict.cpp, src/control/controller.cpp),
# compiled with its default flags whatever the bench is compiled with.
option(PEIC_NATIVE "Compile peic_bench with -march=native" OFF)
file(GLOB PEIC_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(NOT TARGET peic_experiment_lib)
  list(FILTER PEIC_BENCH_SOURCES EXCLUDE REGEX "control_[a-z]+\\.cpp$")
endif()
add_executable(peic_bench ${PEIC_BENCH_SOURCES})
target_link_libraries(peic_bench PRIVATE peic::peic benchmark::benchmark peic_alloc_counter)
# The in-run reference of BM_GpMean/BM_GpMeanVar (native/gp_reference.hpp): Eigen compiled
# for this host, in a shared library whose symbols (Eigen's instantiations among them) stay
# hidden, so the library and the benchmark keep their own default-flag code.
add_library(peic_bench_native SHARED native/gp_reference.cpp)
target_link_libraries(peic_bench_native PRIVATE Eigen3::Eigen)
target_compile_options(peic_bench_native PRIVATE -march=native -Wno-maybe-uninitialized)  # GCC bug 105593
set_target_properties(peic_bench_native PROPERTIES CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
target_link_libraries(peic_bench PRIVATE peic_bench_native)
# The control benchmarks build their controllers and record their sensor inputs with the
# experiment helpers (make_controller, make_plant, run_closed_loop: MuJoCo).
if(TARGET peic_experiment_lib)
  target_link_libraries(peic_bench PRIVATE peic_experiment_lib)
else()
  message(WARNING "peic_bench without BM_ControlStep/BM_BemSolve: they need peic_experiment_lib (PEIC_BUILD_APPS=ON)")
  target_compile_definitions(peic_bench PRIVATE PEIC_BENCH_NO_CONTROL=1)
endif()
target_compile_definitions(peic_bench PRIVATE PEIC_BENCH_REPO="${PROJECT_SOURCE_DIR}")
# A project-wide -march=native (top-level PEIC_MARCH_NATIVE, bench/README.md) already gives
# the bench the flag with the library's own (wider) alignment: then nothing to do here.
if(PEIC_NATIVE AND NOT PEIC_MARCH_NATIVE)
  # Eigen's alignment must match the library's (built without -march=native): keep 16 bytes,
  # so objects and heap blocks shared with libpeic have one layout and one allocator (plain
  # malloc, as in the library); the wider AVX loads are then unaligned ones.
  target_compile_options(peic_bench PRIVATE -march=native)
  target_compile_definitions(peic_bench PRIVATE EIGEN_MAX_ALIGN_BYTES=16 EIGEN_MALLOC_ALREADY_ALIGNED=1)
endif()
# peic_lcm_pingpong (floor/): the LCM ping-pong under the loop's round trip (bench/loop --floor).
# Its own program, not a Google Benchmark: two processes, one per side.
if(TARGET peic_cli AND TARGET peic_lcm)
  add_executable(peic_lcm_pingpong floor/lcm_pingpong.cpp)
  target_link_libraries(peic_lcm_pingpong PRIVATE peic_cli peic::lcm peic::peic)
endif()
# peic_gp_study (study/): accuracy per microsecond of the learned models (bench/README.md).
if(TARGET peic_cli AND TARGET peic_experiment_lib)
  add_executable(peic_gp_study study/gp_study.cpp)
  target_link_libraries(peic_gp_study PRIVATE peic_cli peic_experiment_lib)
endif()

# Their tests (test/apps/bench_programs_test.py: conventions, bad input, the ping-pong in each
# mode), registered here because bench/ is configured after test/.
if(PEIC_BUILD_TESTS AND TARGET peic_lcm_pingpong AND TARGET peic_gp_study)
  foreach(t Usage.test_help_exits_0_on_stdout Usage.test_bad_values_are_usage_errors
            Usage.test_bad_input_says_what_is_wrong PingPong.test_every_mode_answers_and_reports_its_threads)
    add_test(NAME bench_programs.${t}
      COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/test/apps/bench_programs_test.py
              --bin ${CMAKE_CURRENT_BINARY_DIR} --repo ${PROJECT_SOURCE_DIR} ${t})
    set_tests_properties(bench_programs.${t} PROPERTIES LABELS integration TIMEOUT 180
      ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python")
  endforeach()
endif()
