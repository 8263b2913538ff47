// The on-device learner (rl/slow_feature_learner.h, rl/feature_dqn.h) on a task it must solve:
// a 7-cell corridor whose "backbone hidden layer" is an int8 code of the position and of the
// goal side (as a frozen network's hidden layer would carry them), explored by a uniformly
// random behaviour policy. IncSFA has to find the slow directions (the goal side is constant in
// an episode, the position changes by one cell per step) and the head has to learn, off-policy
// from the ring, to walk toward the goal. Also: the head's arithmetic against a hand-computed
// step, argument checks and no heap after init.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "alloc_counter.h"
#include "slowfeat/core/rng.h"
#include "slowfeat/rl/feature_dqn.h"
#include "slowfeat/rl/slow_feature_learner.h"

namespace sf {
namespace rl {
namespace {

constexpr int kCells = 7;
constexpr uint32_t kD = 16;

// int8 code of (position, goal): one unit per cell (a bump around the position), the goal side
// on two units, a constant unit, the rest silent, zero point -128 (after a ReLU).
void encode(int pos, int goal, int8_t* h) {
  for (uint32_t i = 0; i < kD; ++i) h[i] = -128;
  for (int c = 0; c < kCells; ++c) {
    const int d = c > pos ? c - pos : pos - c;
    h[c] = static_cast<int8_t>(-128 + (d == 0 ? 200 : d == 1 ? 60 : 0));
  }
  h[8] = static_cast<int8_t>(goal == 0 ? 100 : -128);
  h[9] = static_cast<int8_t>(goal == 0 ? -128 : 100);
  h[10] = 0;
}

SlowFeatureLearnerConfig corridor_config() {
  SlowFeatureLearnerConfig c;
  c.state_dim = kD;
  c.state_quant = quant::ActQuant{1.0f / 32.0f, -128};
  c.incsfa.input_dim = kD;
  c.incsfa.output_dim = 6;
  // The code above spans 7 directions (7 position bumps, centred: 6; the goal pair: 1); the
  // other 9 units are constant. IncSFA must whiten at most that many: a CCIPCA component of a
  // zero-variance direction has lambda ~ 0, 1/sqrt(lambda) blows its rounding noise up, and
  // that noise has no derivative, so MCA takes it as the slowest "feature". With
  // whitening_dim 10 all six features were one such direction at |y| ~ 60 and the head
  // learned 3 of 10 states; with 7 the features are unit-variance and the goal side is the
  // first one.
  c.incsfa.whitening_dim = 7;
  c.head.features = 6;
  c.head.hidden = 32;
  c.head.actions = 3;  // left, right, stay
  c.head.batch = 8;    // the controller's default (controller_main.cpp SF_LEARNER_BATCH)
  c.head.gamma = 0.9f;
  c.head.target_update_every = 100;
  c.replay_capacity = 2000;
  c.train_every = 1;
  c.learning_starts = 1500;
  c.snapshot_every = 250;
  return c;
}

// Learns from `seed`'s random walk; returns how many of the 10 non-terminal states the greedy
// head walks toward the goal.
int corridor_states_right(uint64_t seed, const SlowFeatureLearnerConfig& cfg = corridor_config(),
                          float* feature_max_out = nullptr, uint32_t* rank_out = nullptr) {
  std::vector<uint64_t> mem(SlowFeatureLearner::arena_bytes(cfg) / 8 + 1);
  Arena arena(mem.data(), mem.size() * 8);
  SlowFeatureLearner learner;
  Pcg32 init(1 + 10 * seed), rng(2 + 10 * seed), env(3 + 10 * seed), act(4 + 10 * seed);
  EXPECT_TRUE(learner.init(cfg, arena, init, rng, act).is_ok());
  EXPECT_LE(arena.high_water(), SlowFeatureLearner::arena_bytes(cfg));
  int8_t h[kD];
  for (int episode = 0; episode < 1500; ++episode) {
    int pos = 1 + static_cast<int>(env.below(5));
    const int goal = env.below(2) ? 0 : kCells - 1;
    encode(pos, goal, h);
    EXPECT_TRUE(learner.begin_episode(h).is_ok());
    for (int t = 0; t < 12; ++t) {
      const uint32_t a = env.below(3);
      if (a == 0 && pos > 0) --pos;
      if (a == 1 && pos < kCells - 1) ++pos;
      const bool term = pos == goal;
      encode(pos, goal, h);
      EXPECT_TRUE(learner.observe(a, term ? 1.0f : -0.05f, h, term, term || t == 11).is_ok());
      if (term) break;
    }
  }
  EXPECT_TRUE(learner.has_snapshot());
  EXPECT_GT(learner.head().grad_steps(), 1000u);
  // Greedy action in every non-terminal state: toward the goal. The features are whitened
  // (unit variance over the walk): a feature far outside that is amplified noise.
  int right = 0;
  float feature_max = 0.0f;
  for (int goal : {0, kCells - 1})
    for (int pos = 1; pos < kCells - 1; ++pos) {
      encode(pos, goal, h);
      float f[6];
      learner.features(h, f);
      for (float v : f) feature_max = std::fmax(feature_max, std::fabs(v));
      const uint32_t a = learner.greedy(h);
      right += (goal == 0 && a == 0) || (goal == kCells - 1 && a == 1);
    }
  std::printf("corridor seed %llu: %d of 10 states walk toward the goal after %llu gradient steps (loss %.4f)\n",
              static_cast<unsigned long long>(seed), right, static_cast<unsigned long long>(learner.head().grad_steps()),
              learner.head().last_loss());
  if (feature_max_out) {
    *feature_max_out = feature_max;
  } else {
    EXPECT_LT(feature_max, 4.0f) << "slow features of seed " << seed << " are not unit-scale";
  }
  if (rank_out) *rank_out = learner.incsfa().whitening_rank();
  return right;
}

// Five seeds (environment, replay sampling and initialisation all change), each allowed one
// state wrong: by hand, seeds 0..19 gave 10/10 in 17 and 9/10 in 3 at batch 8.
TEST(SlowFeatureLearner, LearnsToWalkTowardTheGoalFromRandomBehaviour) {
  for (uint64_t seed = 0; seed < 5; ++seed) EXPECT_GE(corridor_states_right(seed), 9) << "seed " << seed;
}

// IncSFA chooses its whitening rank from the spectrum it measures (incsfa.h): with room for 10
// components on a code that varies in 7 directions, the 3 empty ones are dropped and the head
// learns as with whitening_dim 7. The control: with the rank threshold off, the empty
// components are whitened, their amplified rounding noise becomes the "slowest" features
// (far from unit scale) and learning fails on most seeds (3 of 10 states before the choice
// existed).
TEST(SlowFeatureLearner, WhiteningRankFollowsTheMeasuredSpectrum) {
  SlowFeatureLearnerConfig cfg = corridor_config();
  cfg.incsfa.whitening_dim = 10;
  for (uint64_t seed = 0; seed < 3; ++seed) {
    float feature_max = 0.0f;
    uint32_t rank = 0;
    EXPECT_GE(corridor_states_right(seed, cfg, &feature_max, &rank), 9) << "seed " << seed;
    EXPECT_EQ(rank, 7u) << "seed " << seed;
    EXPECT_LT(feature_max, 4.0f) << "seed " << seed;
  }
  cfg.incsfa.rank_threshold = 0.0f;
  float feature_max = 0.0f;
  uint32_t rank = 0;
  (void)corridor_states_right(0, cfg, &feature_max, &rank);
  EXPECT_EQ(rank, 10u);
  EXPECT_GT(feature_max, 4.0f) << "without the rank choice the empty components should blow up";
}

// The greedy policy saved as a blob and loaded into another learner acts the same; a blob of
// another shape or a damaged one is refused and leaves the learner as it was.
TEST(SlowFeatureLearner, SavedPolicyActsTheSame) {
  const SlowFeatureLearnerConfig cfg = corridor_config();
  std::vector<uint64_t> mem_a(SlowFeatureLearner::arena_bytes(cfg) / 8 + 1), mem_b(mem_a.size());
  Arena arena_a(mem_a.data(), mem_a.size() * 8), arena_b(mem_b.data(), mem_b.size() * 8);
  SlowFeatureLearner a, b;
  Pcg32 init_a(1), init_b(9), rng(2), act(3), env(4);
  ASSERT_TRUE(a.init(cfg, arena_a, init_a, rng, act).is_ok());
  ASSERT_TRUE(b.init(cfg, arena_b, init_b, rng, act).is_ok());
  std::vector<uint8_t> blob(SlowFeatureLearner::policy_blob_bytes(cfg));
  EXPECT_EQ(a.save_policy(Span<uint8_t>(blob.data(), blob.size())).status().code(), StatusCode::kInvalidArgument);
  int8_t h[kD];
  encode(3, 0, h);
  ASSERT_TRUE(a.begin_episode(h).is_ok());
  for (int t = 0; t < 2000; ++t) {
    const int pos = 1 + static_cast<int>(env.below(5));
    encode(pos, t % 2 ? 0 : kCells - 1, h);
    ASSERT_TRUE(a.observe(a.act(h), pos == 3 ? 1.0f : 0.0f, h, false, t % 50 == 49).is_ok());
    if (t % 50 == 49) {
      ASSERT_TRUE(a.begin_episode(h).is_ok());
    }
  }
  Result<size_t> n = a.save_policy(Span<uint8_t>(blob.data(), blob.size()));
  ASSERT_TRUE(n.is_ok());
  EXPECT_EQ(n.value(), blob.size());
  ASSERT_TRUE(b.load_policy(Span<const uint8_t>(blob.data(), blob.size())).is_ok());
  for (int goal : {0, kCells - 1})
    for (int pos = 0; pos < kCells; ++pos) {
      encode(pos, goal, h);
      float qa[3], qb[3];
      EXPECT_EQ(a.greedy(h, qa), b.greedy(h, qb));
      for (int i = 0; i < 3; ++i) EXPECT_EQ(qa[i], qb[i]);
    }
  SlowFeatureLearnerConfig other = cfg;
  other.head.hidden = 16;
  std::vector<uint64_t> mem_c(SlowFeatureLearner::arena_bytes(other) / 8 + 1);
  Arena arena_c(mem_c.data(), mem_c.size() * 8);
  SlowFeatureLearner c;
  ASSERT_TRUE(c.init(other, arena_c, init_b, rng, act).is_ok());
  EXPECT_EQ(c.load_policy(Span<const uint8_t>(blob.data(), blob.size())).code(), StatusCode::kShapeMismatch);
  EXPECT_FALSE(c.has_snapshot());
  blob[blob.size() / 2] ^= 0x40;
  EXPECT_EQ(b.load_policy(Span<const uint8_t>(blob.data(), blob.size())).code(), StatusCode::kCorrupt);
}

TEST(SlowFeatureLearner, NoHeapAfterInitAndArgumentChecks) {
  const SlowFeatureLearnerConfig cfg = corridor_config();
  std::vector<uint64_t> mem(SlowFeatureLearner::arena_bytes(cfg) / 8 + 1);
  Arena arena(mem.data(), mem.size() * 8);
  SlowFeatureLearner learner;
  Pcg32 init(1), rng(2), act(3);
  int8_t h[kD];
  encode(3, 0, h);
  EXPECT_FALSE(learner.begin_episode(h).is_ok());  // before init
  SlowFeatureLearnerConfig bad = cfg;
  bad.incsfa.output_dim = 5;
  EXPECT_EQ(learner.init(bad, arena, init, rng, act).code(), StatusCode::kInvalidArgument);
  arena.reset();
  ASSERT_TRUE(learner.init(cfg, arena, init, rng, act).is_ok());
  test::AllocationScope scope;
  ASSERT_TRUE(learner.begin_episode(h).is_ok());
  for (int t = 0; t < 2000; ++t) {
    encode(1 + t % 5, 0, h);
    ASSERT_TRUE(learner.observe(static_cast<uint32_t>(t % 3), 0.0f, h, false, false).is_ok());
  }
  (void)learner.greedy(h);
  EXPECT_EQ(scope.allocations(), 0u);
  EXPECT_EQ(learner.observe(7, 0.0f, h, false, false).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(learner.observe(0, std::nanf(""), h, false, false).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(learner.observe(0, 0.0f, nullptr, false, false).code(), StatusCode::kInvalidArgument);
}

TEST(FeatureDqn, OneStepMatchesHandComputedLinearHead) {
  // A linear head (H = 0), one action, batch 1, plain SGD-like first Adam step: the update
  // direction is -sign(gradient) * lr (Adam's first step), the loss is Huber of the TD error.
  FeatureDqnConfig c;
  c.features = 2;
  c.hidden = 0;
  c.actions = 2;
  c.batch = 1;
  c.gamma = 0.5f;
  c.grad_clip_norm = 0.0f;
  std::vector<uint64_t> mem(FeatureDqn::arena_bytes(c) / 8 + 1);
  Arena arena(mem.data(), mem.size() * 8);
  FeatureDqn q;
  Pcg32 init(5);
  ASSERT_TRUE(q.init(c, arena, init).is_ok());
  const float* w = q.online();  // W [2][2], b [2]
  const float s[2] = {1.0f, 2.0f}, s2[2] = {0.5f, -1.0f};
  const uint32_t a[1] = {1};
  const float r[1] = {0.25f}, nd[1] = {1.0f};
  const float q_sa = w[2] * s[0] + w[3] * s[1] + w[5];
  const float q2_0 = w[0] * s2[0] + w[1] * s2[1] + w[4], q2_1 = w[2] * s2[0] + w[3] * s2[1] + w[5];
  const float y = r[0] + 0.5f * std::fmax(q2_0, q2_1);
  const float e = q_sa - y;
  const float expect_loss = std::fabs(e) < 1.0f ? 0.5f * e * e : std::fabs(e) - 0.5f;
  const std::vector<float> before(w, w + 6);
  EXPECT_NEAR(q.train_batch(s, a, r, nd, s2), expect_loss, 1e-6f);
  const float lr = c.adam.lr;
  const float sign = e > 0 ? 1.0f : -1.0f;
  EXPECT_NEAR(w[2], before[2] - lr * sign, 1e-6f);
  EXPECT_NEAR(w[3], before[3] - lr * sign, 1e-6f);
  EXPECT_NEAR(w[5], before[5] - lr * sign, 1e-6f);
  EXPECT_FLOAT_EQ(w[0], before[0]);  // the other action's row has zero gradient
}

}  // namespace
}  // namespace rl
}  // namespace sf
