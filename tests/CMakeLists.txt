include(GoogleTest)

# Counting allocator for no-heap tests (see support/alloc_counter.h).
add_library(slowfeat_alloc_counter STATIC support/alloc_counter.cpp)
target_include_directories(slowfeat_alloc_counter PUBLIC support)
target_link_options(slowfeat_alloc_counter INTERFACE -Wl,--wrap=malloc,--wrap=calloc,--wrap=realloc)

# slowfeat_test(NAME SOURCES... LIBS ...): one GoogleTest executable, tests discovered at run time.
function(slowfeat_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main slowfeat_warnings)
  target_compile_definitions(${name} PRIVATE SLOWFEAT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 60)
endfunction()

slowfeat_test(core_test
  SOURCES firmware_core/selftest_host_test.cpp firmware_core/core/blob_test.cpp
          firmware_core/core/rng_test.cpp firmware_core/core/arena_test.cpp
  LIBS firmware_core firmware_selftest)
slowfeat_test(no_heap_test SOURCES firmware_core/no_heap_test.cpp LIBS firmware_core slowfeat_alloc_counter)
slowfeat_test(npy_test SOURCES host_sim/npy_test.cpp LIBS host_io)

# The command-line program: help, version and errors.
add_test(NAME app.version COMMAND slowfeat --version)
set_tests_properties(app.version PROPERTIES PASS_REGULAR_EXPRESSION "^slowfeat ${PROJECT_VERSION}")
add_test(NAME app.help COMMAND slowfeat --help)
set_tests_properties(app.help PROPERTIES PASS_REGULAR_EXPRESSION "selftest")
add_test(NAME app.unknown_command_fails COMMAND slowfeat frobnicate)
set_tests_properties(app.unknown_command_fails PROPERTIES WILL_FAIL TRUE)
add_test(NAME app.selftest COMMAND slowfeat selftest)
set_tests_properties(app.selftest PROPERTIES PASS_REGULAR_EXPRESSION "selftest: [0-9]+ checks, 0 failures")

# The Q-network and the DQN learner (docs/network.md).
slowfeat_test(nn_test
  SOURCES nn/cnn_golden_test.cpp nn/gradcheck_test.cpp
  LIBS firmware_core host_io)
target_include_directories(nn_test PRIVATE nn)
slowfeat_test(rl_test
  SOURCES rl/dqn_test.cpp
  LIBS firmware_core host_net)
target_include_directories(rl_test PRIVATE nn rl)
slowfeat_test(nn_no_heap_test
  SOURCES nn/nn_no_heap_test.cpp
  LIBS firmware_core host_net slowfeat_alloc_counter)
target_include_directories(nn_no_heap_test PRIVATE nn rl)
slowfeat_test(net_io_test
  SOURCES nn/net_io_test.cpp
  LIBS firmware_core host_net host_io)
target_include_directories(net_io_test PRIVATE nn)
# `slowfeat net forward` on the golden frames, and a bad input that must fail.
add_test(NAME app.net.forward
         COMMAND slowfeat net forward --weights ${PROJECT_SOURCE_DIR}/tests/data/cnn/compact/weights
                 --frames ${PROJECT_SOURCE_DIR}/tests/data/cnn/compact/frames.npy --out ${CMAKE_CURRENT_BINARY_DIR}/net_forward_q.npy)
set_tests_properties(app.net.forward PROPERTIES PASS_REGULAR_EXPRESSION "8 frames -> .*8 x 9 Q-values.*8 x 64 hidden")
add_test(NAME app.net.forward_rejects_float_frames
         COMMAND slowfeat net forward --weights ${PROJECT_SOURCE_DIR}/tests/data/cnn/compact/weights
                 --frames ${PROJECT_SOURCE_DIR}/tests/data/cnn/compact/q.npy --out ${CMAKE_CURRENT_BINARY_DIR}/net_forward_bad.npy)
set_tests_properties(app.net.forward_rejects_float_frames PROPERTIES WILL_FAIL TRUE)
add_test(NAME app.net.info COMMAND slowfeat net info)
set_tests_properties(app.net.info PROPERTIES PASS_REGULAR_EXPRESSION "parameters +2125865")
