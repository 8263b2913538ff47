# A Cortex-M4 consumer (single-precision FPU, hard float): slowfeat built for the Cortex-M7
# uses double-precision instructions this part lacks, so the package must refuse it.
include(${CMAKE_CURRENT_LIST_DIR}/../../../toolchain/arm-none-eabi-cortex-m7.cmake)
set(SLOWFEAT_MCU_FLAGS "-mcpu=cortex-m4 -mfpu=fpv4-sp-d16 -mfloat-abi=hard -mthumb")
set(CMAKE_CXX_FLAGS_INIT "${SLOWFEAT_MCU_FLAGS} -fno-exceptions -fno-rtti")
set(CMAKE_C_FLAGS_INIT "${SLOWFEAT_MCU_FLAGS}")
