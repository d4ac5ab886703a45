# cmake -P script: install, then build outside consumers against the install tree:
#  1. the core alone (find_package(peic COMPONENTS core)) with MuJoCo's, EGL's and LCM's
#     CMake and pkg-config files hidden from it; its programs run and link none of them;
#  2. the same program through pkg-config (peic.pc), with the same files hidden;
#  3. every component, every public header compiled with the target that owns it;
#  4. the installed Python package.
file(REMOVE_RECURSE ${WORK_DIR})
set(prefix ${WORK_DIR}/prefix)
execute_process(COMMAND ${CMAKE_COMMAND} --install ${PEIC_BINARY_DIR} --prefix ${prefix}
  RESULT_VARIABLE rc OUTPUT_QUIET)
if(rc)
  message(FATAL_ERROR "cmake --install failed (${rc})")
endif()
include(GNUInstallDirs)
foreach(f include/peic/dynamics/model.hpp include/peic/lcm_types/peic/lcmt_robot_state.hpp
          ${CMAKE_INSTALL_LIBDIR}/cmake/peic/peicConfig.cmake ${CMAKE_INSTALL_LIBDIR}/cmake/peic/peicCoreTargets.cmake
          ${CMAKE_INSTALL_LIBDIR}/pkgconfig/peic.pc share/peic/models)
  if(NOT EXISTS ${prefix}/${f})
    message(FATAL_ERROR "install tree lacks ${f}")
  endif()
endforeach()

# ---- what to hide: MuJoCo's CMake package directory, EGL (FindOpenGL), LCM; and a
# pkg-config search path of every system .pc file but LCM's, EGL's and OpenGL's ----
file(GLOB _mujoco_configs /usr/lib/*/cmake/mujoco/mujocoConfig.cmake /usr/lib/cmake/mujoco/mujocoConfig.cmake
     /usr/share/cmake/mujoco/mujocoConfig.cmake /usr/local/lib/cmake/mujoco/mujocoConfig.cmake)
set(ignore_path)
foreach(c ${_mujoco_configs})
  get_filename_component(d ${c} DIRECTORY)
  list(APPEND ignore_path ${d})
endforeach()
# an initial cache for the core consumer (a list on a command line would be split on its way)
set(hide_cache ${WORK_DIR}/hide.cmake)
file(WRITE ${hide_cache} "set(CMAKE_IGNORE_PATH \"${ignore_path}\" CACHE STRING \"\")\n"
                         "set(CMAKE_DISABLE_FIND_PACKAGE_OpenGL ON CACHE BOOL \"\")\n")
execute_process(COMMAND pkg-config --variable pc_path pkg-config OUTPUT_VARIABLE pc_path
  OUTPUT_STRIP_TRAILING_WHITESPACE RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "pkg-config --variable pc_path pkg-config failed")
endif()
set(pc_dir ${WORK_DIR}/pkgconfig-hidden)
file(MAKE_DIRECTORY ${pc_dir})
string(REPLACE ":" ";" pc_path "${pc_path}")
set(hidden_pc)
foreach(d ${pc_path})
  file(GLOB pcs ${d}/*.pc)
  foreach(pc ${pcs})
    get_filename_component(name ${pc} NAME)
    if(name MATCHES "^(lcm|lcm-java|egl|gl|glx|opengl|glesv1_cm|glesv2|mujoco)\\.pc$")
      list(APPEND hidden_pc ${name})
    elseif(NOT EXISTS ${pc_dir}/${name})
      file(CREATE_LINK ${pc} ${pc_dir}/${name} SYMBOLIC)
    endif()
  endforeach()
endforeach()
message(STATUS "hidden from the core consumers: ${ignore_path}, find_package(OpenGL), pkg-config ${hidden_pc}")
set(hide_env ${CMAKE_COMMAND} -E env PKG_CONFIG_LIBDIR=${pc_dir} PKG_CONFIG_PATH=${prefix}/${CMAKE_INSTALL_LIBDIR}/pkgconfig)

function(run_checked what)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(rc)
    message(FATAL_ERROR "${what} failed (${rc}):\n${out}\n${err}")
  endif()
  set(out "${out}" PARENT_SCOPE)
endfunction()

# A program of the core links neither MuJoCo, nor LCM, nor EGL / OpenGL.
function(check_links_core_only exe)
  run_checked("ldd ${exe}" ldd ${exe})
  if(out MATCHES "libmujoco|liblcm|libEGL|libGL|libOpenGL")
    message(FATAL_ERROR "${exe} links the simulator or LCM:\n${out}")
  endif()
endfunction()

# ---- 1. the core with CMake ----
set(core_build ${WORK_DIR}/core)
run_checked("configuring the core consumer (MuJoCo, EGL, LCM hidden)"
  ${hide_env} ${CMAKE_COMMAND} -S ${CONSUMER_SOURCE_DIR} -B ${core_build} -G ${CMAKE_GENERATOR}
    -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH=${prefix} -DPEIC_CONSUMER_COMPONENTS=core
    -DPEIC_CONSUMER_EXPECT_HIDDEN=ON -C ${hide_cache})
run_checked("building the core consumer" ${hide_env} ${CMAKE_COMMAND} --build ${core_build})
foreach(demo firmware_demo loop_demo)
  check_links_core_only(${core_build}/${demo})
  run_checked(${demo} ${core_build}/${demo})
  message(STATUS "${demo} (core, MuJoCo/EGL/LCM hidden): ${out}")
endforeach()

# ---- 2. the core with pkg-config ----
run_checked("pkg-config --cflags --libs peic (MuJoCo, EGL, LCM hidden)" ${hide_env} pkg-config --cflags --libs peic)
string(STRIP "${out}" pc_flags)
separate_arguments(pc_flags UNIX_COMMAND "${pc_flags}")
set(pc_exe ${WORK_DIR}/firmware_demo_pkgconfig)
run_checked("c++ firmware_demo.cpp $(pkg-config --cflags --libs peic)"
  c++ -std=c++17 -O2 ${CONSUMER_SOURCE_DIR}/firmware_demo.cpp -o ${pc_exe} ${pc_flags})
check_links_core_only(${pc_exe})
run_checked(firmware_demo_pkgconfig ${pc_exe})
message(STATUS "firmware_demo (pkg-config peic): ${out}")

# ---- 3. every component and every header ----
file(STRINGS ${prefix}/${CMAKE_INSTALL_LIBDIR}/cmake/peic/peicConfig.cmake _installed REGEX "^set\\(_peic_installed ")
string(REGEX REPLACE "^set\\(_peic_installed (.*)\\)$" "\\1" components "${_installed}")
string(REPLACE "\\;" ";" components "${components}")  # file(STRINGS) escapes a line's semicolons
string(REPLACE " " ";" components "${components}")
string(REPLACE ";" "," components_arg "${components}")  # a list would be split on its way through run_checked
run_checked("configuring the consumer of every component (${components})"
  ${CMAKE_COMMAND} -S ${CONSUMER_SOURCE_DIR} -B ${WORK_DIR}/all -G ${CMAKE_GENERATOR} -DCMAKE_BUILD_TYPE=Release
    -DCMAKE_PREFIX_PATH=${prefix} "-DPEIC_CONSUMER_COMPONENTS=${components_arg}")
run_checked("building the consumer of every component" ${CMAKE_COMMAND} --build ${WORK_DIR}/all)
message(STATUS "every component (${components}): configured and built, every header compiled")

# ---- 4. the installed Python package: import peic from the prefix alone (not the build tree), and use it ----
if(EXISTS ${PEIC_BINARY_DIR}/python/peic)
  # execute_process directly: the Python text holds semicolons, which a function's ARGN would split
  execute_process(COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${prefix}/lib/python3/dist-packages
      /usr/bin/python3 -c "import peic, numpy; assert peic.__file__.startswith('${prefix}'), peic.__file__; \
m = peic.nominal_model('furuta_n1', 'furuta'); print(peic.__version__, m.name, m.mass(numpy.zeros(2))[0, 0])"
    RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(rc OR NOT out MATCHES "furuta-n1")
    message(FATAL_ERROR "import peic from the install tree failed (${rc}):\n${out}\n${err}")
  endif()
  message(STATUS "import peic (installed): ${out}")
endif()
