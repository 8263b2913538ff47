#include "slowfeat/sim/env.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <vector>

#include "slowfeat/core/crc32.h"
#include "slowfeat/sim/config_sampler.h"
#include "slowfeat/sim/geometry.h"
#include "slowfeat/sim/tip_motion.h"
#include "slowfeat/sim/world.h"
#include "hand_made_config.h"

namespace {

using namespace sf::sim;

Config corridor_config() { return hand_made_primary_config(); }

double d_obstacle(double x) { return std::hypot(x, 0.15); }

TEST(Env, ScriptedEpisodeRewardsMatchHandComputedSequence) {
  Env env;
  const ResetResult start = env.reset(corridor_config(), 0);
  EXPECT_NEAR(start.info.d_tip_goal, 0.60, 1e-6);
  EXPECT_FALSE(start.info.path_blocked);
  double penalty = 0.0;
  for (int k = 1; k <= 28; ++k) {
    const StepResult r = env.step(0);  // +x
    const double x = -0.30 + 0.02 * k, x_prev = x - 0.02;
    ASSERT_NEAR(r.info.tip.x, x, 1e-6) << k;
    ASSERT_NEAR(r.info.tip.y, 0.0, 1e-7) << k;
    double expected;
    if (0.30 - x < 0.05) {
      expected = 10.0;  // goal reached at x = 0.26
    } else if (d_obstacle(x) > 0.21) {
      expected = 10.0 * 0.02;
    } else {
      expected = 10.0 * (0.02 - std::fmax(d_obstacle(x_prev) - d_obstacle(x), 0.0));
      penalty += 10.0 * std::fmax(d_obstacle(x_prev) - d_obstacle(x), 0.0);
    }
    ASSERT_NEAR(r.reward, expected, 2e-5) << "step " << k;
    ASSERT_EQ(r.terminated, k == 28) << k;
    ASSERT_FALSE(r.truncated);
    if (k == 8) {
      // First step inside tau: x = -0.14, D(tip, obstacle) 0.21932 -> 0.20518.
      EXPECT_NEAR(r.reward, 10.0 * (0.02 - (std::sqrt(0.0481) - std::sqrt(0.0421))), 2e-5);
      EXPECT_NEAR(r.reward, 0.0586, 1e-4);
    }
    if (k == 17) {
      EXPECT_NEAR(r.reward, 0.2, 2e-5);  // moving away from the obstacle: no penalty
    }
  }
  EXPECT_GT(penalty, 0.1);
  EXPECT_TRUE(env.done());
  EXPECT_THROW(env.step(0), std::logic_error);
}

TEST(Env, NoOpEpisodeIsTruncatedAt200) {
  Env env;
  env.reset(corridor_config(), 3);
  for (int k = 1; k <= kMaxSteps; ++k) {
    const StepResult r = env.step(kNoOpAction);
    ASSERT_EQ(r.reward, 0.0);
    ASSERT_FALSE(r.terminated);
    ASSERT_EQ(r.truncated, k == kMaxSteps) << k;
    ASSERT_EQ(r.info.step, k);
  }
  EXPECT_THROW(env.step(kNoOpAction), std::logic_error);
}

TEST(Env, RejectsBadActionsAndUseBeforeReset) {
  Env env;
  EXPECT_THROW(env.step(0), std::logic_error);
  env.reset(corridor_config(), 0);
  EXPECT_THROW(env.step(9), std::invalid_argument);
  EXPECT_THROW(env.step(-1), std::invalid_argument);
  Config bad = corridor_config();
  bad.goal = {0.0, 0.15};
  EXPECT_THROW(env.reset(bad, 0), std::invalid_argument);
}

TEST(Env, TipSlidesAlongTheObstacleInsteadOfEntering) {
  Env env;
  env.reset(corridor_config(), 0);
  // Push up (+y) into the obstacle's lower face at y = 0.11 for 10 steps.
  for (int k = 0; k < 10; ++k) env.step(2);
  const Vec2 stopped = env.info().tip;
  EXPECT_NEAR(stopped.x, -0.30, 1e-6);  // x = -0.30 is left of the obstacle: it is free
  Env env2;
  Config c = corridor_config();
  c.tip_start = {-0.05, -0.10};
  c.goal = {0.30, -0.10};
  env2.reset(c, 0);
  for (int k = 0; k < 15; ++k) env2.step(2);
  const Vec2 touching = env2.info().tip;
  // Stops kContactGap (0.1 um) below contact of the true 3 cm disc with the face y = 0.11.
  EXPECT_NEAR(touching.y, 0.11 - kTipRadius - TipMotion::kContactGap, 1e-15);
  EXPECT_EQ(touching.x, -0.05);
  EXPECT_LT(env2.info().clearance, 1e-6);
  // Diagonal (+x, +y) moves slide along the face: x advances exactly 2 cos(45 deg) cm per step.
  for (int k = 0; k < 10; ++k) env2.step(1);
  EXPECT_NEAR(env2.info().tip.x - touching.x, 10 * 0.02 / std::sqrt(2.0), 1e-14);
  EXPECT_NEAR(env2.info().tip.y, touching.y, 1e-15);
}

TEST(Env, LongRandomRolloutsNeverPenetrateAndStayOnTable) {
  for (Task task : {Task::kPrimary, Task::kSecondary}) {
    sf::Pcg32 config_rng(17);
    const std::vector<Config> configs = sample_configs(task, 24, config_rng);
    sf::Pcg32 rng(8);
    Env env;
    double min_clearance = 1.0;
    for (size_t e = 0; e < configs.size(); ++e) {
      env.reset(configs[e], e);
      // A walk that keeps pushing in one direction for a while hits obstacles and walls.
      int action = 0;
      while (!env.done()) {
        if (rng.below(8) == 0) action = static_cast<int>(rng.below(kNumActions));
        const StepResult r = env.step(action);
        ASSERT_FALSE(disc_intersects(r.info.tip, kTipRadius, env.obstacle()))
            << task_name(task) << " config " << e << " step " << r.info.step;
        ASSERT_EQ(disc_penetration_depth(r.info.tip, kTipRadius, env.obstacle()), 0.0);
        min_clearance = std::fmin(min_clearance, r.info.clearance);
        ASSERT_LE(std::fabs(r.info.tip.x) + kTipRadius, kTableHalfX);
        ASSERT_LE(std::fabs(r.info.tip.y) + kTipRadius, kTableHalfY);
        for (const Vec2& d : r.info.distractors) {
          ASSERT_LE(std::fabs(d.x) + kDistractorRadius, kTableHalfX);
          ASSERT_LE(std::fabs(d.y) + kDistractorRadius, kTableHalfY);
        }
      }
    }
    // The walk did reach the obstacle (the check above was exercised at contact).
    EXPECT_LT(min_clearance, 1e-6) << task_name(task);
  }
}

TEST(World, DistractorsKeepTheirSpeedAndBounce) {
  Config c = corridor_config();
  c.distractor_velocity[0] = {0.01, 0.0};  // heading for the +x wall
  World world(c);
  double max_x = -1.0;
  bool bounced = false;
  for (int k = 0; k < 400; ++k) {
    world.step(kNoOpAction);
    max_x = std::fmax(max_x, world.distractor(0).x);
    for (int i = 0; i < kNumDistractors; ++i) {
      ASSERT_NEAR(norm(world.distractor_velocity(i)), norm(c.distractor_velocity[static_cast<size_t>(i)]), 1e-6);
    }
    bounced = bounced || world.distractor_velocity(0).x < 0;
  }
  EXPECT_TRUE(bounced);
  EXPECT_GT(max_x, kTableHalfX - kDistractorRadius - 0.02);  // went all the way to the wall
}

std::vector<uint32_t> frame_hashes(const Config& c, uint64_t seed, int steps) {
  Env env;
  std::vector<uint32_t> h;
  h.push_back(sf::crc32(env.reset(c, seed).obs.data(), kFrameBytes));
  sf::Pcg32 rng(seed, 5);
  for (int k = 0; k < steps && !env.done(); ++k) {
    const StepResult r = env.step(static_cast<int>(rng.below(kNumActions)));
    uint32_t x = sf::crc32(r.obs.data(), kFrameBytes);
    x = sf::crc32_update(x, &r.reward, sizeof(r.reward));
    h.push_back(x);
  }
  return h;
}

TEST(Env, SameConfigAndSeedGiveTheSameFrameHashSequence) {
  sf::Pcg32 rng(23);
  const Config c = sample_configs(Task::kSecondary, 1, rng)[0];
  const std::vector<uint32_t> a = frame_hashes(c, 4, 200);
  const std::vector<uint32_t> b = frame_hashes(c, 4, 200);
  EXPECT_EQ(a, b);
  EXPECT_GT(a.size(), 50u);
  // Another seed redraws the distractor colours: different frames from the first one on.
  const std::vector<uint32_t> other = frame_hashes(c, 5, 200);
  EXPECT_NE(a[0], other[0]);
}

TEST(Env, FrameHashSequenceIsTheSameOnEveryRun) {
  // The CRC of a whole 200-step episode's frame/reward hashes, recorded once: any change in
  // the physics, the sampler, the colours or the rasterizer shows up here (update the
  // constant only for a deliberate change, after looking at the golden frames).
  sf::Pcg32 rng(23);
  const Config c = sample_configs(Task::kPrimary, 2, rng)[1];
  const std::vector<uint32_t> h = frame_hashes(c, 11, 200);
  const uint32_t crc = sf::crc32(h.data(), h.size() * sizeof(uint32_t));
  EXPECT_EQ(h.size(), 201u);
  // 0x07a4dd52 since the goal marker is drawn at the 5 cm reach radius (docs/twin.md; before:
  // 0x594ad7cf, the exact tip motion and the true-disc configuration limits).
  EXPECT_EQ(crc, 0x07a4dd52u) << std::hex << "0x" << crc;
}

TEST(Env, InfoCarriesJointAnglesOfTheTip) {
  Env env;
  const ResetResult r = env.reset(corridor_config(), 0);
  const Vec2 tip = ur10_tip(r.info.joints);
  EXPECT_NEAR(tip.x, r.info.tip.x, 1e-9);
  EXPECT_NEAR(tip.y, r.info.tip.y, 1e-9);
  EXPECT_NEAR(r.info.d_tip_obstacle, std::hypot(0.30, 0.15), 1e-6);
  EXPECT_NEAR(r.info.clearance, std::hypot(0.30 - 0.15, 0.11) - kTipRadius, 1e-5);
}

}  // namespace
