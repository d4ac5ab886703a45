# The device-driver example (README.md): peic_device_driver, the skeleton of a driver for a
# robot on a serial port, and peic_simulated_device, its far end with MuJoCo behind a
# pseudo-terminal. Built in peic's tree (it uses the programs' command-line helpers,
# apps/common). The frames' CRC is zlib's crc32 (Debian zlib1g-dev): the IEEE CRC-32 an
# MCU's CRC unit computes, from a library rather than a table of our own.
find_package(ZLIB QUIET)
if(NOT ZLIB_FOUND)
  message(FATAL_ERROR "zlib not found: install the Debian package zlib1g-dev (scripts/setup)")
endif()
add_library(peic_serial_protocol STATIC serial_protocol.cpp)
target_include_directories(peic_serial_protocol PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(peic_serial_protocol PUBLIC peic_core PRIVATE ZLIB::ZLIB)

# The driver: peic's core and LCM only (no MuJoCo, no control/; test/walls checks it).
peic_app(peic_device_driver SOURCES driver.cpp LIBS peic_cli peic_serial_protocol peic::lcm)
# The simulated device: MuJoCo at the far end of the serial port.
peic_app(peic_simulated_device SOURCES simulated_device.cpp LIBS peic_cli peic_serial_protocol peic::sim)
# beside the other programs (build/apps), where the tests and PEIC_BIN_DIR look
set_target_properties(peic_device_driver peic_simulated_device PROPERTIES
  RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/apps)
