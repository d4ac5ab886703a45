# Installs the build into a fresh prefix and builds an outside, firmware-like
# CMake project against it with find_package(peic) and peic::peic.
add_test(NAME install.outside_consumer_links_peic
  COMMAND ${CMAKE_COMMAND}
    -DPEIC_BINARY_DIR=${PROJECT_BINARY_DIR}
    -DCONSUMER_SOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/install/consumer
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/install_consumer
    -DCMAKE_GENERATOR=${CMAKE_GENERATOR}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/install/consumer_test.cmake)
set_tests_properties(install.outside_consumer_links_peic PROPERTIES LABELS install TIMEOUT 600)
