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

