// Google Benchmark of the Q-network (paper configuration): batch-1 forward (acting latency),
// batch-32 forward, and one batch-32 DQN train step (sampling, target forward, online
// forward + backward, clipping, Adam) with 1 and 2 tasks, in fp32 and bf16 precision. tools/bench/compare_torch.py runs
// this next to PyTorch and prints ratios. Counters: GFLOP/s of the multiply-adds (2 FLOP per
// MAC; memory-bound parts such as Adam count nothing).
#include <benchmark/benchmark.h>

#include <memory>
#include <vector>

#include "slowfeat/core/fpu.h"
#include "slowfeat/host/thread_pool.h"
#include "slowfeat/nn/cnn.h"
#include "slowfeat/nn/linear_adam.h"
#include "slowfeat/nn/optim.h"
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

void train_step(benchmark::State& state, sf::nn::Precision precision) {
  sf::enable_flush_to_zero();
  const uint32_t tasks = static_cast<uint32_t>(state.range(0));
  sf::rl::DqnConfig c;
  c.replay_capacity = 512;
  c.tasks = tasks;
  c.precision = precision;
  c.learning_starts = 1u << 30;  // observe() only fills the buffer; the loop calls train_step()
  c.epsilon_decay_steps = 1000;
  sf::host::ThreadPool pool(tasks);
  std::vector<uint8_t> mem(sf::rl::DqnAgent::arena_bytes(kShape, c) + 64);
  sf::Arena arena(mem.data(), mem.size());
  sf::rl::DqnAgent agent;
  sf::Pcg32 init(1), rng(2);
  const sf::Status st = agent.init(kShape, c, arena, init, rng, &pool);
  if (!st.is_ok()) {
    state.SkipWithError(st.message());
    return;
  }
  const std::vector<uint8_t> frames = random_frames(64, 3);
  agent.begin_episode(frames.data(), nullptr);
  for (uint32_t i = 1; i < 400; ++i)
    agent.observe(i % 9, 0.1f * static_cast<float>(i % 3), frames.data() + (i % 64) * kShape.frame_bytes(), nullptr,
                  i % 50 == 0);
  for (auto _ : state) benchmark::DoNotOptimize(agent.train_step());
  const double flops = 2 * forward_flops(kShape, c.batch) + backward_flops(kShape, c.batch);
  state.counters["GFLOPs"] = benchmark::Counter(flops * 1e-9, benchmark::Counter::kIsIterationInvariantRate);
}
void BM_TrainStep(benchmark::State& state) { train_step(state, sf::nn::Precision::kF32); }
BENCHMARK(BM_TrainStep)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
// The same step with DqnConfig::precision = bf16 (skipped with the reason on hosts without
// AVX512-BF16).
void BM_TrainStepBf16(benchmark::State& state) { train_step(state, sf::nn::Precision::kBf16); }
BENCHMARK(BM_TrainStepBf16)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

// The train step's parts, one at a time, on the paper network at batch 32 after a forward
// and backward (docs/network.md's profile): 0-2 conv layer l forward, 3-5 conv layer l-3
// backward, 6 fc1 forward, 7 fc1 backward, 8 Adam over the whole block, 9 the DQN's fc1
// Adam with the weight gradient formed inside it (linear_adam.h), 10 that gradient's norm
// from the Gram matrices.
void BM_Part(benchmark::State& state) {
  sf::enable_flush_to_zero();
  const int part = static_cast<int>(state.range(0));
  const uint32_t n = 32;
  std::vector<uint8_t> mem(sf::nn::CnnWorkspace::arena_bytes(kShape, n, true) + 64);
  sf::Arena arena(mem.data(), mem.size());
  sf::nn::CnnWorkspace ws;
  if (!ws.init(kShape, n, true, arena).is_ok()) state.SkipWithError("arena");
  const size_t pf = kShape.param_floats();
  std::vector<float> params(pf), grads(pf, 0.0f), m(pf, 0.0f), v(pf, 0.0f);
  sf::Pcg32 rng(1);
  sf::nn::cnn_init_params(kShape, params.data(), rng);
  const std::vector<uint8_t> frames = random_frames(n, 2);
  std::vector<const uint8_t*> ptrs(n);
  for (uint32_t i = 0; i < n; ++i) ptrs[i] = frames.data() + static_cast<size_t>(i) * kShape.frame_bytes();
  sf::nn::cnn_load_frames(kShape, ptrs.data(), n, ws.x0);
  sf::nn::cnn_forward(kShape, params.data(), n, nullptr, ws);
  for (size_t i = 0; i < static_cast<size_t>(n) * kShape.actions; ++i) ws.dq[i] = 0.01f * ws.q[i];
  sf::nn::cnn_backward(kShape, params.data(), n, ws, grads.data());
  using sf::nn::cnn_tensor;
  double flops = 0.0;
  const float* p = params.data();
  float* g = grads.data();
  for (auto _ : state) {
    if (part < 3) {
      const sf::nn::Conv2dDims d = sf::nn::conv_dims(kShape, part, n);
      sf::nn::conv2d_f32_forward(d, part == 0 ? ws.x0 : ws.act[part - 1], cnn_tensor(kShape, p, 2 * part),
                                 cnn_tensor(kShape, p, 2 * part + 1), ws.col[part], ws.block, ws.act[part], ws.gemm, true);
      flops = 2.0 * d.col_floats() * d.out_c;
    } else if (part < 6) {
      const int l = part - 3;
      const sf::nn::Conv2dDims d = sf::nn::conv_dims(kShape, l, n);
      sf::nn::conv2d_f32_backward(d, l == 0 ? ws.x0 : ws.act[l - 1], ws.col[l], cnn_tensor(kShape, p, 2 * l),
                                  ws.dact[l], cnn_tensor(kShape, g, 2 * l), cnn_tensor(kShape, g, 2 * l + 1), ws.block,
                                  l > 0 ? ws.dact[l - 1] : nullptr, ws.gemm, true);
      flops = 2.0 * d.col_floats() * d.out_c * (l > 0 ? 2 : 1);
    } else if (part == 6) {
      sf::nn::linear_f32_forward(sf::nn::LinearDims{n, kShape.flat(), kShape.hidden, 0, kShape.head_in()}, ws.flat,
                                 cnn_tensor(kShape, p, 6), cnn_tensor(kShape, p, 7), ws.z, ws.gemm);
      flops = 2.0 * n * kShape.flat() * kShape.hidden;
    } else if (part == 7) {
      sf::nn::linear_f32_backward(sf::nn::LinearDims{n, kShape.flat(), kShape.hidden, 0, kShape.head_in()}, ws.flat,
                                  cnn_tensor(kShape, p, 6), ws.dz, cnn_tensor(kShape, g, 6), cnn_tensor(kShape, g, 7),
                                  ws.dflat, ws.gemm, true);
      flops = 4.0 * n * kShape.flat() * kShape.hidden;
    } else if (part == 8) {
      sf::nn::adam_f32_step(sf::nn::AdamConfig{}, 1, 0.5f, params.data(), grads.data(), m.data(), v.data(), pf);
    } else {
      sf::nn::LinearGradFactors f;
      f.in = kShape.flat(), f.out = kShape.hidden, f.ldy = kShape.head_in(), f.parts = 1;
      f.x[0] = ws.flat, f.dy[0] = ws.dz, f.n[0] = n;
      const size_t w0 = kShape.tensor_offset(6);
      if (part == 9) {
        sf::nn::linear_adam_f32(sf::nn::AdamCoefficients::at(sf::nn::AdamConfig{}, 1), 0.5f, f, params.data() + w0,
                                m.data() + w0, v.data() + w0, 0, kShape.hidden);
        flops = 2.0 * n * kShape.flat() * kShape.hidden;
      } else {
        benchmark::DoNotOptimize(sf::nn::linear_weight_grad_sq(f));
      }
    }
    benchmark::ClobberMemory();
  }
  state.counters["GFLOPs"] = benchmark::Counter(flops * 1e-9, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_Part)->DenseRange(0, 10)->Unit(benchmark::kMicrosecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
