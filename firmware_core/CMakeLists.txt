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
  src/nn/cnn.cpp
  src/nn/cnn_bf16.cpp
  src/nn/gemm.cpp
  src/nn/layers.cpp
  src/nn/layers_bf16.cpp
  src/nn/bf16.cpp
  src/nn/gemm_bf16.cpp
  src/nn/linear_adam.cpp
  src/nn/optim.cpp
  src/nn/optim_bf16.cpp
  src/nn/precision.cpp
  src/quant/kernels.cpp
  src/quant/kernels_arm_dsp.cpp
  src/quant/kernels_avx2.cpp
  src/quant/kernels_avx512.cpp
  src/quant/model.cpp
  src/quant/policy_runner.cpp
  src/quant/quantize.cpp
  src/quant/requant.cpp
  src/rl/dqn.cpp
  src/rl/feature_dqn.cpp
  src/rl/hil_wire.cpp
  src/rl/replay.cpp
  src/rl/slow_feature_learner.cpp
)
if(CMAKE_CROSSCOMPILING)
  # The DSP path's inner loops (Thumb-2 assembly; see the file's header).
  enable_language(ASM)
  target_sources(firmware_core PRIVATE src/quant/kernels_arm_dsp_loops.S)
endif()
target_include_directories(firmware_core PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                           $<INSTALL_INTERFACE:include>)
target_compile_options(firmware_core PRIVATE -fno-exceptions -fno-rtti -fstack-usage)
target_link_libraries(firmware_core PRIVATE $<BUILD_INTERFACE:slowfeat_warnings>)
target_link_libraries(firmware_core PUBLIC Eigen3::Eigen)

# The nn kernels decide the host's training speed: without AVX2/AVX-512 + FMA, Eigen's GEMM
# runs at a quarter of the core's FP32 peak. They are compiled for SLOWFEAT_NN_ARCH (default
# the build machine) while the rest of the host build stays baseline x86-64; src/nn renames
# Eigen's namespace so the two instruction sets never share a template instantiation. The
# controller build ignores this. (GCC 12 reports false maybe-uninitialized warnings inside its
# own avx512fintrin.h, hence -Wno-(maybe-)uninitialized for these files; -fno-math-errno lets the
# Adam loop vectorise its square roots: nothing in slowfeat reads errno.) Set SLOWFEAT_NN_ARCH to "" for a portable host binary.
if(NOT CMAKE_CROSSCOMPILING)
  # -Wno-maybe-uninitialized is GCC's only (clang, e.g. the host-fuzz preset, rejects it).
  set(slowfeat_avx_warnings "$<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>;-Wno-uninitialized")
  set(SLOWFEAT_NN_ARCH "native" CACHE STRING "-march= value for firmware_core/src/nn on the host (empty: none)")
  # The bf16 kernels (bf16.cpp, gemm_bf16.cpp, layers_bf16.cpp, optim_bf16.cpp) get AVX512-BF16 from a target pragma whatever the
  # -march, so that a portable binary still offers bf16 on hosts that have it (checked at run
  # time); GCC's AVX-512 headers need the warning flags there in any case.
  set(slowfeat_nn_sources src/nn/cnn.cpp src/nn/cnn_bf16.cpp src/nn/gemm.cpp src/nn/layers.cpp src/nn/layers_bf16.cpp
                          src/nn/bf16.cpp src/nn/gemm_bf16.cpp src/nn/linear_adam.cpp src/nn/optim.cpp src/nn/optim_bf16.cpp)
  set_source_files_properties(src/nn/layers_bf16.cpp src/nn/bf16.cpp src/nn/gemm_bf16.cpp src/nn/optim_bf16.cpp
                              PROPERTIES COMPILE_OPTIONS "${slowfeat_avx_warnings}")
  if(SLOWFEAT_NN_ARCH)
    set_source_files_properties(${slowfeat_nn_sources}
                                PROPERTIES COMPILE_OPTIONS "-march=${SLOWFEAT_NN_ARCH};-fno-math-errno;${slowfeat_avx_warnings}")
    # The feature solvers' covariance accumulation (rank-k updates) and eigen-solves gain 2-3x
    # the same way (docs/features.md). Their Eigen gets its own namespace name through a macro.
    set_source_files_properties(src/features/batch.cpp src/features/incsfa.cpp src/features/moments.cpp
                                src/features/projection.cpp
                                PROPERTIES COMPILE_OPTIONS "-march=${SLOWFEAT_NN_ARCH};-fno-math-errno;${slowfeat_avx_warnings}"
                                           COMPILE_DEFINITIONS "Eigen=sf_features_Eigen")
    # The int8 host fast paths (AVX-512 VNNI, AVX2) are compiled for the same instruction set;
    # the portable int8 path stays baseline so that it is what any host build runs.
    set_source_files_properties(src/quant/kernels_avx512.cpp src/quant/kernels_avx2.cpp PROPERTIES COMPILE_OPTIONS
                                "-march=${SLOWFEAT_NN_ARCH};${slowfeat_avx_warnings}")
  endif()
endif()

# The on-device learner computes the same bits on the host and on the controller (the
# hardware-in-the-loop run checks it, docs/controller.md): its sources are fixed-order loops, and
# no build may contract a * b + c into a fused multiply-add (GCC does by default where the ISA
# has one: the M7's FPv5, the host's -march=native). Also the generator (normal() feeds IncSFA).
set_property(SOURCE src/core/rng.cpp src/features/incsfa.cpp src/rl/feature_dqn.cpp src/rl/slow_feature_learner.cpp
             APPEND PROPERTY COMPILE_OPTIONS -ffp-contract=off)

# The self-test suites: run on the board (targets/) and on the host (tests/).
add_library(firmware_selftest STATIC
  selftest/check.cpp
  selftest/core_checks.cpp
  selftest/features_checks.cpp
  selftest/nn_checks.cpp
  selftest/quant_checks.cpp
)
target_include_directories(firmware_selftest PUBLIC selftest)
target_compile_options(firmware_selftest PRIVATE -fno-exceptions -fno-rtti -fstack-usage)
target_link_libraries(firmware_selftest PUBLIC firmware_core PRIVATE slowfeat_warnings)

if(CMAKE_CROSSCOMPILING)
  # The heap trap (slowfeat/core/heap_trap.h): objects plus the link options that route every
  # allocator entry point to them. Board images link it; firmware projects opt in.
  add_library(firmware_heap_trap OBJECT targets/heap_trap.cpp)
  target_include_directories(firmware_heap_trap PRIVATE include)
  target_link_libraries(firmware_heap_trap PRIVATE $<BUILD_INTERFACE:slowfeat_warnings>)
  target_link_options(firmware_heap_trap INTERFACE "LINKER:--wrap=malloc,--wrap=calloc,--wrap=realloc,--wrap=_malloc_r")
  set_target_properties(firmware_heap_trap PROPERTIES EXPORT_NAME heap_trap)
  add_subdirectory(targets/mps2_an500)
endif()
