// IncSFA: convergence to the batch SFA subspace on stationary data, tracking of a switch in
// the input statistics, trajectory boundaries, memory and bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

#include "slowfeat/features/batch.h"
#include "slowfeat/features/incsfa.h"
#include "test_util.h"

namespace sf {
namespace features {
namespace {

using Owned = test::OwnedProjection;
Owned projection_storage(uint32_t d, uint32_t k) { return test::owned_projection(d, k); }

Owned batch_sfa(const std::vector<float>& x, size_t rows, uint32_t d, uint32_t k) {
  std::vector<double> storage(MomentsAccumulator::storage_doubles(d));
  MomentsAccumulator m;
  EXPECT_TRUE(m.init(Span<double>(storage.data(), storage.size()), d).is_ok());
  EXPECT_TRUE(m.add_block(x.data(), rows, d).is_ok());
  Owned o = projection_storage(d, k);
  FitOptions opt;
  opt.k = k;
  EXPECT_TRUE(fit_sfa(m, opt, o.proj, nullptr).is_ok());
  return o;
}

// |corr| between output j of two projections on the same data.
std::vector<double> output_corr(const Projection& a, const Projection& b, const std::vector<float>& x, size_t rows) {
  std::vector<float> ya(rows * a.output_dim), yb(rows * b.output_dim);
  a.apply_rows(x.data(), rows, ya.data());
  b.apply_rows(x.data(), rows, yb.data());
  std::vector<double> c(a.output_dim);
  for (uint32_t j = 0; j < a.output_dim; ++j)
    c[j] = std::fabs(test::column_corr(ya.data(), a.output_dim, j, yb.data(), b.output_dim, j, rows));
  return c;
}

constexpr uint32_t kD = 10;
constexpr uint32_t kK = 5;
constexpr size_t kSamples = 60000;  // stated convergence budget for the stationary test

IncSfaParams test_params() {
  IncSfaParams p;
  p.input_dim = kD;
  p.whitening_dim = kD;
  p.output_dim = kK;
  return p;
}

TEST(IncSfa, ConvergesToBatchSfaSubspace) {
  Pcg32 data_rng(21u);
  const test::MixedSines data = test::make_mixed_sines(kSamples, kD, 6, 0.05, data_rng, 0.004);
  std::vector<uint8_t> memory(IncSfa::arena_bytes(test_params()));
  Arena arena(memory.data(), memory.size());
  IncSfa inc;
  Pcg32 rng(7u);
  ASSERT_TRUE(inc.init(test_params(), arena, rng).is_ok());
  for (size_t t = 0; t < data.rows; ++t) ASSERT_TRUE(inc.update(data.x.data() + t * kD).is_ok());
  Owned batch = batch_sfa(data.x, data.rows, kD, kK);
  Owned online = projection_storage(kD, kK);
  ASSERT_TRUE(inc.export_projection(online.proj).is_ok());
  const std::vector<double> c = output_corr(online.proj, batch.proj, data.x, data.rows);
  for (uint32_t j = 0; j < kK; ++j) {
    std::printf("component %u: |corr| %.5f, delta online %.5g batch %.5g\n", j, c[j], online.proj.values[j],
                batch.proj.values[j]);
    EXPECT_GT(c[j], 0.95) << "component " << j;
  }
  // features() is the same map as the exported projection.
  float y1[kK], y2[kK];
  inc.features(data.x.data() + 123 * kD, y1);
  online.proj.apply(data.x.data() + 123 * kD, y2);
  for (uint32_t j = 0; j < kK; ++j) EXPECT_NEAR(y1[j], y2[j], 1e-3f * (1 + std::fabs(y2[j])));
}

// The amortised sequential addition (default) learns the same features as the textbook rule
// that deflates at every sample.
TEST(IncSfa, AmortisedDeflationMatchesEverySampleDeflation) {
  Pcg32 data_rng(21u);
  const test::MixedSines data = test::make_mixed_sines(kSamples, kD, 6, 0.05, data_rng, 0.004);
  Owned proj[2] = {projection_storage(kD, kK), projection_storage(kD, kK)};
  for (int variant = 0; variant < 2; ++variant) {
    IncSfaParams p = test_params();
    p.deflation_step = variant == 0 ? 0.0f : 0.5f;
    std::vector<uint8_t> memory(IncSfa::arena_bytes(p));
    Arena arena(memory.data(), memory.size());
    IncSfa inc;
    Pcg32 rng(7u);
    ASSERT_TRUE(inc.init(p, arena, rng).is_ok());
    for (size_t t = 0; t < data.rows; ++t) ASSERT_TRUE(inc.update(data.x.data() + t * kD).is_ok());
    ASSERT_TRUE(inc.export_projection(proj[variant].proj).is_ok());
  }
  const std::vector<double> c = output_corr(proj[0].proj, proj[1].proj, data.x, data.rows);
  for (uint32_t j = 0; j < kK; ++j) EXPECT_GT(c[j], 0.99) << "component " << j;
}

TEST(IncSfa, TracksASwitchInInputStatistics) {
  // Same sources, a new mixing matrix half way: the slow directions in input space change.
  Pcg32 rng_a(31u), rng_b(32u);
  const test::MixedSines a = test::make_mixed_sines(kSamples, kD, 6, 0.05, rng_a, 0.004);
  const test::MixedSines b = test::make_mixed_sines(2 * kSamples, kD, 6, 0.05, rng_b, 0.004);
  std::vector<uint8_t> memory(IncSfa::arena_bytes(test_params()));
  Arena arena(memory.data(), memory.size());
  IncSfa inc;
  Pcg32 rng(8u);
  ASSERT_TRUE(inc.init(test_params(), arena, rng).is_ok());
  for (size_t t = 0; t < a.rows; ++t) ASSERT_TRUE(inc.update(a.x.data() + t * kD).is_ok());
  inc.end_trajectory();
  Owned batch_b = batch_sfa(b.x, b.rows, kD, kK);
  Owned before = projection_storage(kD, kK);
  ASSERT_TRUE(inc.export_projection(before.proj).is_ok());
  for (size_t t = 0; t < b.rows; ++t) ASSERT_TRUE(inc.update(b.x.data() + t * kD).is_ok());
  Owned after = projection_storage(kD, kK);
  ASSERT_TRUE(inc.export_projection(after.proj).is_ok());
  const std::vector<double> c_before = output_corr(before.proj, batch_b.proj, b.x, b.rows);
  const std::vector<double> c_after = output_corr(after.proj, batch_b.proj, b.x, b.rows);
  for (uint32_t j = 0; j < 3; ++j) {
    std::printf("component %u: |corr| with the new batch SFA before %.4f after %.4f\n", j, c_before[j], c_after[j]);
    EXPECT_GT(c_after[j], 0.95) << "component " << j;
    EXPECT_LT(c_before[j], 0.9) << "component " << j << ": the switch must change the slow directions";
  }
}

TEST(IncSfa, BoundaryStopsTheDerivative) {
  IncSfaParams p = test_params();
  std::vector<uint8_t> memory(IncSfa::arena_bytes(p));
  Arena arena(memory.data(), memory.size());
  IncSfa inc;
  Pcg32 rng(1u);
  ASSERT_TRUE(inc.init(p, arena, rng).is_ok());
  float x[kD] = {};
  for (int t = 0; t < 5; ++t) ASSERT_TRUE(inc.update(x).is_ok());
  EXPECT_EQ(inc.derivative_updates(), 4u);
  inc.end_trajectory();
  ASSERT_TRUE(inc.update(x).is_ok());
  EXPECT_EQ(inc.derivative_updates(), 4u);
  ASSERT_TRUE(inc.update(x).is_ok());
  EXPECT_EQ(inc.derivative_updates(), 5u);
  EXPECT_EQ(inc.samples(), 7u);
}

TEST(IncSfa, MemoryIsFixedAndBadInputIsRefused) {
  IncSfaParams p;
  p.input_dim = 512;
  p.output_dim = 100;
  // Default whitening_dim = 2 k = 200: floats D*K + k*K + 3D + 5K + 3k, K bytes (the kept
  // components), plus alignment.
  const size_t floats = 512 * 200 + 100 * 200 + 3 * 512 + 5 * 200 + 3 * 100;
  EXPECT_GE(IncSfa::arena_bytes(p), floats * sizeof(float) + 200);
  EXPECT_LE(IncSfa::arena_bytes(p), floats * sizeof(float) + 200 + 14 * 64);
  std::vector<uint8_t> memory(IncSfa::arena_bytes(p));
  Arena arena(memory.data(), memory.size());
  IncSfa inc;
  Pcg32 rng(2u);
  ASSERT_TRUE(inc.init(p, arena, rng).is_ok());
  EXPECT_LE(arena.high_water(), memory.size());
  EXPECT_EQ(inc.params().whitening_dim, 200u);
  std::vector<float> x(512, 0.5f);
  x[17] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_EQ(inc.update(x.data()).code(), StatusCode::kNumerical);
  EXPECT_EQ(inc.samples(), 0u);

  IncSfaParams bad = p;
  bad.output_dim = 300;
  bad.whitening_dim = 200;
  IncSfa other;
  EXPECT_EQ(other.init(bad, arena, rng).code(), StatusCode::kInvalidArgument);
  bad = p;
  bad.mca_eta = 0.0f;
  EXPECT_EQ(other.init(bad, arena, rng).code(), StatusCode::kInvalidArgument);
  uint8_t tiny[256];
  Arena small(tiny, sizeof(tiny));
  EXPECT_EQ(other.init(p, small, rng).code(), StatusCode::kOutOfMemory);
  EXPECT_EQ(other.update(x.data()).code(), StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace features
}  // namespace sf
