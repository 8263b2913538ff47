// Benchmarks of the feature module (not tests; not run by ctest). tools/bench/compare_mdp.py
// runs this binary next to MDP and scikit-learn on the same data file.
//
//   features_bench [--features_x=X.npy --features_lengths=L.npy] [--features_k=100] [benchmark flags]
// Without a file it synthesises 20 trajectories x 1000 steps x 512 post-ReLU-like channels.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "slowfeat/core/fpu.h"
#include "slowfeat/core/rng.h"
#include "slowfeat/features/batch.h"
#include "slowfeat/features/incsfa.h"
#include "slowfeat/features/moments.h"
#include "slowfeat/features/projection.h"
#include "slowfeat/host/npy.h"

namespace {

using namespace sf;
using namespace sf::features;

struct Data {
  std::vector<float> x;
  std::vector<size_t> lengths;
  size_t rows = 0;
  uint32_t dim = 0;
};

Data g_data;
uint32_t g_k = 100;

Data synthesise() {
  Data d;
  d.dim = 512;
  const size_t traj = 20, len = 1000, latent = 64;
  Pcg32 rng(42u);
  std::vector<float> mix(latent * d.dim);
  for (float& v : mix) v = rng.normal() / 8.0f;
  std::vector<float> s(latent), rate(latent);
  for (size_t j = 0; j < latent; ++j) rate[j] = 0.002f * std::pow(1.08f, static_cast<float>(j));
  for (size_t e = 0; e < traj; ++e) {
    for (float& v : s) v = rng.normal();
    for (size_t t = 0; t < len; ++t) {
      for (size_t j = 0; j < latent; ++j)  // AR(1) latents with different time constants
        s[j] = (1 - rate[j]) * s[j] + std::sqrt(2 * rate[j]) * rng.normal();
      for (uint32_t c = 0; c < d.dim; ++c) {
        float v = 0.05f * rng.normal() + 0.1f;
        for (size_t j = 0; j < latent; ++j) v += s[j] * mix[j * d.dim + c];
        d.x.push_back(v > 0 ? v : 0);
      }
    }
    d.lengths.push_back(len);
  }
  d.rows = traj * len;
  return d;
}

Data load(const std::string& xp, const std::string& lp) {
  Data d;
  const host::NpyArray x = host::read_npy(xp);
  const host::NpyArray l = host::read_npy(lp);
  d.rows = x.shape.at(0);
  d.dim = static_cast<uint32_t>(x.shape.at(1));
  const std::vector<double> xv = x.to_double(xp);
  d.x.assign(xv.begin(), xv.end());
  for (double v : l.to_double(lp)) d.lengths.push_back(static_cast<size_t>(v));
  return d;
}

void accumulate(MomentsAccumulator& m) {
  size_t start = 0;
  for (size_t len : g_data.lengths) {
    (void)m.add_block(g_data.x.data() + start * g_data.dim, len, g_data.dim);
    m.end_trajectory();
    start += len;
  }
}

struct Owned {
  std::vector<uint8_t> memory;
  Projection proj;
  Owned(uint32_t d, uint32_t k) : memory(Projection::arena_bytes(d, k)) {
    Arena a(memory.data(), memory.size());
    proj = Projection::allocate(a, d, k).value();
  }
};

// MDP's SFANode train + stop_training + execute, and sklearn's fit + transform, all in one.
void BM_SfaExact(benchmark::State& state) {
  std::vector<double> storage(MomentsAccumulator::storage_doubles(g_data.dim));
  std::vector<float> y(g_data.rows * g_k);
  Owned o(g_data.dim, g_k);
  for (auto _ : state) {
    MomentsAccumulator m;
    (void)m.init(Span<double>(storage.data(), storage.size()), g_data.dim);
    accumulate(m);
    FitOptions opt;
    opt.k = g_k;
    if (!fit_sfa(m, opt, o.proj, nullptr).is_ok()) state.SkipWithError("fit_sfa failed");
    project_rows_gemm(o.proj, g_data.x.data(), g_data.rows, y.data());
    benchmark::DoNotOptimize(y.data());
  }
}

void BM_PcaExact(benchmark::State& state) {
  std::vector<double> storage(MomentsAccumulator::storage_doubles(g_data.dim));
  std::vector<float> y(g_data.rows * g_k);
  Owned o(g_data.dim, g_k);
  for (auto _ : state) {
    MomentsAccumulator m;
    (void)m.init(Span<double>(storage.data(), storage.size()), g_data.dim, /*derivatives=*/false);
    accumulate(m);
    FitOptions opt;
    opt.k = g_k;
    if (!fit_pca(m, opt, o.proj, nullptr).is_ok()) state.SkipWithError("fit_pca failed");
    project_rows_gemm(o.proj, g_data.x.data(), g_data.rows, y.data());
    benchmark::DoNotOptimize(y.data());
  }
}

// Parts of BM_SfaExact.
void BM_MomentsAccumulate(benchmark::State& state) {
  std::vector<double> storage(MomentsAccumulator::storage_doubles(g_data.dim));
  for (auto _ : state) {
    MomentsAccumulator m;
    (void)m.init(Span<double>(storage.data(), storage.size()), g_data.dim);
    accumulate(m);
    benchmark::DoNotOptimize(m.mean());
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * g_data.rows));
}

void BM_SfaSolve(benchmark::State& state) {
  std::vector<double> storage(MomentsAccumulator::storage_doubles(g_data.dim));
  MomentsAccumulator m;
  (void)m.init(Span<double>(storage.data(), storage.size()), g_data.dim);
  accumulate(m);
  Owned o(g_data.dim, g_k);
  FitOptions opt;
  opt.k = g_k;
  for (auto _ : state) {
    if (!fit_sfa(m, opt, o.proj, nullptr).is_ok()) state.SkipWithError("fit_sfa failed");
    benchmark::DoNotOptimize(o.proj.matrix.data());
  }
}

void BM_ProjectRows(benchmark::State& state) {
  Owned o(g_data.dim, g_k);
  Pcg32 rng(3u);
  for (float& v : o.proj.matrix) v = rng.normal();
  for (float& v : o.proj.mean) v = rng.normal();
  std::vector<float> y(g_data.rows * g_k);
  for (auto _ : state) {
    project_rows_gemm(o.proj, g_data.x.data(), g_data.rows, y.data());
    benchmark::DoNotOptimize(y.data());
  }
}

// One IncSFA update per sample, D = 512, k = 100; arg = whitening dim (0 = default 2k).
void BM_IncSfaUpdate(benchmark::State& state) {
  IncSfaParams p;
  p.input_dim = g_data.dim;
  p.output_dim = g_k;
  p.whitening_dim = static_cast<uint32_t>(state.range(0));
  std::vector<uint8_t> memory(IncSfa::arena_bytes(p));
  Arena arena(memory.data(), memory.size());
  Pcg32 rng(1u);
  IncSfa inc;
  if (!inc.init(p, arena, rng).is_ok()) state.SkipWithError("init failed");
  // Warm up past the transient so the timed updates see converged-scale numbers.
  for (size_t t = 0; t < 2000; ++t) (void)inc.update(g_data.x.data() + (t % g_data.rows) * g_data.dim);
  size_t t = 0;
  for (auto _ : state) {
    (void)inc.update(g_data.x.data() + t * g_data.dim);
    if (++t == g_data.rows) t = 0;
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["state_bytes"] = static_cast<double>(IncSfa::arena_bytes(p));
  state.counters["whitening_dim"] = inc.params().whitening_dim;
}

void BM_ApplyF32(benchmark::State& state) {
  Owned o(g_data.dim, g_k);
  Pcg32 rng(3u);
  for (float& v : o.proj.matrix) v = rng.normal();
  std::vector<float> y(g_k);
  size_t t = 0;
  for (auto _ : state) {
    o.proj.apply(g_data.x.data() + t * g_data.dim, y.data());
    benchmark::DoNotOptimize(y.data());
    if (++t == g_data.rows) t = 0;
  }
  state.SetItemsProcessed(state.iterations());
}

void BM_ApplyQ15(benchmark::State& state) {
  Owned o(g_data.dim, g_k);
  Pcg32 rng(3u);
  for (float& v : o.proj.matrix) v = rng.normal();
  std::vector<uint8_t> memory(QuantizedProjection::arena_bytes(g_data.dim, g_k));
  Arena arena(memory.data(), memory.size());
  QuantizedProjection q;
  (void)q.init(o.proj, arena);
  std::vector<float> y(g_k);
  size_t t = 0;
  for (auto _ : state) {
    q.apply(g_data.x.data() + t * g_data.dim, y.data());
    benchmark::DoNotOptimize(y.data());
    if (++t == g_data.rows) t = 0;
  }
  state.SetItemsProcessed(state.iterations());
}

}  // namespace

BENCHMARK(BM_SfaExact)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();
BENCHMARK(BM_PcaExact)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_MomentsAccumulate)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_ProjectRows)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_SfaSolve)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_IncSfaUpdate)->Arg(0)->Arg(100)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_ApplyF32)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_ApplyQ15)->Unit(benchmark::kMicrosecond);

int main(int argc, char** argv) {
  sf::enable_flush_to_zero();
  std::string xp, lp;
  std::vector<char*> rest;
  for (int i = 0; i < argc; ++i) {
    const std::string a = argv[i];
    if (a.rfind("--features_x=", 0) == 0) xp = a.substr(13);
    else if (a.rfind("--features_lengths=", 0) == 0) lp = a.substr(19);
    else if (a.rfind("--features_k=", 0) == 0) g_k = static_cast<uint32_t>(std::stoul(a.substr(13)));
    else rest.push_back(argv[i]);
  }
  g_data = xp.empty() ? synthesise() : load(xp, lp);
  std::fprintf(stderr, "features_bench: T=%zu D=%u k=%u (%s)\n", g_data.rows, g_data.dim, g_k,
               xp.empty() ? "synthetic" : xp.c_str());
  int n = static_cast<int>(rest.size());
  benchmark::Initialize(&n, rest.data());
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
