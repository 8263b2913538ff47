// Google Benchmark of the Q-network (paper configuration): batch-1 forward (acting latency),
// batch-32 forward, and one batch-32 DQN train step (sampling, target forward, online
// forward + backward, clipping, Adam) with 1 and 2 tasks. tools/bench/compare_torch.py runs
// this next to PyTorch and prints ratios. Counters: GFLOP/s of the multiply-adds (2 FLOP per
// MAC; memory-bound parts such as Adam count nothing).
#include <benchmark/benchmark.h>

#include <memory>
#include <vector>

#include "slowfeat/core/fpu.h"
#include "slowfeat/host/thread_pool.h"
#include "slowfeat/nn/cnn.h"
#include "slowfeat/rl/dqn.h"

namespace {

using sf::nn::CnnShape;
constexpr CnnShape kShape = sf::nn::kPaperCnn;

// FLOPs of one forward of n frames, and of the backward (weights + inputs, no input grad of conv1).
double forward_flops(const CnnShape& s, uint32_t n) { return 2.0 * static_cast<double>(s.macs_per_frame()) * n; }
double backward_flops(const CnnShape& s, uint32_t n) {
  const double conv1 = static_cast<double>(s.size_after(0)) * s.size_after(0) * s.conv1 * s.in_channels * 9;
  return 2.0 * (2.0 * static_cast<double>(s.macs_per_frame()) - conv1) * n;
}

std::vector<uint8_t> random_frames(uint32_t n, uint64_t seed) {
  std::vector<uint8_t> f(static_cast<size_t>(n) * kShape.frame_bytes());
  sf::Pcg32 rng(seed);
  for (uint8_t& b : f) b = static_cast<uint8_t>(rng.next_u32() >> 24);
  return f;
}

void BM_Forward(benchmark::State& state) {
  sf::enable_flush_to_zero();
  const uint32_t n = static_cast<uint32_t>(state.range(0));
  std::vector<uint8_t> mem(sf::nn::CnnWorkspace::arena_bytes(kShape, n, false) + 64);
  sf::Arena arena(mem.data(), mem.size());
  sf::nn::CnnWorkspace ws;
  if (!ws.init(kShape, n, false, arena).is_ok()) state.SkipWithError("arena");
  std::vector<float> params(kShape.param_floats());
  sf::Pcg32 rng(1);
  sf::nn::cnn_init_params(kShape, params.data(), rng);
  const std::vector<uint8_t> frames = random_frames(n, 2);
  std::vector<const uint8_t*> ptrs(n);
  for (uint32_t i = 0; i < n; ++i) ptrs[i] = frames.data() + static_cast<size_t>(i) * kShape.frame_bytes();
  for (auto _ : state) {
    sf::nn::cnn_load_frames(kShape, ptrs.data(), n, ws.x0);
    sf::nn::cnn_forward(kShape, params.data(), n, nullptr, ws);
    benchmark::DoNotOptimize(ws.q[0]);
  }
  state.counters["GFLOPs"] =
      benchmark::Counter(forward_flops(kShape, n) * 1e-9, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_Forward)->Arg(1)->Arg(32)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_TrainStep(benchmark::State& state) {
  sf::enable_flush_to_zero();
  const uint32_t tasks = static_cast<uint32_t>(state.range(0));
  sf::rl::DqnConfig c;
  c.replay_capacity = 512;
  c.tasks = tasks;
  c.learning_starts = 1u << 30;  // observe() only fills the buffer; the loop calls train_step()
  c.epsilon_decay_steps = 1000;
  sf::host::ThreadPool pool(tasks);
  std::vector<uint8_t> mem(sf::rl::DqnAgent::arena_bytes(kShape, c) + 64);
  sf::Arena arena(mem.data(), mem.size());
  sf::rl::DqnAgent agent;
  sf::Pcg32 init(1), rng(2);
  if (!agent.init(kShape, c, arena, init, rng, &pool).is_ok()) state.SkipWithError("agent init");
  const std::vector<uint8_t> frames = random_frames(64, 3);
  agent.begin_episode(frames.data(), nullptr);
  for (uint32_t i = 1; i < 400; ++i)
    agent.observe(i % 9, 0.1f * static_cast<float>(i % 3), frames.data() + (i % 64) * kShape.frame_bytes(), nullptr,
                  i % 50 == 0);
  for (auto _ : state) benchmark::DoNotOptimize(agent.train_step());
  const double flops = 2 * forward_flops(kShape, c.batch) + backward_flops(kShape, c.batch);
  state.counters["GFLOPs"] = benchmark::Counter(flops * 1e-9, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_TrainStep)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
