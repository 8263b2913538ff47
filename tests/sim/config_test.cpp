#include "slowfeat/sim/config.h"

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "slowfeat/sim/config_sampler.h"
#include "slowfeat/sim/geometry.h"
#include "hand_made_config.h"

namespace {

using namespace sf::sim;

Config base_config() { return hand_made_primary_config(); }

// Expects validate_config to reject `c` with a message containing `field`.
void expect_rejected(const Config& c, const std::string& field) {
  try {
    validate_config(c, "cfg");
    ADD_FAILURE() << "accepted a config with a bad " << field;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("cfg." + field), std::string::npos) << e.what();
  }
}

TEST(Config, HandMadeConfigIsValid) { EXPECT_NO_THROW(validate_config(base_config())); }

TEST(Config, RejectsInvalidConfigurationsNamingTheField) {
  Config c = base_config();
  c.goal = {0.39, 0.0};  // disc leaves the table
  expect_rejected(c, "goal");
  c = base_config();
  c.tip_start = {0.0, 0.10};  // inside the obstacle
  expect_rejected(c, "tip_start");
  c = base_config();
  c.obstacle_position = {0.0, 0.45};  // sticks out of the table
  expect_rejected(c, "obstacle_position");
  c = base_config();
  c.obstacle_position = {0.0, 0.40};  // inside (top at 0.44), but too close to the edge
  expect_rejected(c, "obstacle_position");
  c = base_config();
  c.goal = {-0.05, 0.0};  // 25 cm from the start
  expect_rejected(c, "goal");
  c = base_config();
  c.distractor_position[1] = c.distractor_position[0] + Vec2{0.03, 0.0};  // overlap
  expect_rejected(c, "distractor_position[1]");
  c = base_config();
  c.distractor_position[2] = {0.05, 0.15};  // on the obstacle
  expect_rejected(c, "distractor_position[2]");
  c = base_config();
  c.distractor_velocity[0] = {0.0, 0.0};
  expect_rejected(c, "distractor_velocity[0]");
  c = base_config();
  c.tip_start.x = std::nan("");
  expect_rejected(c, "tip_start");
  c = base_config();
  c.task = static_cast<Task>(7);
  expect_rejected(c, "task");
}

TEST(Config, LimitsAreThoseOfTheTrueTipDisc) {
  // The obstacle (top face 4 cm above its centroid) may come within kObstacleEdgeGap = 7 cm
  // of an edge, not closer.
  Config c = base_config();
  c.obstacle_position = {0.0, kTableHalfY - 0.04 - 0.075};
  EXPECT_NO_THROW(validate_config(c));
  c.obstacle_position = {0.0, kTableHalfY - 0.04 - 0.065};
  expect_rejected(c, "obstacle_position");
  // The goal marker may touch the obstacle (lower face y = 0.11) or an edge, not overlap them.
  c = base_config();
  c.goal = {0.0, 0.11 - kGoalRadius - 1e-6};
  EXPECT_NO_THROW(validate_config(c));
  c.goal.y += 2e-6;
  expect_rejected(c, "goal");
  c.goal = {kTableHalfX - kGoalRadius, -kTableHalfY + kGoalRadius};
  EXPECT_NO_THROW(validate_config(c));
  // The tip may start 1 mm from the obstacle, not on it.
  c = base_config();
  c.tip_start = {-0.05, 0.11 - kTipRadius - 0.001};
  EXPECT_NO_THROW(validate_config(c));
  c.tip_start.y += 0.002;
  expect_rejected(c, "tip_start");
}

TEST(Config, JsonRoundTripIsExactAndBadJsonNamesTheField) {
  sf::Pcg32 rng(5);
  const std::vector<Config> configs = sample_configs(Task::kSecondary, 6, rng);
  Task t = Task::kPrimary;
  const std::vector<Config> back = configs_from_json(configs_to_json(Task::kSecondary, configs), "f", &t);
  EXPECT_EQ(t, Task::kSecondary);
  ASSERT_EQ(back.size(), configs.size());
  for (size_t i = 0; i < configs.size(); ++i) EXPECT_TRUE(back[i] == configs[i]) << i;

  std::string text = config_to_json(base_config());
  EXPECT_TRUE(config_from_json(text, "x") == base_config());
  auto expect_json_error = [](const std::string& json, const std::string& needle) {
    try {
      config_from_json(json, "file.json");
      ADD_FAILURE() << "accepted " << json;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  std::string bad_task = text;
  bad_task.replace(bad_task.find("\"primary\""), 9, "\"tertiary\"");
  expect_json_error(bad_task, "file.json.task: unknown task 'tertiary'");
  std::string no_goal = text;
  no_goal.replace(no_goal.find("\"goal\""), 6, "\"gaol\"");
  expect_json_error(no_goal, "file.json.goal: missing");
  std::string overlapping = text;
  overlapping.replace(overlapping.find("\"tip_start\""), 11, "\"tip_start\": [0.0, 0.15], \"x\"");
  expect_json_error(overlapping, "file.json.tip_start");
  expect_json_error("{not json", "file.json: not valid JSON");
  EXPECT_THROW(configs_from_json("{\"format\": \"other\"}", "f", nullptr), std::invalid_argument);
}

TEST(ConfigSampler, MeetsConstraintsAndHalfAreBlocked) {
  for (Task task : {Task::kPrimary, Task::kSecondary}) {
    sf::Pcg32 rng(11);
    const std::vector<Config> configs = sample_configs(task, 60, rng);
    int blocked = 0;
    for (size_t i = 0; i < configs.size(); ++i) {
      const Config& c = configs[i];
      EXPECT_NO_THROW(validate_config(c));
      EXPECT_GE(distance(c.tip_start, c.goal), 0.30);
      EXPECT_EQ(start_path_blocked(c), i % 2 == 0);
      blocked += start_path_blocked(c) ? 1 : 0;
      for (const Vec2& v : c.distractor_velocity) EXPECT_NEAR(norm(v), kDistractorStep, 1e-12);
    }
    EXPECT_EQ(blocked, 30);
  }
}

TEST(ConfigSampler, DeterministicAndSetsDisjoint) {
  const ConfigSets a = sample_config_sets(Task::kSecondary, 99, 50, 100, 100);
  const ConfigSets b = sample_config_sets(Task::kSecondary, 99, 50, 100, 100);
  ASSERT_EQ(a.train.size(), 50u);
  ASSERT_EQ(a.validation.size(), 100u);
  ASSERT_EQ(a.test.size(), 100u);
  for (size_t i = 0; i < a.test.size(); ++i) EXPECT_TRUE(a.test[i] == b.test[i]);
  for (const Config& v : a.validation) {
    for (const Config& t : a.train) EXPECT_FALSE(v.tip_start == t.tip_start || v.goal == t.goal);
    for (const Config& t : a.test) EXPECT_FALSE(v.tip_start == t.tip_start || v.goal == t.goal);
  }
  const ConfigSets c = sample_config_sets(Task::kSecondary, 100, 50, 1, 1);
  EXPECT_FALSE(c.train[0] == a.train[0]);
  // The training set of N = 20 is the start of the N = 50 set (one stream per split).
  const ConfigSets d = sample_config_sets(Task::kSecondary, 99, 20, 1, 1);
  for (size_t i = 0; i < 20; ++i) EXPECT_TRUE(d.train[i] == a.train[i]);
}

}  // namespace
