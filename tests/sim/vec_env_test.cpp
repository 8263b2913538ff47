#include "slowfeat/sim/vec_env.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <map>
#include <stdexcept>
#include <vector>

#include "slowfeat/core/rng.h"
#include "slowfeat/host/thread_pool.h"
#include "slowfeat/sim/config_sampler.h"
#include "slowfeat/sim/episode_source.h"
#include "hand_made_config.h"

namespace {

using namespace sf::sim;

// What one environment of a VecEnv showed during one episode: the actions that moved it and
// every frame and reward from the reset frame on.
struct Recorded {
  std::vector<int> actions;
  std::vector<std::vector<uint8_t>> frames;
  std::vector<double> rewards;
};

std::vector<uint8_t> frame_of(const VecBatch& b, size_t i) {
  return std::vector<uint8_t>(b.frames.begin() + static_cast<std::ptrdiff_t>(i * kFrameBytes),
                              b.frames.begin() + static_cast<std::ptrdiff_t>((i + 1) * kFrameBytes));
}

TEST(EpisodeSource, CyclesAListAndCountsSeeds) {
  const std::vector<Config> list = {hand_made_primary_config(), [] {
                                      Config c = hand_made_primary_config();
                                      c.distractor_colour_seed = 7;
                                      return c;
                                    }()};
  EpisodeSource s(Task::kPrimary, list, 100);
  for (uint64_t e = 0; e < 5; ++e) {
    const Episode ep = s.next();
    EXPECT_EQ(ep.index, e);
    EXPECT_EQ(ep.seed, 100 + e);
    EXPECT_EQ(ep.config, list[e % 2]);
  }
  s.restart(9);
  const Episode ep = s.next();
  EXPECT_EQ(ep.index, 0u);
  EXPECT_EQ(ep.seed, 9u);
  EXPECT_EQ(ep.config, list[0]);
}

TEST(EpisodeSource, SampledEpisodesAreTheSamplerStream) {
  sf::Pcg32 rng(5);
  const std::vector<Config> expected = sample_configs(Task::kSecondary, 4, rng);
  EpisodeSource s(Task::kSecondary, {}, 5);
  for (size_t e = 0; e < 4; ++e) EXPECT_EQ(s.next().config, expected[e]) << e;
  s.restart(5);
  EXPECT_EQ(s.next().config, expected[0]);
}

TEST(EpisodeSource, RejectsAConfigurationOfTheOtherTask) {
  EXPECT_THROW(EpisodeSource(Task::kSecondary, {hand_made_primary_config()}, 0), std::invalid_argument);
  Config bad = hand_made_primary_config();
  bad.goal = {0.9, 0.0};  // off the table
  try {
    EpisodeSource(Task::kPrimary, {hand_made_primary_config(), bad}, 0);
    FAIL() << "an invalid configuration was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("configs[1].goal"), std::string::npos) << e.what();
  }
}

// Every episode a VecEnv plays (with autoreset in between) is, frame for frame and reward for
// reward, the single Env's episode of the same index from the same source.
TEST(VecEnv, EpisodesAreTheSingleEnvEpisodesOfTheSameIndex) {
  const size_t n = 3;
  VecEnv vec(n, EpisodeSource(Task::kPrimary, {}, 11));
  vec.reset();
  std::map<int64_t, Recorded> seen;
  auto record_frames = [&] {
    for (size_t i = 0; i < n; ++i) {
      Recorded& r = seen[vec.batch().episode[i]];
      r.frames.push_back(frame_of(vec.batch(), i));
      r.rewards.push_back(vec.batch().reward[i]);
    }
  };
  for (size_t i = 0; i < n; ++i) EXPECT_EQ(vec.batch().episode[i], static_cast<int64_t>(i));
  record_frames();
  sf::Pcg32 policy(3);
  std::vector<int> actions(n);
  std::vector<uint8_t> ended(n, 0);
  // 230 steps: every episode ends by truncation at 200 steps at the latest, so each
  // environment autoresets at least once.
  for (int t = 0; t < 230; ++t) {
    for (size_t i = 0; i < n; ++i) {
      actions[i] = static_cast<int>(policy.below(kNumActions));
      if (!ended[i]) seen[vec.batch().episode[i]].actions.push_back(actions[i]);
    }
    vec.step(actions.data());
    record_frames();
    for (size_t i = 0; i < n; ++i) ended[i] = vec.batch().terminated[i] || vec.batch().truncated[i];
  }
  ASSERT_GT(seen.size(), n);
  EpisodeSource reference(Task::kPrimary, {}, 11);
  Env env;
  for (const auto& [index, rec] : seen) {
    Episode e = reference.next();
    ASSERT_EQ(static_cast<int64_t>(e.index), index);
    const ResetResult start = env.reset(e.config, e.seed);
    ASSERT_EQ(std::vector<uint8_t>(start.obs.begin(), start.obs.end()), rec.frames[0]) << "episode " << index;
    EXPECT_EQ(rec.rewards[0], 0.0);
    for (size_t k = 0; k < rec.actions.size(); ++k) {
      const StepResult r = env.step(rec.actions[k]);
      ASSERT_EQ(std::vector<uint8_t>(r.obs.begin(), r.obs.end()), rec.frames[k + 1]) << "episode " << index << " step " << k;
      ASSERT_EQ(r.reward, rec.rewards[k + 1]) << "episode " << index << " step " << k;
    }
  }
}

TEST(VecEnv, TwoWorkersGiveTheSameBatchesAsOne) {
  const size_t n = 5;
  sf::host::ThreadPool pool(2);
  VecEnv serial(n, EpisodeSource(Task::kSecondary, {}, 4));
  VecEnv parallel(n, EpisodeSource(Task::kSecondary, {}, 4), &pool);
  serial.reset();
  parallel.reset();
  sf::Pcg32 policy(8);
  std::vector<int> actions(n);
  for (int t = 0; t < 220; ++t) {
    for (int& a : actions) a = static_cast<int>(policy.below(kNumActions));
    serial.step(actions.data());
    parallel.step(actions.data());
    const VecBatch &a = serial.batch(), &b = parallel.batch();
    ASSERT_EQ(a.frames, b.frames) << t;
    ASSERT_EQ(a.reward, b.reward) << t;
    ASSERT_EQ(a.episode, b.episode) << t;
    ASSERT_EQ(a.joints, b.joints) << t;
    ASSERT_EQ(a.distractors, b.distractors) << t;
    ASSERT_EQ(a.terminated, b.terminated) << t;
    ASSERT_EQ(a.truncated, b.truncated) << t;
  }
}

// The hand-made configuration reaches its goal after 28 steps of action 0 (+x): the 29th
// step starts the next episode (Gymnasium's next-step autoreset) and ignores the action.
TEST(VecEnv, NextStepAutoresetStartsTheNextEpisode) {
  const size_t n = 2;
  VecEnv vec(n, EpisodeSource(Task::kPrimary, {hand_made_primary_config()}, 0));
  vec.reset();
  const std::vector<uint8_t> first = frame_of(vec.batch(), 0);
  const std::vector<int> forward(n, 0);
  for (int t = 1; t <= 28; ++t) {
    vec.step(forward.data());
    EXPECT_EQ(vec.batch().step[0], t);
  }
  EXPECT_EQ(vec.batch().terminated[0], 1);
  EXPECT_EQ(vec.batch().truncated[0], 0);
  EXPECT_EQ(vec.batch().reward[0], 10.0);
  const std::vector<int> other(n, 4);
  vec.step(other.data());
  for (size_t i = 0; i < n; ++i) {
    EXPECT_EQ(vec.batch().step[i], 0);
    EXPECT_EQ(vec.batch().reward[i], 0.0);
    EXPECT_EQ(vec.batch().terminated[i], 0);
    EXPECT_EQ(vec.batch().episode[i], static_cast<int64_t>(n + i));
  }
  // Same configuration, next seed: same tip and goal, other distractor colours.
  EXPECT_NEAR(vec.batch().tip[0], hand_made_primary_config().tip_start.x, 1e-6);
  EXPECT_NE(frame_of(vec.batch(), 0), first);
  vec.step(other.data());
  EXPECT_EQ(vec.batch().step[0], 1);
}

TEST(VecEnv, BadCallsThrowAndChangeNothing) {
  EXPECT_THROW(VecEnv(0, EpisodeSource(Task::kPrimary, {}, 0)), std::invalid_argument);
  VecEnv vec(2, EpisodeSource(Task::kPrimary, {}, 0));
  const std::vector<int> ok = {1, 2};
  EXPECT_THROW(vec.step(ok.data()), std::logic_error);
  vec.reset();
  vec.step(ok.data());
  const VecBatch before = vec.batch();
  const std::vector<int> bad = {1, 9};
  try {
    vec.step(bad.data());
    FAIL() << "action 9 was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "VecEnv::step: action 9 of environment 1 outside 0..8");
  }
  EXPECT_EQ(vec.batch().frames, before.frames);
  EXPECT_EQ(vec.batch().step, before.step);
  vec.step(ok.data());
  EXPECT_EQ(vec.batch().step[0], 2);
}

}  // namespace
