cmake_minimum_required(VERSION 3.22)
project(slowfeat VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(SLOWFEAT_NATIVE "Tune host code for this CPU (-march=native)" OFF)
option(SLOWFEAT_WERROR "Treat warnings in project code as errors" ON)

# Warnings for project code only (third-party headers come in as SYSTEM includes).
add_library(slowfeat_warnings INTERFACE)
target_compile_options(slowfeat_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow
                       -Wnon-virtual-dtor -Wcast-qual $<$<BOOL:${SLOWFEAT_WERROR}>:-Werror>)

if(CMAKE_CROSSCOMPILING)
  # Controller build: firmware_core and the board images only. Eigen is header-only and the
  # same for every target, so its package config may come from the build machine.
  find_package(Eigen3 3.3 REQUIRED NO_MODULE CMAKE_FIND_ROOT_PATH_BOTH)
  enable_testing()
  add_subdirectory(firmware_core)
  include(cmake/package.cmake)
  add_subdirectory(tests/package)
  return()
endif()

if(SLOWFEAT_NATIVE)
  add_compile_options(-march=native)
endif()
# The Python module (python/) links the static libraries into a shared object, which needs
# position-independent code; without semantic interposition GCC still inlines and
# specialises within a library as it does for the executables' default -fPIE.
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
add_compile_options(-fno-semantic-interposition)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(box2d REQUIRED)
find_package(ccd REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(PNG REQUIRED)
find_package(Threads REQUIRED)
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)

enable_testing()
add_subdirectory(firmware_core)
add_subdirectory(host_sim)
add_subdirectory(python)
add_subdirectory(tests)
add_subdirectory(bench)
include(cmake/package.cmake)
add_subdirectory(tests/package)
