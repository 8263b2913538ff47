# A host project that knows slowfeat only as an installed package (see tests/package).
cmake_minimum_required(VERSION 3.22)
project(slowfeat_consumer_host LANGUAGES CXX)

find_package(slowfeat 0.1 CONFIG REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE slowfeat::firmware_core slowfeat::host_sim)
