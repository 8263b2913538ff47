// Google Benchmark of the int8 policy on the host (paper configuration, batch 1): one frame in,
// Q-values out, through the planned arena, on each kernel path compiled in (avx512-vnni,
// avx2, portable), plus the per-layer cost of the fast path. Weights from `net init` seed 1,
// quantised with calibration on 256 recorded frames of the twin (the kernels' speed does not
// depend on the values). tools/bench/compare_torch_int8.py runs this next to the float path
// (nn_bench BM_Forward/1) and PyTorch's quantised engines. Counter: GOP/s (2 ops per MAC).
#include <benchmark/benchmark.h>

#include <chrono>
#include <vector>

#include "slowfeat/core/rng.h"
#include "slowfeat/deploy/frame_recorder.h"
#include "slowfeat/deploy/quant_policy.h"
#include "slowfeat/nn/cnn.h"
#include "slowfeat/quant/policy_runner.h"

namespace {

using sf::quant::KernelPath;

struct Fixture {
  sf::deploy::QuantPolicyHost q;
  sf::deploy::Frames frames;
};

const Fixture& fixture() {
  static const Fixture f = [] {
    sf::deploy::FloatPolicyHost p;
    p.net.shape = sf::nn::kPaperCnn;
    p.net.params.assign(p.net.shape.param_floats(), 0.0f);
    sf::Pcg32 rng(1);
    sf::nn::cnn_init_params(p.net.shape, p.net.params.data(), rng);
    sf::deploy::RecordOptions o;
    o.frames_per_task = 128;
    Fixture x{sf::deploy::QuantPolicyHost(), sf::deploy::record_frames(o).frames};
    x.q = sf::deploy::QuantPolicyHost::quantize(p, sf::deploy::calibrate(p, x.frames, {}));
    return x;
  }();
  return f;
}

void BM_Int8Forward(benchmark::State& state) {
  const KernelPath path = static_cast<KernelPath>(state.range(0));
  if (!sf::quant::kernel_path_available(path)) {
    state.SkipWithError("kernel path not compiled in");
    return;
  }
  const Fixture& f = fixture();
  sf::quant::PolicyRunner r;
  std::vector<uint64_t> mem(sf::quant::PolicyRunner::arena_bytes(f.q.policy(), path) / 8 + 1);
  if (!r.init(f.q.policy(), sf::Span<uint8_t>(reinterpret_cast<uint8_t*>(mem.data()), mem.size() * 8), path).is_ok())
    state.SkipWithError("init");
  size_t i = 0;
  for (auto _ : state) {
    (void)r.run(f.frames.frame(i++ % f.frames.count));
    benchmark::DoNotOptimize(r.greedy_action());
  }
  state.SetLabel(sf::quant::kernel_path_name(path));
  state.counters["GOPs"] = benchmark::Counter(2.0 * static_cast<double>(f.q.policy().macs()) * 1e-9,
                                              benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_Int8Forward)
    ->Arg(static_cast<int>(KernelPath::kAvx512Vnni))
    ->Arg(static_cast<int>(KernelPath::kAvx2))
    ->Arg(static_cast<int>(KernelPath::kPortable))
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// Time per layer of the fast path (the step hook marks layer ends).
void BM_Int8Layers(benchmark::State& state) {
  const Fixture& f = fixture();
  sf::quant::PolicyRunner r;
  const KernelPath path = sf::quant::best_kernel_path();
  std::vector<uint64_t> mem(sf::quant::PolicyRunner::arena_bytes(f.q.policy(), path) / 8 + 1);
  if (!r.init(f.q.policy(), sf::Span<uint8_t>(reinterpret_cast<uint8_t*>(mem.data()), mem.size() * 8), path).is_ok())
    state.SkipWithError("init");
  struct Clock {
    benchmark::State* s;
    std::chrono::steady_clock::time_point last;
    double ns[8] = {};
    int i = 0;
  } clock{&state, {}, {}, 0};
  r.set_step_hook(
      [](void* c, const char*) {
        Clock& k = *static_cast<Clock*>(c);
        const auto now = std::chrono::steady_clock::now();
        k.ns[k.i++ % 8] += std::chrono::duration<double, std::nano>(now - k.last).count();
        k.last = now;
      },
      &clock);
  size_t n = 0;
  for (auto _ : state) {
    clock.i = 0;
    clock.last = std::chrono::steady_clock::now();
    (void)r.run(f.frames.frame(n++ % f.frames.count));
  }
  const char* names[5] = {"conv1_us", "conv2_us", "conv3_us", "fc1_us", "head_us"};
  for (int l = 0; l < 5; ++l) state.counters[names[l]] = clock.ns[l] / static_cast<double>(n) * 1e-3;
}
BENCHMARK(BM_Int8Layers)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
