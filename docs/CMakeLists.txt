# The documentation site (Sphinx + Breathe over Doxygen XML + autodoc + MyST; Debian packages
# doxygen python3-sphinx python3-breathe python3-myst-parser python3-sphinx-rtd-theme):
#   cmake --build build --target docs     -> build/docs/html/index.html
# Not in ALL; ctest -L docs builds it with warnings as errors (a renamed function fails it).
find_program(PEIC_DOXYGEN doxygen)
find_program(PEIC_SPHINX_BUILD sphinx-build)
set(PEIC_DOCS_BINARY_DIR ${PROJECT_BINARY_DIR}/docs)
configure_file(Doxyfile.in ${PEIC_DOCS_BINARY_DIR}/Doxyfile @ONLY)
set(PEIC_DOCS_COMMAND ${CMAKE_COMMAND} -DDOXYGEN=${PEIC_DOXYGEN} -DSPHINX_BUILD=${PEIC_SPHINX_BUILD}
    -DDOXYFILE=${PEIC_DOCS_BINARY_DIR}/Doxyfile -DSOURCE=${CMAKE_CURRENT_SOURCE_DIR}
    -DOUT=${PEIC_DOCS_BINARY_DIR} -DPYTHON_DIR=${PEIC_PYTHON_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/build_site.cmake)
add_custom_target(docs COMMAND ${PEIC_DOCS_COMMAND} USES_TERMINAL
  COMMENT "peic: the documentation site in ${PEIC_DOCS_BINARY_DIR}/html")
add_dependencies(docs peic_python)  # autodoc imports the built package
if(PEIC_BUILD_TESTS)
  add_test(NAME docs.site_builds_without_warnings COMMAND ${PEIC_DOCS_COMMAND})
  set_tests_properties(docs.site_builds_without_warnings PROPERTIES LABELS docs TIMEOUT 600)
endif()
