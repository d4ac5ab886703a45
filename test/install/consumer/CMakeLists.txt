# A firmware-like binary outside the peic tree: links the core alone.
cmake_minimum_required(VERSION 3.22)
project(peic_firmware_demo LANGUAGES CXX)
find_package(peic 0.1 REQUIRED)
add_executable(firmware_demo firmware_demo.cpp)
target_link_libraries(firmware_demo PRIVATE peic::peic)
