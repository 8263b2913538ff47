# Benchmarks (not run by ctest): the Q-network against PyTorch via tools/bench/compare_torch.py.
add_executable(nn_bench nn_bench.cpp)
target_link_libraries(nn_bench PRIVATE firmware_core host_net benchmark::benchmark slowfeat_warnings)
