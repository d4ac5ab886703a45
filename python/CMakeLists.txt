# The Python package peic: peic.launch (pure Python) and the compiled bindings peic._peic
# (pybind11, Debian packages pybind11-dev and python3-pybind11). In the build tree the
# package is assembled under build/python/peic: PYTHONPATH=build/python makes `import peic`
# work without installing.
find_package(Python3 COMPONENTS Interpreter Development.Module QUIET)
if(NOT Python3_FOUND)
  message(FATAL_ERROR "Python 3 headers not found: install the Debian package python3-dev (scripts/setup), "
                      "or configure with -DPEIC_BUILD_PYTHON=OFF")
endif()
find_package(pybind11 2.6 CONFIG QUIET)
if(NOT pybind11_FOUND)
  message(FATAL_ERROR "pybind11 not found: install the Debian packages pybind11-dev python3-pybind11 "
                      "(scripts/setup), or configure with -DPEIC_BUILD_PYTHON=OFF")
endif()

set(PEIC_PYTHON_DIR ${PROJECT_BINARY_DIR}/python CACHE INTERNAL "the build tree's Python package root")
pybind11_add_module(peic_python MODULE NO_EXTRAS bindings/peic_module.cpp)  # NO_EXTRAS: no LTO
set_target_properties(peic_python PROPERTIES OUTPUT_NAME _peic LIBRARY_OUTPUT_DIRECTORY ${PEIC_PYTHON_DIR}/peic)
target_link_libraries(peic_python PRIVATE peic_cli peic_experiment_lib yaml-cpp)

# the pure-Python modules beside the compiled one (copied on every build: edits show at once),
# and _paths.py: where this build's programs and its source tree are (peic.programs)
file(GLOB PEIC_PYTHON_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/peic/*.py ${CMAKE_CURRENT_SOURCE_DIR}/peic/py.typed)
set(_paths "# written by CMake (python/CMakeLists.txt): this build tree and its sources, for peic.programs\n")
string(APPEND _paths "SOURCE_DIR = \"${PROJECT_SOURCE_DIR}\"\nBINARY_DIR = \"${PROJECT_BINARY_DIR}\"\n")
file(CONFIGURE OUTPUT ${PEIC_PYTHON_DIR}/peic/_paths.py CONTENT "${_paths}")
add_custom_target(peic_python_sources ALL
  COMMAND ${CMAKE_COMMAND} -E copy_if_different ${PEIC_PYTHON_SOURCES} ${PEIC_PYTHON_DIR}/peic/
  COMMENT "peic: the Python package in ${PEIC_PYTHON_DIR}/peic")
add_dependencies(peic_python peic_python_sources)
# _peic.pyi beside the module (mypy's stubgen, Debian python3-mypy): the package is typed (py.typed).
# Debian's interpreter, as the scripts and tests use it (python3-* packages are for it).
find_program(PEIC_PYTHON3 NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT PEIC_PYTHON3)
  set(PEIC_PYTHON3 ${Python3_EXECUTABLE})
endif()
execute_process(COMMAND ${PEIC_PYTHON3} -c "import mypy.stubgen" RESULT_VARIABLE _no_stubgen OUTPUT_QUIET ERROR_QUIET)
if(_no_stubgen)
  message(WARNING "mypy's stubgen not found (Debian package python3-mypy, scripts/setup): peic._peic gets no .pyi")
else()
  add_custom_command(TARGET peic_python POST_BUILD
    COMMAND ${PEIC_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/make_stubs.py ${PEIC_PYTHON_DIR}/peic
    COMMENT "peic: type stubs ${PEIC_PYTHON_DIR}/peic/_peic.pyi (stubgen)")
endif()

install(TARGETS peic_python LIBRARY DESTINATION lib/python3/dist-packages/peic)
if(NOT _no_stubgen)
  install(FILES ${PEIC_PYTHON_DIR}/peic/_peic.pyi DESTINATION lib/python3/dist-packages/peic)
endif()
