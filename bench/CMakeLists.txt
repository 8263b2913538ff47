# Benchmarks (not run by ctest; Google Benchmark). Each has a peer script under tools/bench/.
# The Q-network against PyTorch (tools/bench/compare_torch.py).
add_executable(nn_bench nn_bench.cpp)
target_link_libraries(nn_bench PRIVATE firmware_core host_net benchmark::benchmark slowfeat_warnings)

# Environment throughput: physics / geometry / rendering split (docs/twin.md).
add_executable(sim_bench sim_bench.cpp)
target_link_libraries(sim_bench PRIVATE host_sim benchmark::benchmark slowfeat_warnings)

# PCA / SFA / IncSFA against MDP and scikit-learn (tools/bench/compare_mdp.py).
add_executable(features_bench features_bench.cpp)
target_link_libraries(features_bench PRIVATE firmware_core host_io benchmark::benchmark slowfeat_warnings)

# The int8 policy, batch 1, per kernel path (tools/bench/compare_torch_int8.py).
add_executable(quant_bench quant_bench.cpp)
target_link_libraries(quant_bench PRIVATE firmware_core host_deploy benchmark::benchmark slowfeat_warnings)
