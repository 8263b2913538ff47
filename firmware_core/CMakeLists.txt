# firmware_core: the same sources for host and controller. Freestanding C++17: no exceptions,
# no RTTI, no heap after init (enforced on the controller by the heap trap in the board
# startup and on the host by tests/firmware_core/no_heap_test.cpp).
add_library(firmware_core STATIC
  src/core/arena.cpp
  src/core/blob.cpp
  src/core/crc32.cpp
  src/core/fpu.cpp
  src/core/rng.cpp
  src/core/status.cpp
  src/features/batch.cpp
  src/features/incsfa.cpp
  src/features/jacobi.cpp
  src/features/moments.cpp
  src/features/projection.cpp
)
target_include_directories(firmware_core PUBLIC include)
target_compile_options(firmware_core PRIVATE -fno-exceptions -fno-rtti -fstack-usage)
target_link_libraries(firmware_core PRIVATE slowfeat_warnings)
if(CMAKE_CROSSCOMPILING)
  target_include_directories(firmware_core SYSTEM PUBLIC ${SLOWFEAT_EIGEN_INCLUDE})
else()
  target_link_libraries(firmware_core PUBLIC Eigen3::Eigen)
endif()

# The self-test suites: run on the board (targets/) and on the host (tests/).
add_library(firmware_selftest STATIC
  selftest/check.cpp
  selftest/core_checks.cpp
  selftest/features_checks.cpp
)
target_include_directories(firmware_selftest PUBLIC selftest)
target_compile_options(firmware_selftest PRIVATE -fno-exceptions -fno-rtti -fstack-usage)
target_link_libraries(firmware_selftest PUBLIC firmware_core PRIVATE slowfeat_warnings)

if(CMAKE_CROSSCOMPILING)
  add_subdirectory(targets/mps2_an500)
endif()
