# A firmware project for the emulated Cortex-M7 board that knows slowfeat only as an installed
# package (see tests/package): firmware_core, the board support and the opt-in heap trap.
cmake_minimum_required(VERSION 3.22)
project(slowfeat_consumer_cortex_m7 LANGUAGES CXX)

find_package(slowfeat 0.1 CONFIG REQUIRED)
add_executable(consumer main.cpp)
set_target_properties(consumer PROPERTIES SUFFIX ".elf")
target_link_libraries(consumer PRIVATE slowfeat::firmware_core slowfeat::board_mps2_an500 slowfeat::heap_trap)

# Proves the opt-in heap trap works from the package: this image allocates and must end with
# the board's heap exit status (99).
add_executable(heap_probe heap_probe.cpp)
set_target_properties(heap_probe PROPERTIES SUFFIX ".elf")
target_link_libraries(heap_probe PRIVATE slowfeat::board_mps2_an500 slowfeat::heap_trap)
