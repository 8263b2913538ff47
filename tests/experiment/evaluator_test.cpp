// The protocol's evaluator and the reference policies.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "../sim/hand_made_config.h"
#include "slowfeat/experiment/evaluator.h"
#include "slowfeat/experiment/protocol.h"
#include "slowfeat/sim/config_sampler.h"

namespace {

using namespace sf::experiment;
using sf::sim::Config;

TEST(ScriptedPolicy, StepsAlongTheOctantClosestToTheGoal) {
  EXPECT_EQ(ScriptedPolicy::toward({0, 0}, {1, 0}), 0u);
  EXPECT_EQ(ScriptedPolicy::toward({0, 0}, {1, 1}), 1u);
  EXPECT_EQ(ScriptedPolicy::toward({0, 0}, {0, 1}), 2u);
  EXPECT_EQ(ScriptedPolicy::toward({0, 0}, {-1, 0.3}), 4u);  // 163 degrees: closest to 180
  EXPECT_EQ(ScriptedPolicy::toward({0, 0}, {-1, -0.3}), 4u);
  EXPECT_EQ(ScriptedPolicy::toward({0, 0}, {0.2, -1}), 6u);
  EXPECT_EQ(ScriptedPolicy::toward({0, 0}, {1, -0.5}), 7u);   // -26.6 degrees: closest to -45
  EXPECT_EQ(ScriptedPolicy::toward({0.5, 0.5}, {0.5, 0.5}), 8u);  // already there: no-op
}

TEST(Evaluator, ScriptedPolicyReachesAFreeGoalInTheHandCountedSteps) {
  ScriptedPolicy policy;
  const std::vector<Config> configs = {sf::sim::hand_made_primary_config()};
  const std::vector<EpisodeOutcome> o = run_result(policy, configs, 7, 0.0f);
  ASSERT_EQ(o.size(), 1u);
  // 0.60 m along +x in 2 cm steps; the goal counts as reached within 5 cm: at x = 0.26,
  // after 28 steps (tests/sim/env_test.cpp counts the same episode).
  EXPECT_TRUE(o[0].reached);
  EXPECT_FALSE(o[0].blocked);
  EXPECT_FALSE(o[0].stuck);
  EXPECT_EQ(o[0].steps, 28u);
  EXPECT_DOUBLE_EQ(o[0].path_pct, 100.0);
  EXPECT_NEAR(o[0].d_start, 0.60, 1e-6);  // Box2D keeps positions in float
}

TEST(Evaluator, AStraightPushIntoTheObstacleIsStuckAndCoversTheDistanceToContact) {
  // The obstacle stands across y = 0 (long side along y) between start and goal: the
  // scripted policy walks +x into its face and stays there for the rest of the episode.
  Config c = sf::sim::hand_made_primary_config();
  c.obstacle_position = {0.0, 0.0};
  c.obstacle_angle = M_PI / 2;
  ScriptedPolicy policy;
  const std::vector<EpisodeOutcome> o = run_result(policy, {c}, 7, 0.0f);
  ASSERT_EQ(o.size(), 1u);
  EXPECT_TRUE(o[0].blocked);
  EXPECT_FALSE(o[0].reached);
  EXPECT_TRUE(o[0].stuck);
  EXPECT_EQ(o[0].steps, 200u);
  // The tip disc (r = 3 cm) stops at the obstacle's face x = -0.04: centre at most at
  // x = -0.07, so d_end >= 0.37 and path <= 100 * (0.60 - 0.37) / 0.60 = 38.3 %.
  EXPECT_GE(o[0].d_end, 0.37 - 1e-6);
  EXPECT_LE(o[0].path_pct, 100.0 * (0.60 - 0.37) / 0.60 + 1e-4);
  EXPECT_GE(o[0].path_pct, 30.0);  // it does walk up to the obstacle
}

TEST(Evaluator, ExplorationIsThePolicysOnlyWhenEpsilonIsBelowOne) {
  // At epsilon 1 every action comes from the protocol's exploration stream, so two
  // different policies give identical episodes; the random policy's own draws never shift
  // that stream.
  sf::Pcg32 rng(5);
  const std::vector<Config> configs = sf::sim::sample_configs(sf::sim::Task::kPrimary, 6, rng);
  RandomPolicy random;
  ScriptedPolicy scripted;
  const auto a = run_result(random, configs, 11, 1.0f), b = run_result(scripted, configs, 11, 1.0f);
  for (size_t i = 0; i < configs.size(); ++i) {
    EXPECT_EQ(a[i].steps, b[i].steps);
    EXPECT_EQ(a[i].d_end, b[i].d_end);
  }
  // Same seed: same result; another seed: another one.
  const auto c = run_result(random, configs, 11, 0.05f), d = run_result(random, configs, 11, 0.05f);
  const auto e = run_result(random, configs, 12, 0.05f);
  bool differs = false;
  for (size_t i = 0; i < configs.size(); ++i) {
    EXPECT_EQ(c[i].d_end, d[i].d_end);
    differs = differs || c[i].d_end != e[i].d_end;
  }
  EXPECT_TRUE(differs);
}

// A policy that accepts small batches only: the evaluator must give the same outcomes.
class SmallBatchScripted final : public BatchPolicy {
 public:
  std::string name() const override { return "scripted-3"; }
  uint32_t max_batch() const override { return 3; }
  void act(uint32_t n, const uint8_t* const* f, const sf::sim::Info* const* info, sf::Pcg32* r, uint32_t* a) override {
    ASSERT_LE(n, 3u);
    inner.act(n, f, info, r, a);
  }
  ScriptedPolicy inner;
};

TEST(Evaluator, BatchingDoesNotChangeOutcomes) {
  sf::Pcg32 rng(8);
  const std::vector<Config> configs = sf::sim::sample_configs(sf::sim::Task::kSecondary, 8, rng);
  ScriptedPolicy whole;
  SmallBatchScripted small;
  const auto a = run_result(whole, configs, 3, 0.05f), b = run_result(small, configs, 3, 0.05f);
  for (size_t i = 0; i < configs.size(); ++i) {
    EXPECT_EQ(a[i].steps, b[i].steps) << i;
    EXPECT_EQ(a[i].d_end, b[i].d_end) << i;
  }
}

TEST(Evaluator, SummarySplitsByBlockedAtStart) {
  std::vector<EpisodeOutcome> o(4);
  o[0].blocked = true, o[0].path_pct = 50, o[0].steps = 200, o[0].stuck = true;
  o[1].blocked = true, o[1].path_pct = 100, o[1].reached = true, o[1].steps = 40;
  o[2].path_pct = 100, o[2].reached = true, o[2].steps = 20;
  o[3].path_pct = 10, o[3].steps = 200;
  const ResultSummary s = summarize(o, 9);
  EXPECT_EQ(s.count[0], 4u);
  EXPECT_EQ(s.count[1], 2u);
  EXPECT_EQ(s.count[2], 2u);
  EXPECT_DOUBLE_EQ(s.path_pct[0], 65.0);
  EXPECT_DOUBLE_EQ(s.path_pct[1], 75.0);
  EXPECT_DOUBLE_EQ(s.path_pct[2], 55.0);
  EXPECT_DOUBLE_EQ(s.success_pct[0], 50.0);
  EXPECT_DOUBLE_EQ(s.stuck_pct[1], 50.0);
  EXPECT_DOUBLE_EQ(s.stuck_pct[2], 0.0);
  EXPECT_DOUBLE_EQ(s.length[2], 110.0);
  const Stat st = stat_of({s, summarize({o[0]}, 1)}, [](const ResultSummary& r) { return r.path_pct[0]; });
  EXPECT_DOUBLE_EQ(st.mean, 57.5);
  EXPECT_NEAR(st.std, std::sqrt(2 * 7.5 * 7.5), 1e-12);
}

// The evaluation's ETA: the mean time per result so far times the results left, unknown
// before the first; and evaluate_policy counts every validation and test result it computes.
TEST(EvaluationMeter, PricesTheResultsLeftAtTheMeanSoFar) {
  EvaluationMeter meter(20);
  EXPECT_LT(meter.remaining_s(30.0), 0.0);
  EXPECT_EQ(meter.eta(), "?");
  for (int i = 0; i < 5; ++i) meter.add_result();
  EXPECT_DOUBLE_EQ(meter.remaining_s(50.0), 150.0);  // 10 s per result, 15 left
  for (int i = 0; i < 15; ++i) meter.add_result();
  EXPECT_DOUBLE_EQ(meter.remaining_s(200.0), 0.0);
  meter.add_result();  // more than announced: nothing is left, never a negative estimate
  EXPECT_DOUBLE_EQ(meter.remaining_s(210.0), 0.0);

  sf::Pcg32 rng(8);
  const std::vector<Config> validation = sf::sim::sample_configs(sf::sim::Task::kSecondary, 3, rng);
  const std::vector<Config> test = sf::sim::sample_configs(sf::sim::Task::kSecondary, 3, rng);
  ProtocolSettings settings;
  settings.validation_results = 2;
  settings.test_results = 3;
  ScriptedPolicy scripted;
  EvaluationMeter two_policies(2 * (settings.validation_results + settings.test_results));
  evaluate_policy(scripted, validation, test, settings, nullptr, "", &two_policies);
  EXPECT_DOUBLE_EQ(two_policies.remaining_s(60.0), 60.0);  // 5 of 10 in 60 s: 5 left at 12 s
  evaluate_policy(scripted, validation, test, settings, nullptr, "", &two_policies);
  EXPECT_DOUBLE_EQ(two_policies.remaining_s(120.0), 0.0);
}

}  // namespace
