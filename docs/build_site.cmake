# Builds the documentation site: Doxygen's XML of include/peic/, then Sphinx (Breathe, autodoc,
# MyST) with warnings as errors. Run by the target `docs` and the test `docs.site_builds_without_warnings`:
#   cmake -DDOXYGEN=... -DSPHINX_BUILD=... -DDOXYFILE=... -DSOURCE=docs/ -DOUT=... -DPYTHON_DIR=... -P build_site.cmake
foreach(tool DOXYGEN SPHINX_BUILD)
  if(NOT ${tool} OR ${tool} MATCHES "NOTFOUND$")
    message(FATAL_ERROR "docs: ${tool} not found: install the Debian packages doxygen python3-sphinx "
                        "python3-breathe python3-myst-parser python3-sphinx-rtd-theme (scripts/setup), then re-run cmake")
  endif()
endforeach()
file(REMOVE_RECURSE ${OUT}/doxygen/xml)
execute_process(COMMAND ${DOXYGEN} ${DOXYFILE} RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "docs: Doxygen warned or failed on the headers (above)")
endif()
# -E: a fresh environment, so every page is read again and every warning shows
execute_process(COMMAND ${CMAKE_COMMAND} -E env PEIC_DOXYGEN_XML=${OUT}/doxygen/xml PEIC_PYTHON_DIR=${PYTHON_DIR}
                        ${SPHINX_BUILD} -E -W --keep-going -q -b html -d ${OUT}/doctrees ${SOURCE} ${OUT}/html
                RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "docs: Sphinx warned or failed (above); -W makes a warning an error")
endif()
message(STATUS "docs: ${OUT}/html/index.html")
