# The programs. peic_app(NAME SOURCES src... LIBS lib...)
function(peic_app name)
  cmake_parse_arguments(A "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${A_SOURCES})
  target_link_libraries(${name} PRIVATE ${A_LIBS})
  target_compile_definitions(${name} PRIVATE
    PEIC_DEFAULT_DATA_DIR="${PROJECT_SOURCE_DIR}"
    PEIC_INSTALLED_DATA_DIR="${CMAKE_INSTALL_FULL_DATADIR}/peic")
  install(TARGETS ${name} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endfunction()


# Command lines (CLI11) and JSON files (nlohmann-json) of the programs: Debian
# packages libcli11-dev and nlohmann-json3-dev.
find_package(CLI11 CONFIG QUIET)
if(NOT CLI11_FOUND)
  message(FATAL_ERROR "CLI11 not found: install the Debian package libcli11-dev (scripts/setup)")
endif()
find_package(nlohmann_json 3 CONFIG QUIET)
if(NOT nlohmann_json_FOUND)
  message(FATAL_ERROR "nlohmann_json not found: install the Debian package nlohmann-json3-dev (scripts/setup)")
endif()

# Helpers shared by the programs: the command line's conventions, the JSON files.
add_library(peic_cli STATIC common/cli.cpp common/summary_json.cpp)
set_target_properties(peic_cli PROPERTIES POSITION_INDEPENDENT_CODE ON)  # also in the Python module
target_include_directories(peic_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(peic_cli PUBLIC CLI11::CLI11 nlohmann_json::nlohmann_json)
target_compile_definitions(peic_cli PRIVATE
  PEIC_DEFAULT_DATA_DIR="${PROJECT_SOURCE_DIR}"
  PEIC_INSTALLED_DATA_DIR="${CMAKE_INSTALL_FULL_DATADIR}/peic")

# GP models: train / predict / info / export-header (peic::gp)
peic_app(peic_gp SOURCES peic_gp.cpp LIBS peic_cli peic::peic)

# peic_closed_loop: runs one experiment config in-process (controller + MuJoCo plant + sensors).
peic_app(peic_closed_loop SOURCES closed_loop_main.cpp LIBS peic_cli peic_experiment_lib)
# peic_error_bound: the ultimate bound of a run's external error, eq. (26) (Fig. 4(f)).
peic_app(peic_error_bound SOURCES peic_error_bound.cpp LIBS peic_cli peic::peic)
peic_app(peic_model_info SOURCES peic_model_info.cpp LIBS peic_cli peic::peic peic::sim)
# peic_design: gains (or LQR weights) designed from the model (control/design.hpp); reads the
# experiment file's sensors, so the experiment loader.
peic_app(peic_design SOURCES peic_design.cpp LIBS peic_cli peic_experiment_lib)

# The two processes of a run over LCM: the MuJoCo plant and the real-time controller.
# Each sees only its own side (test/apps/walls_test.py): the controller no MuJoCo, the plant no control/.
peic_app(peic_plant SOURCES peic_plant.cpp LIBS peic_cli peic::sim peic::lcm)
peic_app(peic_controller SOURCES peic_controller.cpp LIBS peic_cli peic::peic peic::lcm)

# peic_replay: a run's true states as an MP4 (MuJoCo's renderer, headless EGL; ffmpeg encodes).
peic_app(peic_replay SOURCES peic_replay.cpp LIBS peic_cli peic::sim peic::render peic::peic)

# The experiment runner: the entry point of peic.experiment (python/peic/experiment.py).
install(PROGRAMS peic_experiment DESTINATION ${CMAKE_INSTALL_BINDIR})

# The learning pipeline: excitation, Savitzky-Golay qdd, H^e targets, GP training -> .gpm
peic_app(peic_learn SOURCES peic_learn.cpp LIBS peic_cli peic_experiment_lib peic::lcm)

# LCM tools: decode a recorded log with peic's types; put bad traffic on a channel (robustness tests).
peic_app(peic_lcm_log SOURCES peic_lcm_log.cpp LIBS peic_cli peic::lcm)
peic_app(peic_lcm_inject SOURCES peic_lcm_inject.cpp LIBS peic_cli peic::lcm)
# Faults between plant and controller: drop, delay, duplicate, reorder, corrupt (robustness tests).
peic_app(peic_lcm_fault_proxy SOURCES peic_lcm_fault_proxy.cpp LIBS peic_cli peic::lcm)

