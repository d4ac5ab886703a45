# GP tests beyond the glob (included from peic_test_area(gp unit)).
# 1. The CLI integration test needs the peic_gp program built first.
if(TARGET gp_cli_test AND TARGET peic_gp)
  add_dependencies(gp_cli_test peic_gp)
  target_compile_definitions(gp_cli_test PRIVATE PEIC_GP_EXE="$<TARGET_FILE:peic_gp>")
endif()

# 2. Header export: a generator trains a model on a committed fixture, saves it (.gpm) and
#    writes it as a C++ header of constexpr arrays; gp_header_export_check compiles that
#    header and checks it predicts exactly what the loaded .gpm predicts.
set(_gp_gen_dir ${CMAKE_CURRENT_BINARY_DIR}/gp_generated)
add_executable(gp_header_gen ${CMAKE_CURRENT_SOURCE_DIR}/gp/header_gen.cpp)
target_link_libraries(gp_header_gen PRIVATE peic::peic)
target_compile_definitions(gp_header_gen PRIVATE PEIC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_custom_command(
  OUTPUT ${_gp_gen_dir}/gp_fixture_model.hpp ${_gp_gen_dir}/gp_fixture_model.gpm
  COMMAND ${CMAKE_COMMAND} -E make_directory ${_gp_gen_dir}
  COMMAND gp_header_gen ${_gp_gen_dir}/gp_fixture_model.gpm ${_gp_gen_dir}/gp_fixture_model.hpp
  DEPENDS gp_header_gen ${PROJECT_SOURCE_DIR}/test/data/gp/sk2d_train.csv
  COMMENT "Exporting a GP fixture model as a C++ header")
add_executable(gp_header_export_check ${CMAKE_CURRENT_SOURCE_DIR}/gp/header_export_check.cpp
                                      ${_gp_gen_dir}/gp_fixture_model.hpp)
target_include_directories(gp_header_export_check PRIVATE ${_gp_gen_dir})
target_link_libraries(gp_header_export_check PRIVATE peic::peic GTest::gtest GTest::gtest_main)
target_compile_definitions(gp_header_export_check PRIVATE
  PEIC_SOURCE_DIR="${PROJECT_SOURCE_DIR}" PEIC_GP_FIXTURE_MODEL="${_gp_gen_dir}/gp_fixture_model.gpm")
gtest_discover_tests(gp_header_export_check PROPERTIES LABELS "unit" DISCOVERY_TIMEOUT 120)
