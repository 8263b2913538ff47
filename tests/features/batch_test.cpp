// Exact PCA / SFA and the moments accumulator: golden vectors from MDP 3.6 SFANode and
// scikit-learn PCA (tools/reference/make_sfa_reference.py), the classic sinusoid-mixture
// check, trajectory boundaries, merging and bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "slowfeat/features/batch_fixed.h"
#include "slowfeat/host/npy.h"
#include "test_util.h"

namespace sf {
namespace features {
namespace {

const std::string kData = std::string(SLOWFEAT_SOURCE_DIR) + "/tests/data/features/";

using Fitted = test::OwnedProjection;
Fitted make_storage(uint32_t d, uint32_t k) { return test::owned_projection(d, k); }

struct Golden {
  host::NpyArray x, lengths, sfa_y, sfa_delta, pca_y, pca_var;
  uint32_t rows() const { return static_cast<uint32_t>(x.shape[0]); }
  uint32_t dim() const { return static_cast<uint32_t>(x.shape[1]); }
};

Golden load_golden() {
  Golden g;
  g.x = host::read_npy(kData + "x.npy");
  g.lengths = host::read_npy(kData + "lengths.npy");
  g.sfa_y = host::read_npy(kData + "sfa_y.npy");
  g.sfa_delta = host::read_npy(kData + "sfa_delta.npy");
  g.pca_y = host::read_npy(kData + "pca_y.npy");
  g.pca_var = host::read_npy(kData + "pca_var.npy");
  return g;
}

void accumulate(const Golden& g, MomentsAccumulator& m, bool per_sample) {
  const float* x = g.x.data<float>("x");
  const int64_t* len = g.lengths.data<int64_t>("lengths");
  size_t start = 0;
  for (size_t e = 0; e < g.lengths.size(); ++e) {
    if (per_sample) {
      for (int64_t t = 0; t < len[e]; ++t) ASSERT_TRUE(m.add(x + (start + t) * g.dim()).is_ok());
    } else {
      ASSERT_TRUE(m.add_block(x + start * g.dim(), static_cast<size_t>(len[e]), g.dim()).is_ok());
    }
    m.end_trajectory();
    start += static_cast<size_t>(len[e]);
  }
}

void expect_matches(const Golden& g, const Projection& p, const host::NpyArray& ref_y,
                    const host::NpyArray& ref_values) {
  std::vector<float> y(static_cast<size_t>(g.rows()) * p.output_dim);
  p.apply_rows(g.x.data<float>("x"), g.rows(), y.data());
  const double* ry = ref_y.data<double>("ref y");
  const double* rv = ref_values.data<double>("ref values");
  for (uint32_t j = 0; j < p.output_dim; ++j) {
    const double c = test::column_corr(y.data(), p.output_dim, j, ry, ref_y.shape[1], j, g.rows());
    EXPECT_GT(std::fabs(c), 0.9999) << "component " << j;
    EXPECT_NEAR(p.values[j], rv[j], 1e-6 * std::fabs(rv[j])) << "component " << j;
    // Same scale as the reference (unit variance for SFA, the PCA variance for PCA).
    double sy = 0, sr = 0;
    for (uint32_t t = 0; t < g.rows(); ++t) {
      sy += static_cast<double>(y[t * p.output_dim + j]) * y[t * p.output_dim + j];
      sr += ry[t * ref_y.shape[1] + j] * ry[t * ref_y.shape[1] + j];
    }
    EXPECT_NEAR(std::sqrt(sy / sr), 1.0, 1e-4) << "component " << j;
  }
}

TEST(FeaturesGolden, SfaMatchesMdpSfaNode) {
  const Golden g = load_golden();
  const uint32_t k = static_cast<uint32_t>(g.sfa_delta.size());
  for (bool per_sample : {false, true}) {
    std::vector<double> storage(MomentsAccumulator::storage_doubles(g.dim()));
    MomentsAccumulator m;
    ASSERT_TRUE(m.init(Span<double>(storage.data(), storage.size()), g.dim()).is_ok());
    accumulate(g, m, per_sample);
    Fitted f = make_storage(g.dim(), k);
    FitOptions opt;
    opt.k = k;
    FitReport report;
    const Status s = fit_sfa(m, opt, f.proj, &report);
    ASSERT_TRUE(s.is_ok()) << s.message();
    EXPECT_EQ(report.rank, g.dim() - 1) << "the dead channel must be dropped";
    SCOPED_TRACE(per_sample ? "per-sample add()" : "add_block()");
    expect_matches(g, f.proj, g.sfa_y, g.sfa_delta);
  }
}

TEST(FeaturesGolden, PcaMatchesSklearn) {
  const Golden g = load_golden();
  const uint32_t k = static_cast<uint32_t>(g.pca_var.size());
  std::vector<double> storage(MomentsAccumulator::storage_doubles(g.dim()));
  MomentsAccumulator m;
  ASSERT_TRUE(m.init(Span<double>(storage.data(), storage.size()), g.dim()).is_ok());
  accumulate(g, m, false);
  Fitted f = make_storage(g.dim(), k);
  FitOptions opt;
  opt.k = k;
  ASSERT_TRUE(fit_pca(m, opt, f.proj, nullptr).is_ok());
  expect_matches(g, f.proj, g.pca_y, g.pca_var);
}

TEST(FeaturesSfa, SlowestComponentRecoversSlowestSine) {
  Pcg32 rng(11u);
  const test::MixedSines data = test::make_mixed_sines(20000, 10, 4, 0.03, rng, 0.004);
  std::vector<double> storage(MomentsAccumulator::storage_doubles(10));
  MomentsAccumulator m;
  ASSERT_TRUE(m.init(Span<double>(storage.data(), storage.size()), 10).is_ok());
  ASSERT_TRUE(m.add_block(data.x.data(), data.rows, data.dim).is_ok());
  Fitted f = make_storage(10, 3);
  FitOptions opt;
  opt.k = 3;
  ASSERT_TRUE(fit_sfa(m, opt, f.proj, nullptr).is_ok());
  std::vector<float> y(data.rows * 3);
  f.proj.apply_rows(data.x.data(), data.rows, y.data());
  EXPECT_GT(std::fabs(test::column_corr(y.data(), 3, 0, data.sources.data(), 4, 0, data.rows)), 0.99);
  EXPECT_GT(std::fabs(test::column_corr(y.data(), 3, 1, data.sources.data(), 4, 1, data.rows)), 0.99);
  EXPECT_LT(f.proj.values[0], f.proj.values[1]);
  EXPECT_LT(f.proj.values[1], f.proj.values[2]);
}

// Two episodes: the derivative moment must contain only within-episode differences.
TEST(FeaturesMoments, TrajectoryBoundaryIsHonoured) {
  const uint32_t d = 3;
  const float ep1[4][3] = {{0, 0, 0}, {1, 0, 2}, {2, 1, 4}, {3, 1, 6}};
  const float ep2[3][3] = {{50, -20, 7}, {51, -20, 9}, {52, -21, 11}};
  std::vector<double> s1(MomentsAccumulator::storage_doubles(d)), s2(s1.size());
  MomentsAccumulator with, without;
  ASSERT_TRUE(with.init(Span<double>(s1.data(), s1.size()), d).is_ok());
  ASSERT_TRUE(without.init(Span<double>(s2.data(), s2.size()), d).is_ok());
  ASSERT_TRUE(with.add_block(&ep1[0][0], 4, d).is_ok());
  ASSERT_TRUE(without.add_block(&ep1[0][0], 4, d).is_ok());
  with.end_trajectory();
  for (const auto& row : ep2) {
    ASSERT_TRUE(with.add(row).is_ok());
    ASSERT_TRUE(without.add(row).is_ok());
  }
  EXPECT_EQ(with.derivative_count(), 5.0);
  EXPECT_EQ(without.derivative_count(), 6.0);
  // Expected by hand: within-episode differences only, normalised by n_d - 1 = 4.
  double expected[9] = {};
  auto add_diff = [&](const float* a, const float* b) {
    for (uint32_t i = 0; i < d; ++i)
      for (uint32_t j = 0; j < d; ++j) expected[i * d + j] += (b[i] - a[i]) * (b[j] - a[j]) / 4.0;
  };
  for (int t = 0; t + 1 < 4; ++t) add_diff(ep1[t], ep1[t + 1]);
  for (int t = 0; t + 1 < 3; ++t) add_diff(ep2[t], ep2[t + 1]);
  double got[9], wrong[9];
  ASSERT_TRUE(with.derivative_moment(Span<double>(got, 9)).is_ok());
  ASSERT_TRUE(without.derivative_moment(Span<double>(wrong, 9)).is_ok());
  for (int i = 0; i < 9; ++i) EXPECT_NEAR(got[i], expected[i], 1e-12) << i;
  // Without the boundary, the jump (3,1,6) -> (50,-20,7) dominates: a different, wrong matrix.
  EXPECT_GT(wrong[0], 100.0 * expected[0]);
  // The covariance does not depend on boundaries.
  double c1[9], c2[9];
  ASSERT_TRUE(with.covariance(Span<double>(c1, 9)).is_ok());
  ASSERT_TRUE(without.covariance(Span<double>(c2, 9)).is_ok());
  for (int i = 0; i < 9; ++i) EXPECT_NEAR(c1[i], c2[i], 1e-9 * (1 + std::fabs(c1[i])));
}

TEST(FeaturesMoments, MergeEqualsOneAccumulator) {
  Pcg32 rng(5u);
  const uint32_t d = 7;
  const size_t rows = 600;
  std::vector<float> x(rows * d);
  for (size_t i = 0; i < x.size(); ++i) x[i] = 1000.0f + rng.normal() + 0.01f * static_cast<float>(i % d);
  std::vector<double> sa(MomentsAccumulator::storage_doubles(d)), sb(sa.size()), sall(sa.size());
  MomentsAccumulator a, b, all;
  ASSERT_TRUE(a.init(Span<double>(sa.data(), sa.size()), d).is_ok());
  ASSERT_TRUE(b.init(Span<double>(sb.data(), sb.size()), d).is_ok());
  ASSERT_TRUE(all.init(Span<double>(sall.data(), sall.size()), d).is_ok());
  // Episode 1 = rows [0, 250), episode 2 = [250, 600): one per accumulator, then merged.
  ASSERT_TRUE(a.add_block(x.data(), 250, d).is_ok());
  for (size_t r = 250; r < rows; ++r) ASSERT_TRUE(b.add(x.data() + r * d).is_ok());
  ASSERT_TRUE(all.add_block(x.data(), 250, d).is_ok());
  all.end_trajectory();
  ASSERT_TRUE(all.add_block(x.data() + 250 * d, rows - 250, d).is_ok());
  ASSERT_TRUE(a.merge(b).is_ok());
  EXPECT_EQ(a.count(), all.count());
  EXPECT_EQ(a.derivative_count(), all.derivative_count());
  std::vector<double> ca(d * d), call(d * d), da(d * d), dall(d * d);
  ASSERT_TRUE(a.covariance(Span<double>(ca.data(), ca.size())).is_ok());
  ASSERT_TRUE(all.covariance(Span<double>(call.data(), call.size())).is_ok());
  ASSERT_TRUE(a.derivative_moment(Span<double>(da.data(), da.size())).is_ok());
  ASSERT_TRUE(all.derivative_moment(Span<double>(dall.data(), dall.size())).is_ok());
  for (size_t i = 0; i < ca.size(); ++i) {
    EXPECT_NEAR(ca[i], call[i], 1e-9) << i;
    EXPECT_NEAR(da[i], dall[i], 1e-9) << i;
  }
  for (uint32_t i = 0; i < d; ++i) EXPECT_NEAR(a.mean()[i], all.mean()[i], 1e-9);
  // Welford is stable around a large mean: the variance of N(0,1) data stays near 1.
  EXPECT_NEAR(ca[0], 1.0, 0.15);
  std::vector<double> so(MomentsAccumulator::storage_doubles(d + 1));
  MomentsAccumulator other;
  ASSERT_TRUE(other.init(Span<double>(so.data(), so.size()), d + 1).is_ok());
  EXPECT_EQ(a.merge(other).code(), StatusCode::kShapeMismatch);
}

TEST(FeaturesBadInput, NanInfEmptyAndRank) {
  const uint32_t d = 4;
  std::vector<double> st(MomentsAccumulator::storage_doubles(d));
  MomentsAccumulator m;
  const float row0[4] = {1, 2, 3, 4};
  EXPECT_EQ(m.add(row0).code(), StatusCode::kInvalidArgument);  // not initialised
  ASSERT_TRUE(m.init(Span<double>(st.data(), st.size()), d).is_ok());
  Fitted f = make_storage(d, 2);
  FitOptions opt;
  opt.k = 2;
  // Empty data.
  EXPECT_EQ(fit_sfa(m, opt, f.proj, nullptr).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(fit_pca(m, opt, f.proj, nullptr).code(), StatusCode::kInvalidArgument);
  // NaN and Inf samples are refused and leave the statistics untouched.
  const float nan_row[4] = {1, std::numeric_limits<float>::quiet_NaN(), 0, 0};
  const float inf_row[4] = {1, 0, std::numeric_limits<float>::infinity(), 0};
  EXPECT_EQ(m.add(nan_row).code(), StatusCode::kNumerical);
  EXPECT_EQ(m.add_block(inf_row, 1, d).code(), StatusCode::kNumerical);
  EXPECT_EQ(m.count(), 0.0);
  // Rank 1 data (all rows on one line): k = 2 exceeds the usable rank.
  for (int t = 0; t < 20; ++t) {
    const float row[4] = {static_cast<float>(t), static_cast<float>(2 * t), 3, static_cast<float>(-t)};
    ASSERT_TRUE(m.add(row).is_ok());
  }
  EXPECT_EQ(fit_sfa(m, opt, f.proj, nullptr).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(fit_pca(m, opt, f.proj, nullptr).code(), StatusCode::kInvalidArgument);
  opt.k = 1;
  EXPECT_EQ(fit_sfa(m, opt, f.proj, nullptr).code(), StatusCode::kShapeMismatch);  // storage has k = 2
  Fitted f1 = make_storage(d, 1);
  EXPECT_TRUE(fit_sfa(m, opt, f1.proj, nullptr).is_ok());
  opt.k = 5;
  EXPECT_EQ(fit_pca(m, opt, f.proj, nullptr).code(), StatusCode::kInvalidArgument);  // k > D
}

// The fixed-size (controller) path gives the same answer as the dynamic one.
TEST(FeaturesFixed, FixedSizeSolverMatchesDynamic) {
  Pcg32 rng(3u);
  const test::MixedSines data = test::make_mixed_sines(1500, 6, 3, 0.1, rng);
  std::vector<double> storage(MomentsAccumulator::storage_doubles(6));
  MomentsAccumulator m;
  ASSERT_TRUE(m.init(Span<double>(storage.data(), storage.size()), 6).is_ok());
  ASSERT_TRUE(m.add_block(data.x.data(), data.rows, 6).is_ok());
  FitOptions opt;
  opt.k = 3;
  Fitted a = make_storage(6, 3), b = make_storage(6, 3), c = make_storage(6, 3), e = make_storage(6, 3);
  static FixedWorkspace<6> ws;
  ASSERT_TRUE(fit_sfa(m, opt, a.proj, nullptr).is_ok());
  ASSERT_TRUE(fit_sfa_fixed<6>(m, opt, ws, b.proj, nullptr).is_ok());
  ASSERT_TRUE(fit_pca(m, opt, c.proj, nullptr).is_ok());
  ASSERT_TRUE(fit_pca_fixed<6>(m, opt, ws, e.proj, nullptr).is_ok());
  for (size_t i = 0; i < a.proj.matrix.size(); ++i) {
    EXPECT_NEAR(a.proj.matrix[i], b.proj.matrix[i], 1e-4f * (1 + std::fabs(a.proj.matrix[i])));
    EXPECT_NEAR(c.proj.matrix[i], e.proj.matrix[i], 1e-5f);
  }
}

}  // namespace
}  // namespace features
}  // namespace sf
