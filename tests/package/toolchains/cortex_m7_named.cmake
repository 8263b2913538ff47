# A Cortex-M7 toolchain of someone else's, which names its processor "cortex-m7" (ours says
# "arm"): the same instructions, so the package must accept it.
include(${CMAKE_CURRENT_LIST_DIR}/../../../toolchain/arm-none-eabi-cortex-m7.cmake)
set(CMAKE_SYSTEM_PROCESSOR cortex-m7)
