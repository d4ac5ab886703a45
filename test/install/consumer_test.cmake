# cmake -P script: install, configure the consumer against the install tree, build, run.
file(REMOVE_RECURSE ${WORK_DIR})
set(prefix ${WORK_DIR}/prefix)
execute_process(COMMAND ${CMAKE_COMMAND} --install ${PEIC_BINARY_DIR} --prefix ${prefix}
  RESULT_VARIABLE rc OUTPUT_QUIET)
if(rc)
  message(FATAL_ERROR "cmake --install failed (${rc})")
endif()
foreach(f include/peic/dynamics/model.hpp include/peic/lcm_types/peic/lcmt_robot_state.hpp
          lib/cmake/peic/peicConfig.cmake share/peic/models)
  if(NOT EXISTS ${prefix}/${f})
    message(FATAL_ERROR "install tree lacks ${f}")
  endif()
endforeach()
execute_process(COMMAND ${CMAKE_COMMAND} -S ${CONSUMER_SOURCE_DIR} -B ${WORK_DIR}/build -G ${CMAKE_GENERATOR}
    -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH=${prefix}
  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(rc)
  message(FATAL_ERROR "configuring the outside consumer failed:\n${out}\n${err}")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} --build ${WORK_DIR}/build RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(rc)
  message(FATAL_ERROR "building the outside consumer failed:\n${out}\n${err}")
endif()
foreach(demo firmware_demo loop_demo)
  execute_process(COMMAND ${WORK_DIR}/build/${demo} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(rc)
    message(FATAL_ERROR "${demo} failed (${rc}):\n${out}\n${err}")
  endif()
  message(STATUS "${demo}: ${out}")
endforeach()
# the installed Python package: import peic from the prefix alone (not the build tree), and use it
if(EXISTS ${PEIC_BINARY_DIR}/python/peic)
  execute_process(COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${prefix}/lib/python3/dist-packages
      /usr/bin/python3 -c "import peic, numpy; assert peic.__file__.startswith('${prefix}'), peic.__file__; \
m = peic.nominal_model('furuta_n1', 'furuta'); print(peic.__version__, m.name, m.mass(numpy.zeros(2))[0, 0])"
    RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(rc)
    message(FATAL_ERROR "import peic from the install tree failed (${rc}):\n${out}\n${err}")
  endif()
  message(STATUS "import peic (installed): ${out}")
endif()
