# A complete firmware application for the emulated Cortex-M7 board (QEMU mps2-an500) that
# knows slowfeat only as an installed package: the int8 policy that `slowfeat export` wrote
# (policy_model.h / policy_model.cpp: const arrays in flash) runs on one camera frame and
# prints its Q-values and greedy action over semihosting. README.md walks through it.
#
#   cmake -S examples/firmware -B build/example -DCMAKE_TOOLCHAIN_FILE=.../toolchain/arm-none-eabi-cortex-m7.cmake \
#         -DCMAKE_FIND_ROOT_PATH=PREFIX -DSLOWFEAT_POLICY_DIR=DIR_OF_SLOWFEAT_EXPORT
cmake_minimum_required(VERSION 3.22)
project(slowfeat_example_firmware LANGUAGES CXX)

find_package(slowfeat 0.1 CONFIG REQUIRED)

set(SLOWFEAT_POLICY_DIR "" CACHE PATH "the --out directory of `slowfeat export ... --quantize int8`")
if(NOT EXISTS "${SLOWFEAT_POLICY_DIR}/policy_model.cpp" OR NOT EXISTS "${SLOWFEAT_POLICY_DIR}/policy_model.h")
  message(FATAL_ERROR "SLOWFEAT_POLICY_DIR='${SLOWFEAT_POLICY_DIR}' holds no policy_model.cpp / policy_model.h: "
                      "run `slowfeat export RUN_DIR --quantize int8 --out DIR` and pass -DSLOWFEAT_POLICY_DIR=DIR")
endif()

add_executable(run_policy main.cpp ${SLOWFEAT_POLICY_DIR}/policy_model.cpp)
set_target_properties(run_policy PROPERTIES SUFFIX ".elf")
target_include_directories(run_policy PRIVATE ${SLOWFEAT_POLICY_DIR})
# firmware_core (the runner), the board (startup, semihosting, linker script) and the heap
# trap: an image that allocates stops with exit status 99 instead of running on.
target_link_libraries(run_policy PRIVATE slowfeat::firmware_core slowfeat::board_mps2_an500 slowfeat::heap_trap)
