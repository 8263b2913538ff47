// The activation dataset's fingerprint across float kernels (experiment/hidden_moments.h):
// rounding of every element within the bound passes, a changed unit or scale does not.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "slowfeat/core/rng.h"
#include "slowfeat/experiment/hidden_moments.h"

namespace {

using namespace sf::experiment;

constexpr size_t kRows = 2000, kUnits = 64;

// Post-ReLU-like activations: about half the units' values zero, the rest up to ~10.
std::vector<float> activations(uint64_t seed) {
  sf::Pcg32 g(seed);
  std::vector<float> x(kRows * kUnits);
  for (float& v : x) v = std::max(0.0f, g.uniform(-5.0f, 7.0f));
  return x;
}

TEST(HiddenMoments, RoundingWithinTheBoundOfEveryElementPasses) {
  const std::vector<float> x = activations(3);
  const HiddenMoments recorded = hidden_moments(x.data(), kRows, kUnits);
  // The worst case for the sums: every element moved the same way by 0.9 of the bound.
  std::vector<float> y = x;
  for (float& v : y) v += static_cast<float>(0.9 * kRoundingBound * recorded.max_abs);
  EXPECT_EQ(beyond_rounding(recorded, hidden_moments(y.data(), kRows, kUnits), kRows), "");
  // Last-bit noise of either sign, as two instruction sets give.
  sf::Pcg32 g(5);
  for (size_t i = 0; i < y.size(); ++i) y[i] = x[i] == 0.0f ? 0.0f : std::nextafter(x[i], g.uniform() < 0.5 ? 0.0f : 100.0f);
  EXPECT_EQ(beyond_rounding(recorded, hidden_moments(y.data(), kRows, kUnits), kRows), "");
  EXPECT_EQ(beyond_rounding(recorded, recorded, kRows), "");
}

TEST(HiddenMoments, AChangedUnitIsNamed) {
  const std::vector<float> x = activations(3);
  const HiddenMoments recorded = hidden_moments(x.data(), kRows, kUnits);
  // One unit shifted by 0.1 % of the largest magnitude on every row: 100x the bound.
  std::vector<float> y = x;
  for (size_t r = 0; r < kRows; ++r) y[r * kUnits + 17] += static_cast<float>(1e-3 * recorded.max_abs);
  const std::string why = beyond_rounding(recorded, hidden_moments(y.data(), kRows, kUnits), kRows);
  EXPECT_NE(why.find("unit 17's sum differs"), std::string::npos) << why;
  // A unit's spread narrowed with its mean (and the largest magnitude) kept: only the sum of
  // squares sees it.
  y = x;
  for (size_t r = 0; r + 1 < kRows; r += 2) {
    const float a = x[r * kUnits + 40], b = x[(r + 1) * kUnits + 40];
    y[r * kUnits + 40] = a - 0.05f * (a - b), y[(r + 1) * kUnits + 40] = b + 0.05f * (a - b);
  }
  const HiddenMoments spread = hidden_moments(y.data(), kRows, kUnits);
  EXPECT_NEAR(spread.sum[40], recorded.sum[40], 1e-2);
  EXPECT_NE(beyond_rounding(recorded, spread, kRows).find("unit 40"), std::string::npos);
}

TEST(HiddenMoments, ADifferentScaleOrWidthIsNamed) {
  const std::vector<float> x = activations(3);
  const HiddenMoments recorded = hidden_moments(x.data(), kRows, kUnits);
  std::vector<float> y = x;
  y[123] = static_cast<float>(recorded.max_abs * 1.01);
  EXPECT_NE(beyond_rounding(recorded, hidden_moments(y.data(), kRows, kUnits), kRows).find("largest magnitude"),
            std::string::npos);
  const HiddenMoments narrower = hidden_moments(x.data(), kRows * 2, kUnits / 2);
  EXPECT_EQ(beyond_rounding(recorded, narrower, kRows), "32 units, the record 64");
}

TEST(HiddenMoments, JsonRoundTripsAndRefusesWhatItDidNotWrite) {
  const std::vector<float> x = activations(9);
  const HiddenMoments m = hidden_moments(x.data(), kRows, kUnits);
  const HiddenMoments back = hidden_moments_from_json(nlohmann::json::parse(to_json(m).dump()), "collect.json");
  EXPECT_EQ(back.sum, m.sum);
  EXPECT_EQ(back.sum_sq, m.sum_sq);
  EXPECT_EQ(back.max_abs, m.max_abs);
  nlohmann::json bad = to_json(m);
  bad["sum"].erase(0);
  EXPECT_THROW(hidden_moments_from_json(bad, "collect.json"), std::runtime_error);
  bad = to_json(m);
  bad["sum_sq"][3] = "x";
  try {
    hidden_moments_from_json(bad, "dir/collect.json");
    FAIL() << "a non-number was read";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("dir/collect.json"), std::string::npos) << e.what();
  }
}

}  // namespace
