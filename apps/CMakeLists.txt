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


# GP models: train / predict / info / export-header (peic::gp)
peic_app(peic_gp SOURCES peic_gp.cpp LIBS peic::peic)

# peic_closed_loop: runs one experiment config in-process (controller + MuJoCo plant + sensors).
peic_app(peic_closed_loop SOURCES closed_loop_main.cpp LIBS peic_cli peic_experiment_lib)
peic_app(peic_model_info SOURCES peic_model_info.cpp LIBS peic::peic peic::sim)

# Command-line helpers shared by the programs.
add_library(peic_cli STATIC common/cli.cpp)
target_include_directories(peic_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(peic_cli PRIVATE
  PEIC_DEFAULT_DATA_DIR="${PROJECT_SOURCE_DIR}"
  PEIC_INSTALLED_DATA_DIR="${CMAKE_INSTALL_FULL_DATADIR}/peic")

# The two processes of a run over LCM: the MuJoCo plant and the real-time controller.
peic_app(peic_plant SOURCES peic_plant.cpp LIBS peic_cli peic_experiment_lib peic::lcm)
peic_app(peic_controller SOURCES peic_controller.cpp LIBS peic_cli peic_experiment_lib peic::lcm)

# The experiment runner (Python 3, standard library; matplotlib for figures).
install(PROGRAMS peic_experiment DESTINATION ${CMAKE_INSTALL_BINDIR})

# The learning pipeline: excitation, Savitzky-Golay qdd, H^e targets, GP training -> .gpm
peic_app(peic_learn SOURCES peic_learn.cpp LIBS peic_cli peic_experiment_lib)

# LCM tools: decode a recorded log with peic's types; put bad traffic on a channel (robustness tests).
peic_app(peic_lcm_log SOURCES peic_lcm_log.cpp LIBS peic_cli peic::lcm)
peic_app(peic_lcm_inject SOURCES peic_lcm_inject.cpp LIBS peic_cli peic::lcm)
# Faults between plant and controller: drop, delay, duplicate, reorder, corrupt (robustness tests).
peic_app(peic_lcm_fault_proxy SOURCES peic_lcm_fault_proxy.cpp LIBS peic_cli peic::lcm)
install(FILES peic_figures.py peic_lcm_procs.py DESTINATION ${CMAKE_INSTALL_BINDIR})
