#include "slowfeat/sim/rasterizer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <algorithm>
#include <cstdlib>
#include <string>

#include "slowfeat/host/files.h"
#include "slowfeat/host/png.h"
#include "slowfeat/sim/config_sampler.h"
#include "slowfeat/sim/env.h"

namespace {

using namespace sf::sim;

constexpr double kPi = 3.14159265358979323846;

Rgb at(const Frame& f, int row, int col) {
  const uint8_t* p = f.data() + (static_cast<size_t>(row) * kFrameSize + static_cast<size_t>(col)) * 3;
  return {p[0], p[1], p[2]};
}

// Covered area (in pixels) of white drawn on black, from the red channel.
double covered_pixels(const Frame& f) {
  double s = 0.0;
  for (size_t i = 0; i < kFrameBytes; i += 3) s += f[i] / 255.0;
  return s;
}

TEST(Rasterizer, PixelCentresFollowTheCameraConvention) {
  const Vec2 tl = pixel_centre(0, 0), br = pixel_centre(63, 63);
  EXPECT_NEAR(tl.x, -0.5 + 0.5 / 64, 1e-7);
  EXPECT_NEAR(tl.y, 0.5 - 0.5 / 64, 1e-7);
  EXPECT_NEAR(br.x, 0.5 - 0.5 / 64, 1e-7);
  EXPECT_NEAR(br.y, -0.5 + 0.5 / 64, 1e-7);
}

TEST(Rasterizer, DiscAreaMatchesPiRSquared) {
  for (double r : {0.025, 0.03, 0.1}) {
    for (Vec2 c : {Vec2{0.0, 0.0}, Vec2{0.1234, -0.2071}}) {
      Frame f;
      fill_frame(&f, {0, 0, 0});
      fill_disc(&f, c, r, {255, 255, 255});
      const double expected = kPi * r * r * 64 * 64;
      EXPECT_NEAR(covered_pixels(f), expected, 0.02 * expected + 0.5) << r;
    }
  }
  // A disc placed +x of the centre lights pixels right of the middle column, above for +y.
  Frame f;
  fill_frame(&f, {0, 0, 0});
  fill_disc(&f, {0.25, 0.25}, 0.03, {255, 255, 255});
  EXPECT_EQ(at(f, 16, 48).r, 255);
  EXPECT_EQ(at(f, 48, 16).r, 0);
}

TEST(Rasterizer, PolygonAreaAndAntiAliasedEdges) {
  Frame f;
  fill_frame(&f, {0, 0, 0});
  const ObstacleShape l = make_obstacle(Task::kSecondary, {0.05, -0.1}, 0.7);
  fill_polygons(&f, l.piece.data(), l.count, {255, 255, 255});
  EXPECT_NEAR(covered_pixels(f), l.area * 64 * 64, 0.02 * l.area * 64 * 64);
  // A rectangle whose edge lies half-way through a pixel column covers it by one half.
  ConvexPolygon half;
  const double x1 = pixel_centre(0, 40).x;  // edge through the centres of column 40
  half.v = {Vec2{-0.2, -0.2}, Vec2{x1, -0.2}, Vec2{x1, 0.2}, Vec2{-0.2, 0.2}};
  half.count = 4;
  fill_frame(&f, {0, 0, 0});
  fill_polygons(&f, &half, 1, {200, 200, 200});
  EXPECT_EQ(at(f, 32, 39).r, 200);
  EXPECT_EQ(at(f, 32, 40).r, 100);
  EXPECT_EQ(at(f, 32, 41).r, 0);
}

TEST(Rasterizer, EnvFrameShowsSceneInItsColours) {
  sf::Pcg32 rng(9);
  const Config c = sample_configs(Task::kPrimary, 1, rng)[0];
  Env env;
  const ResetResult r = env.reset(c, 0);
  auto pixel_of = [](Vec2 p) {
    const int col = static_cast<int>(std::floor((p.x + 0.5) * 64));
    const int row = static_cast<int>(std::floor((0.5 - p.y) * 64));
    return std::pair<int, int>(row, col);
  };
  const auto g = pixel_of(c.goal);
  EXPECT_EQ(at(r.obs, g.first, g.second), colours::kGoal);
  const auto o = pixel_of(c.obstacle_position);
  EXPECT_EQ(at(r.obs, o.first, o.second), colours::kObstacle);
  const auto t = pixel_of(r.info.tip);
  EXPECT_EQ(at(r.obs, t.first, t.second), colours::kTip);
  EXPECT_EQ(at(r.obs, 32, 1), colours::kFloor);   // x = -0.48: floor beside the table
  EXPECT_EQ(at(r.obs, 32, 62), colours::kFloor);  // x = +0.48
  // The arm is visible and no distractor colour can equal the tip or arm colours.
  int arm_pixels = 0;
  for (int row = 0; row < 64; ++row) {
    for (int col = 0; col < 64; ++col) arm_pixels += at(r.obs, row, col) == colours::kArm ? 1 : 0;
  }
  EXPECT_GT(arm_pixels, 20);
  EXPECT_GT(colours::kArm.g, 0);
  EXPECT_GT(colours::kTip.g, 0);
}

TEST(Rasterizer, DistractorColoursStayInTheColourBox) {
  sf::Pcg32 rng(9);
  const Config c = sample_configs(Task::kPrimary, 1, rng)[0];
  Env env;
  env.reset(c, 0);
  int r_lo = 255, r_hi = 0, b_lo = 255, b_hi = 0;
  for (int k = 0; k < 150 && !env.done(); ++k) {
    const StepResult s = env.step(kNoOpAction);
    for (const Vec2& d : s.info.distractors) {
      // The pixel under a distractor's centre is fully covered by it (unless the tip or arm
      // pass over it); its colour must have G = 0.
      const int col = static_cast<int>(std::floor((d.x + 0.5) * 64));
      const int row = static_cast<int>(std::floor((0.5 - d.y) * 64));
      const Rgb p = at(s.obs, row, col);
      if (p == colours::kArm || p == colours::kTip) continue;
      ASSERT_EQ(p.g, 0);
      r_lo = std::min<int>(r_lo, p.r);
      r_hi = std::max<int>(r_hi, p.r);
      b_lo = std::min<int>(b_lo, p.b);
      b_hi = std::max<int>(b_hi, p.b);
    }
  }
  // Uniform R and B: 450 draws span nearly the whole 0..255 range.
  EXPECT_LT(r_lo, 10);
  EXPECT_GT(r_hi, 245);
  EXPECT_LT(b_lo, 10);
  EXPECT_GT(b_hi, 245);
}

// Golden frames: one configuration per task after 6 toward-goal steps. Regenerate (after a
// deliberate change, look at the images!) with SLOWFEAT_UPDATE_GOLDEN=1.
void check_golden(Task task) {
  sf::Pcg32 rng(2026);
  const Config c = sample_configs(task, 2, rng)[1];
  Env env;
  env.reset(c, 7);
  const int diagonal_to_goal = (c.goal.x > c.tip_start.x) ? (c.goal.y > c.tip_start.y ? 1 : 7)
                                                          : (c.goal.y > c.tip_start.y ? 3 : 5);
  for (int k = 0; k < 6; ++k) env.step(diagonal_to_goal);
  const std::string path = std::string(SLOWFEAT_SOURCE_DIR) + "/tests/data/sim/golden_" + task_name(task) + ".png";
  if (std::getenv("SLOWFEAT_UPDATE_GOLDEN") != nullptr) {
    sf::host::write_png_rgb(path, env.frame().data(), kFrameSize, kFrameSize);
  }
  const sf::host::RgbImage golden = sf::host::read_png_rgb(path);
  ASSERT_EQ(golden.width, kFrameSize);
  ASSERT_EQ(golden.height, kFrameSize);
  int differing = 0, max_diff = 0;
  for (size_t i = 0; i < kFrameBytes; ++i) {
    const int d = std::abs(static_cast<int>(golden.pixels[i]) - static_cast<int>(env.frame()[i]));
    differing += d != 0 ? 1 : 0;
    max_diff = std::max(max_diff, d);
  }
  EXPECT_EQ(differing, 0) << task_name(task) << ": " << differing << " bytes differ, max " << max_diff;
}

TEST(Rasterizer, GoldenFramePrimary) { check_golden(Task::kPrimary); }
TEST(Rasterizer, GoldenFrameSecondary) { check_golden(Task::kSecondary); }

TEST(Png, RoundTripAndRejectsNonPng) {
  Frame f;
  for (size_t i = 0; i < kFrameBytes; ++i) f[i] = static_cast<uint8_t>(i * 7);
  const std::string p = ::testing::TempDir() + "slowfeat_sim_png.png";
  sf::host::write_png_rgb(p, f.data(), kFrameSize, kFrameSize);
  const sf::host::RgbImage back = sf::host::read_png_rgb(p);
  ASSERT_EQ(back.pixels.size(), kFrameBytes);
  EXPECT_TRUE(std::equal(f.begin(), f.end(), back.pixels.begin()));
  const std::string q = ::testing::TempDir() + "slowfeat_sim_not.png";
  const char junk[] = "definitely not a png";
  sf::host::write_file_atomic(q, junk, sizeof(junk));
  EXPECT_THROW(sf::host::read_png_rgb(q), std::runtime_error);
}

}  // namespace
