// Replay buffer, epsilon schedule, learner checkpoints, the two-task split, and a learning
// test on the pixel corridor (corridor.h).
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "corridor.h"
#include "nn_test_util.h"
#include "slowfeat/host/thread_pool.h"
#include "slowfeat/rl/dqn.h"

namespace {

using sf::rl::DqnAgent;
using sf::rl::DqnConfig;
using sf::rl::ReplayBuffer;
using sf::test::Corridor;

TEST(Replay, StoresEachFrameOnceAndLinksNextStates) {
  sf::test::OwnedArena mem(ReplayBuffer::arena_bytes(6, 1, 1));
  ReplayBuffer r;
  ASSERT_TRUE(r.init(6, 1, 1, mem.arena).is_ok());
  EXPECT_EQ(r.slots(), 7u);
  uint8_t f = 0;
  float e = 0.0f;
  // Episode A: frames 10, 11, 12 (terminated); episode B: frames 20, 21 (truncated, open).
  f = 10, e = 10.5f;
  r.begin_episode(&f, &e);
  f = 11, e = 11.5f;
  r.add_step(1, 0.5f, false, &f, &e);
  f = 12, e = 12.5f;
  r.add_step(2, 1.0f, true, &f, &e);
  f = 20, e = 20.5f;
  r.begin_episode(&f, &e);
  f = 21, e = 21.5f;
  r.add_step(3, -1.0f, false, &f, &e);
  EXPECT_EQ(r.size(), 3u);  // 5 frames stored for 3 transitions
  const sf::rl::Transition t0 = r.get(0), t1 = r.get(1), t3 = r.get(3);
  EXPECT_EQ(*t0.frame, 10);
  EXPECT_EQ(*t0.next_frame, 11);
  EXPECT_EQ(*t0.next_extra, 11.5f);
  EXPECT_FALSE(t0.terminated);
  EXPECT_EQ(*t1.next_frame, 12);
  EXPECT_TRUE(t1.terminated);
  EXPECT_EQ(t1.action, 2u);
  EXPECT_EQ(*t3.frame, 20);
  EXPECT_EQ(*t3.next_frame, 21);
  // Sampling only returns slots with a transition (never 2 = episode end, 4 = newest).
  sf::Pcg32 rng(3);
  int hits[7] = {};
  for (int i = 0; i < 3000; ++i) ++hits[r.sample_index(rng)];
  EXPECT_EQ(hits[2] + hits[4] + hits[5] + hits[6], 0);
  for (int s : {0, 1, 3}) EXPECT_NEAR(hits[s], 1000, 120);
  // Wrap around: 5 more steps overwrite the oldest slots and their transitions.
  for (uint8_t k = 0; k < 5; ++k) {
    f = static_cast<uint8_t>(30 + k);
    r.add_step(4, 0.0f, false, &f, &e);
  }
  EXPECT_EQ(r.size(), 6u);  // capacity
  for (int i = 0; i < 500; ++i) {
    const sf::rl::Transition t = r.get(r.sample_index(rng));
    EXPECT_TRUE(*t.next_frame == *t.frame + 1 || (*t.frame == 21 && *t.next_frame == 30)) << int(*t.frame);
  }
}

TEST(Replay, NStepReturnsStayInsideTheEpisode) {
  sf::test::OwnedArena mem(ReplayBuffer::arena_bytes(20, 1, 0));
  ReplayBuffer r;
  ASSERT_TRUE(r.init(20, 1, 0, mem.arena).is_ok());
  uint8_t f = 0;
  // Episode A (slots 0..3): rewards 1, 2, 4, terminated on the third step.
  r.begin_episode(&f, nullptr);
  r.add_step(0, 1.0f, false, &f, nullptr);
  r.add_step(0, 2.0f, false, &f, nullptr);
  r.add_step(0, 4.0f, true, &f, nullptr);
  // Episode B (slots 4..6): rewards 8, 16, truncated (no terminal flag), then episode C open.
  r.begin_episode(&f, nullptr);
  r.add_step(0, 8.0f, false, &f, nullptr);
  r.add_step(0, 16.0f, false, &f, nullptr);
  r.begin_episode(&f, nullptr);
  r.add_step(0, 32.0f, false, &f, nullptr);
  const float g = 0.5f;
  // One step: the classic target.
  ReplayBuffer::NStep n1 = r.n_step_return(0, 1, g);
  EXPECT_FLOAT_EQ(n1.ret, 1.0f);
  EXPECT_FLOAT_EQ(n1.discount, 0.5f);
  EXPECT_EQ(n1.last, 0u);
  // Three steps from slot 0 run into the termination: no bootstrap.
  ReplayBuffer::NStep a = r.n_step_return(0, 3, g);
  EXPECT_FLOAT_EQ(a.ret, 1.0f + 0.5f * 2.0f + 0.25f * 4.0f);
  EXPECT_FLOAT_EQ(a.discount, 0.0f);
  EXPECT_EQ(a.last, 2u);
  // Five steps from slot 1 stop at the termination too (never cross into episode B).
  ReplayBuffer::NStep b = r.n_step_return(1, 5, g);
  EXPECT_FLOAT_EQ(b.ret, 2.0f + 0.5f * 4.0f);
  EXPECT_FLOAT_EQ(b.discount, 0.0f);
  // A truncated episode bootstraps from its last stored state with gamma^m.
  ReplayBuffer::NStep c = r.n_step_return(4, 3, g);
  EXPECT_FLOAT_EQ(c.ret, 8.0f + 0.5f * 16.0f);
  EXPECT_FLOAT_EQ(c.discount, 0.25f);
  EXPECT_EQ(c.last, 5u);
  // The open episode stops at the newest stored step.
  ReplayBuffer::NStep d = r.n_step_return(7, 3, g);
  EXPECT_FLOAT_EQ(d.ret, 32.0f);
  EXPECT_FLOAT_EQ(d.discount, 0.5f);
  EXPECT_EQ(d.last, 7u);
}

TEST(Epsilon, LinearThenConstant) {
  const sf::rl::EpsilonSchedule e{1.0f, 0.05f, 100};
  EXPECT_FLOAT_EQ(e.at(0), 1.0f);
  EXPECT_FLOAT_EQ(e.at(50), 0.525f);
  EXPECT_FLOAT_EQ(e.at(100), 0.05f);
  EXPECT_FLOAT_EQ(e.at(100000), 0.05f);
}

// A smaller instance of the paper's architecture for the learning test (same layers and
// input; 4/8/8 channels, 32 hidden units).
constexpr sf::nn::CnnShape kTinyCnn{3, 64, 4, 8, 8, 32, 0, 9};

DqnConfig small_config() {
  DqnConfig c;
  c.replay_capacity = 4000;
  c.batch = 32;
  c.gamma = 0.9f;
  c.learning_starts = 300;
  c.train_every = 1;
  c.target_update_every = 200;
  c.epsilon_decay_steps = 1500;
  return c;
}

struct Learner {
  Learner(const sf::nn::CnnShape& s, const DqnConfig& c, uint64_t seed, sf::nn::ParallelFor* pool = nullptr)
      : mem(DqnAgent::arena_bytes(s, c)) {
    sf::Pcg32 init(seed), rng(seed + 1);
    EXPECT_TRUE(agent.init(s, c, mem.arena, init, rng, pool).is_ok());
    EXPECT_LE(mem.arena.used(), DqnAgent::arena_bytes(s, c));
  }
  sf::test::OwnedArena mem;
  DqnAgent agent;
};

// init() refuses `c` with kInvalidArgument and a message naming `field`.
void expect_init_refuses(const sf::nn::CnnShape& s, const DqnConfig& c, const char* field) {
  sf::test::OwnedArena mem(DqnAgent::arena_bytes(s, c));
  DqnAgent bad;
  sf::Pcg32 init(1), rng(2);
  const sf::Status st = bad.init(s, c, mem.arena, init, rng);
  EXPECT_EQ(st.code(), sf::StatusCode::kInvalidArgument);
  EXPECT_NE(std::string(st.message()).find(field), std::string::npos) << st.message();
}

// Runs `steps` environment steps of the training loop.
void run(DqnAgent& agent, Corridor& env, sf::Pcg32& env_rng, uint64_t steps, bool& in_episode) {
  for (uint64_t i = 0; i < steps; ++i) {
    if (!in_episode) {
      env.reset(env_rng);
      agent.begin_episode(env.frame(), nullptr);
      in_episode = true;
    }
    const uint32_t a = agent.act(env.frame(), nullptr);
    bool term, trunc;
    const float r = env.step(a, term, trunc);
    agent.observe(a, r, env.frame(), nullptr, term);
    if (term || trunc) in_episode = false;
  }
}

// Greedy return over every (start, goal) pair, and the optimum.
void evaluate(DqnAgent& agent, double& got, double& best, int& optimal_episodes) {
  got = best = 0.0;
  optimal_episodes = 0;
  for (int goal : {0, Corridor::kCells - 1})
    for (int start = 1; start <= 5; ++start) {
      Corridor env;
      env.reset_to(start, goal);
      const float opt = env.optimal_return();
      float ret = 0.0f;
      bool term = false, trunc = false;
      while (!term && !trunc) ret += env.step(agent.greedy(env.frame(), nullptr), term, trunc);
      got += ret;
      best += opt;
      if (ret >= opt - 1e-4f) ++optimal_episodes;
    }
}

TEST(Dqn, LearnsThePixelCorridor) {
  // The paper's architecture at 4/8/8 channels and 32 hidden units (kTinyCnn), 2,000
  // environment steps (850 gradient steps), seeded: about 3 s in Release, so it stays well
  // under a minute under ASan too. The stated return: the greedy policy is optimal from every
  // one of the 10 start/goal pairs (mean return 0.90 = the optimum). A policy blind to the
  // goal side cannot be optimal for both goals from one start (its best is 0.81: walk to the
  // nearer end, then to the other).
  const auto t0 = std::chrono::steady_clock::now();
  const sf::nn::CnnShape shape = kTinyCnn;
  DqnConfig cfg = small_config();
  cfg.train_every = 2;
  const uint64_t steps = 2000;
  Learner l(shape, cfg, 42);
  Corridor env;
  sf::Pcg32 env_rng(7);
  bool in_episode = false;
  run(l.agent, env, env_rng, steps, in_episode);
  double got, best;
  int optimal;
  evaluate(l.agent, got, best, optimal);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("corridor: greedy return %.3f of optimum %.3f, %d/10 optimal, %llu grad steps, %.1f s\n", got / 10,
              best / 10, optimal, static_cast<unsigned long long>(l.agent.grad_steps()), seconds);
  EXPECT_EQ(optimal, 10);
  EXPECT_GE(got, best - 1e-3);
}

std::vector<uint8_t> save(const DqnAgent& a, bool with_replay) {
  std::vector<uint8_t> blob(DqnAgent::state_blob_bytes(a.shape(), a.config(), with_replay));
  const sf::Result<size_t> n = a.save(sf::Span<uint8_t>(blob.data(), blob.size()), with_replay);
  EXPECT_TRUE(n.is_ok()) << n.status().message();
  blob.resize(n.is_ok() ? n.value() : 0);
  return blob;
}

TEST(Dqn, CheckpointResumesExactly) {
  DqnConfig c = small_config();
  c.learning_starts = 50;
  c.target_update_every = 37;
  c.replay_capacity = 300;
  const sf::nn::CnnShape s = kTinyCnn;
  Learner a(s, c, 5);
  Corridor env;
  sf::Pcg32 env_rng(9);
  bool in_ep = false;
  run(a.agent, env, env_rng, 120, in_ep);
  // Save mid-run (between episodes for the environment's sake: finish the current one).
  while (in_ep) run(a.agent, env, env_rng, 1, in_ep);
  const std::vector<uint8_t> blob = save(a.agent, true);
  const sf::Pcg32State env_state = env_rng.state();

  run(a.agent, env, env_rng, 80, in_ep);
  Learner b(s, c, 777);  // other weights, other RNG: everything must come from the blob
  ASSERT_TRUE(b.agent.load(sf::Span<const uint8_t>(blob.data(), blob.size())).is_ok());
  sf::Pcg32 env_rng2(0);
  env_rng2.set_state(env_state);
  bool in_ep2 = false;
  run(b.agent, env, env_rng2, 80, in_ep2);
  EXPECT_EQ(a.agent.env_steps(), b.agent.env_steps());
  EXPECT_EQ(a.agent.grad_steps(), b.agent.grad_steps());
  EXPECT_EQ(0, std::memcmp(a.agent.online(), b.agent.online(), s.param_bytes()));
  EXPECT_EQ(0, std::memcmp(a.agent.target(), b.agent.target(), s.param_bytes()));
  EXPECT_EQ(save(a.agent, true), save(b.agent, true));
}

TEST(Dqn, InitRefusesAMissingEpsilonSchedule) {
  DqnConfig c = small_config();
  c.epsilon_decay_steps = 0;  // the default: the run's length decides it
  sf::test::OwnedArena mem(DqnAgent::arena_bytes(kTinyCnn, c));
  DqnAgent agent;
  sf::Pcg32 init(1), rng(2);
  const sf::Status st = agent.init(kTinyCnn, c, mem.arena, init, rng);
  EXPECT_EQ(st.code(), sf::StatusCode::kInvalidArgument);
  EXPECT_NE(std::string(st.message()).find("epsilon_decay_steps"), std::string::npos) << st.message();
  EXPECT_EQ(DqnConfig().epsilon_decay_steps, 0u);
  c = small_config();
  c.n_step = 0;
  EXPECT_EQ(agent.init(kTinyCnn, c, mem.arena, init, rng).code(), sf::StatusCode::kInvalidArgument);
}

// Polyak targets: after every gradient step the target moves target_tau of the way to the
// online weights (and never jumps on the hard-copy schedule); target_tau 1 is a copy after
// every gradient step.
TEST(Dqn, SoftTargetFollowsTheOnlineWeights) {
  DqnConfig c = small_config();
  c.learning_starts = 40;
  c.replay_capacity = 300;
  c.target_update_every = 1;  // would copy every step if the hard schedule were still on
  c.target_tau = 0.25f;
  const sf::nn::CnnShape s = kTinyCnn;
  Learner l(s, c, 3);
  Corridor env;
  sf::Pcg32 env_rng(4);
  bool in_ep = false;
  run(l.agent, env, env_rng, 40, in_ep);  // the 40th step trains once, then soft-updates
  ASSERT_EQ(l.agent.grad_steps(), 1u);
  const size_t n = s.param_floats();
  std::vector<float> target(l.agent.target(), l.agent.target() + n);
  std::vector<float> online(l.agent.online(), l.agent.online() + n);
  EXPECT_NE(0, std::memcmp(target.data(), online.data(), s.param_bytes())) << "the target jumped to the online weights";
  run(l.agent, env, env_rng, 1, in_ep);  // one more gradient step
  ASSERT_EQ(l.agent.grad_steps(), 2u);
  size_t checked = 0;
  for (size_t i = 0; i < n; i += 97, ++checked)
    EXPECT_FLOAT_EQ(l.agent.target()[i], target[i] + 0.25f * (l.agent.online()[i] - target[i])) << i;
  EXPECT_GT(checked, 100u);

  c.target_tau = 1.0f;
  Learner copy(s, c, 3);
  run(copy.agent, env, env_rng, 45, in_ep);
  EXPECT_EQ(0, std::memcmp(copy.agent.target(), copy.agent.online(), s.param_bytes()));
  c.target_tau = 1.5f;
  expect_init_refuses(s, c, "target_tau");
}

// reward_scale multiplies what the replay stores (the learner's regression targets), and
// nothing else: a scale of 0.5 with twice the rewards stores the same bits and trains the
// same weights.
TEST(Dqn, RewardScaleScalesTheStoredRewards) {
  DqnConfig c = small_config();
  c.learning_starts = 30;
  c.replay_capacity = 300;
  const sf::nn::CnnShape s = kTinyCnn;
  DqnConfig half = c;
  half.reward_scale = 0.5f;
  Learner a(s, c, 8), b(s, half, 8);
  Corridor env_a, env_b;
  sf::Pcg32 rng_a(2), rng_b(2);
  bool in_a = false, in_b = false;
  for (int i = 0; i < 90; ++i) {
    if (!in_a) env_a.reset(rng_a), a.agent.begin_episode(env_a.frame(), nullptr), in_a = true;
    if (!in_b) env_b.reset(rng_b), b.agent.begin_episode(env_b.frame(), nullptr), in_b = true;
    const uint32_t aa = a.agent.act(env_a.frame(), nullptr), ab = b.agent.act(env_b.frame(), nullptr);
    ASSERT_EQ(aa, ab);
    bool ta, tra, tb, trb;
    const float ra = env_a.step(aa, ta, tra), rb = env_b.step(ab, tb, trb);
    a.agent.observe(aa, ra, env_a.frame(), nullptr, ta);
    b.agent.observe(ab, 2.0f * rb, env_b.frame(), nullptr, tb);
    if (ta || tra) in_a = false;
    if (tb || trb) in_b = false;
  }
  EXPECT_GT(a.agent.grad_steps(), 10u);
  EXPECT_EQ(0, std::memcmp(a.agent.online(), b.agent.online(), s.param_bytes()));
  half.reward_scale = 0.0f;
  expect_init_refuses(s, half, "reward_scale");
}

// Advantage learning keeps the greedy policy and widens the action gaps: on the corridor both
// learners become optimal from every start, and the gap between the greedy action's value and
// the runner-up's (at the fixed point 1 / (1 - alpha) = 4 times the plain one) is clearly
// wider. advantage_alpha outside [0, 1) is refused naming the field.
TEST(Dqn, AdvantageLearningWidensTheActionGapsAndKeepsTheGreedyPolicy) {
  const sf::nn::CnnShape s = kTinyCnn;
  auto mean_gap = [&](DqnAgent& agent) {
    double sum = 0.0;
    for (int goal : {0, Corridor::kCells - 1})
      for (int start = 1; start <= 5; ++start) {
        Corridor env;
        env.reset_to(start, goal);
        float q[9];
        agent.greedy(env.frame(), nullptr, q);
        std::sort(q, q + 9);
        sum += q[8] - q[7];
      }
    return sum / 10.0;
  };
  double gaps[2];
  const float alphas[2] = {0.0f, 0.75f};
  for (int i = 0; i < 2; ++i) {
    DqnConfig c = small_config();
    c.train_every = 2;
    c.advantage_alpha = alphas[i];
    Learner l(s, c, 42);
    Corridor env;
    sf::Pcg32 env_rng(7);
    bool in_episode = false;
    run(l.agent, env, env_rng, 2000, in_episode);
    double got, best;
    int optimal;
    evaluate(l.agent, got, best, optimal);
    EXPECT_EQ(optimal, 10) << "alpha " << alphas[i];
    gaps[i] = mean_gap(l.agent);
  }
  std::printf("mean action gap: plain %.4f, advantage learning (alpha 0.75) %.4f\n", gaps[0], gaps[1]);
  EXPECT_GT(gaps[1], 2.0 * gaps[0]);
  DqnConfig bad = small_config();
  bad.advantage_alpha = 1.0f;
  expect_init_refuses(s, bad, "advantage_alpha");
}

// Evaluating in the middle of a run (greedy and epsilon-greedy actions with the caller's
// generator) must leave the training run bit-identical.
TEST(Dqn, EvaluationLeavesTrainingBitIdentical) {
  DqnConfig c = small_config();
  c.learning_starts = 30;
  c.replay_capacity = 300;
  c.n_step = 3;
  const sf::nn::CnnShape s = kTinyCnn;
  Learner plain(s, c, 11), probed(s, c, 11);
  Corridor env_a, env_b;
  sf::Pcg32 rng_a(5), rng_b(5), eval_rng(99);
  bool in_a = false, in_b = false;
  int evaluated = 0;
  for (int chunk = 0; chunk < 6; ++chunk) {
    run(plain.agent, env_a, rng_a, 25, in_a);
    // Interleave evaluation with training in the middle of an episode.
    for (int i = 0; i < 3; ++i) {
      Corridor probe;
      probe.reset_to(1 + i, 0);
      (void)probed.agent.greedy(probe.frame(), nullptr);
      (void)probed.agent.act_eval(probe.frame(), nullptr, eval_rng);
      ++evaluated;
    }
    run(probed.agent, env_b, rng_b, 25, in_b);
  }
  EXPECT_EQ(evaluated, 18);
  EXPECT_GT(plain.agent.grad_steps(), 50u);
  EXPECT_EQ(save(plain.agent, true), save(probed.agent, true));
}

TEST(Dqn, LoadRejectsBadCheckpoints) {
  DqnConfig c = small_config();
  c.replay_capacity = 64;
  Learner a(sf::nn::kCompactCnn, c, 1);
  std::vector<uint8_t> blob = save(a.agent, false);
  std::vector<float> before(a.agent.online(), a.agent.online() + sf::nn::kCompactCnn.param_floats());
  std::vector<uint8_t> bad = blob;
  bad[bad.size() / 2] ^= 0x40;
  EXPECT_EQ(a.agent.load(sf::Span<const uint8_t>(bad.data(), bad.size())).code(), sf::StatusCode::kCorrupt);
  EXPECT_EQ(a.agent.load(sf::Span<const uint8_t>(blob.data(), blob.size() - 9)).code(), sf::StatusCode::kTruncated);
  std::vector<uint8_t> longer = blob;
  longer.push_back(0);  // a resume state with a byte appended
  EXPECT_EQ(a.agent.load(sf::Span<const uint8_t>(longer.data(), longer.size())).code(), sf::StatusCode::kCorrupt);
  Learner other(sf::nn::with_extra(sf::nn::kCompactCnn, 3), c, 1);
  EXPECT_EQ(other.agent.load(sf::Span<const uint8_t>(blob.data(), blob.size())).code(),
            sf::StatusCode::kShapeMismatch);
  // A checkpoint whose replay buffer has another capacity.
  DqnConfig bigger = c;
  bigger.replay_capacity = 65;
  Learner b(sf::nn::kCompactCnn, bigger, 9);
  const std::vector<uint8_t> with_replay = save(b.agent, true);
  EXPECT_EQ(a.agent.load(sf::Span<const uint8_t>(with_replay.data(), with_replay.size())).code(),
            sf::StatusCode::kShapeMismatch);
  EXPECT_EQ(0, std::memcmp(before.data(), a.agent.online(), before.size() * sizeof(float)));
  // An empty replay: train_step is a no-op, not a hang.
  EXPECT_EQ(a.agent.train_step(), 0.0f);
  EXPECT_EQ(a.agent.grad_steps(), 0u);
}

TEST(Dqn, TwoTasksAreDeterministicAndAgreeWithOne) {
  DqnConfig c = small_config();
  c.learning_starts = 40;
  c.replay_capacity = 200;
  c.double_dqn = true;
  const sf::nn::CnnShape s = kTinyCnn;
  sf::host::ThreadPool pool(2);
  std::vector<float> results[3];
  for (int run_i = 0; run_i < 3; ++run_i) {
    DqnConfig ci = c;
    ci.tasks = run_i < 2 ? 2 : 1;
    Learner l(s, ci, 3, &pool);
    Corridor env;
    sf::Pcg32 env_rng(4);
    bool in_ep = false;
    run(l.agent, env, env_rng, 60, in_ep);
    results[run_i].assign(l.agent.online(), l.agent.online() + s.param_floats());
  }
  EXPECT_EQ(0, std::memcmp(results[0].data(), results[1].data(), results[0].size() * sizeof(float)));
  // One and two tasks sum the batch in another order: equal up to float rounding, which Adam
  // can amplify for near-zero gradients, hence a loose norm-wise bound.
  EXPECT_LT(sf::test::rel_err(results[2].data(), results[0].data(), results[0].size()), 1e-3);
}

// fp32 forms fc1's weight gradient inside Adam (linear_adam.h) rather than in the block, fc1's
// rows shared out between the tasks: with one and with two tasks, both halves of fc1's rows
// move as far as conv3's weights do (Adam moves every weight by about lr per step whatever
// its gradient's scale). That the update uses every task's samples is checked by
// TwoTasksAreDeterministicAndAgreeWithOne.
TEST(Dqn, Fp32StepUpdatesFc1WithOneAndTwoTasks) {
  DqnConfig c = small_config();
  c.learning_starts = 40;
  c.replay_capacity = 200;
  const sf::nn::CnnShape s = kTinyCnn;
  sf::host::ThreadPool pool(2);
  for (uint32_t tasks : {1u, 2u}) {
    DqnConfig ci = c;
    ci.tasks = tasks;
    Learner l(s, ci, 3, &pool);
    const std::vector<float> w0(l.agent.online(), l.agent.online() + s.param_floats());
    Corridor env;
    sf::Pcg32 env_rng(4);
    bool in_ep = false;
    run(l.agent, env, env_rng, 60, in_ep);
    ASSERT_GT(l.agent.grad_steps(), 10u);
    EXPECT_TRUE(std::isfinite(l.agent.last_grad_norm()) && l.agent.last_grad_norm() > 0.0f);
    auto moved = [&](size_t o, size_t n) { return sf::test::rel_err(l.agent.online() + o, w0.data() + o, n); };
    const double conv3 = moved(s.tensor_offset(4), s.tensor_count(4));
    const size_t half = static_cast<size_t>(s.hidden / 2) * s.flat();
    for (size_t part = 0; part < 2; ++part)
      EXPECT_GT(moved(s.tensor_offset(6) + part * half, half), 0.3 * conv3) << tasks << " task(s), fc1 rows half " << part;
  }
}

// bf16 precision (slowfeat/nn/precision.h): the checkpoint records the precision, a bf16 run
// resumes bit for bit, the float32 state of a checkpoint resumes in either precision, and a
// split step stays deterministic. Skipped on hosts without AVX512-BF16.
TEST(Dqn, PrecisionRoundTripsThroughCheckpointsAndResumesAcross) {
  const sf::Status supported = sf::nn::precision_supported(sf::nn::Precision::kBf16);
  if (!supported.is_ok()) GTEST_SKIP() << supported.message();
  DqnConfig c16 = small_config();
  c16.learning_starts = 50;
  c16.target_update_every = 37;
  c16.replay_capacity = 300;
  c16.precision = sf::nn::Precision::kBf16;
  DqnConfig c32 = c16;
  c32.precision = sf::nn::Precision::kF32;
  const sf::nn::CnnShape s = kTinyCnn;
  Learner a(s, c16, 5);
  Corridor env;
  sf::Pcg32 env_rng(9);
  bool in_ep = false;
  run(a.agent, env, env_rng, 120, in_ep);
  while (in_ep) run(a.agent, env, env_rng, 1, in_ep);
  ASSERT_GT(a.agent.grad_steps(), 0u);
  const std::vector<uint8_t> blob16 = save(a.agent, true);
  const sf::Span<const uint8_t> span16(blob16.data(), blob16.size());
  const std::vector<float> online_at_save(a.agent.online(), a.agent.online() + s.param_floats());
  const sf::Pcg32State env_state = env_rng.state();
  const sf::Result<sf::nn::Precision> p16 = DqnAgent::saved_precision(span16);
  ASSERT_TRUE(p16.is_ok());
  EXPECT_EQ(p16.value(), sf::nn::Precision::kBf16);

  // bf16 -> bf16: bit-identical continuation.
  run(a.agent, env, env_rng, 80, in_ep);
  Learner b(s, c16, 777);
  ASSERT_TRUE(b.agent.load(span16).is_ok());
  sf::Pcg32 env_rng2(0);
  env_rng2.set_state(env_state);
  bool in_ep2 = false;
  run(b.agent, env, env_rng2, 80, in_ep2);
  EXPECT_EQ(a.agent.grad_steps(), b.agent.grad_steps());
  EXPECT_EQ(0, std::memcmp(a.agent.online(), b.agent.online(), s.param_bytes()));
  EXPECT_EQ(save(a.agent, true), save(b.agent, true));

  // bf16 checkpoint -> fp32 learner: the same float32 state, then it trains on in fp32 (close
  // to the bf16 continuation, not equal to it) and its own checkpoints say fp32.
  Learner f(s, c32, 777);
  ASSERT_TRUE(f.agent.load(span16).is_ok());
  EXPECT_EQ(0, std::memcmp(f.agent.online(), online_at_save.data(), s.param_bytes()));
  sf::Pcg32 env_rng3(0);
  env_rng3.set_state(env_state);
  bool in_ep3 = false;
  run(f.agent, env, env_rng3, 80, in_ep3);
  EXPECT_EQ(f.agent.grad_steps(), a.agent.grad_steps());
  EXPECT_NE(0, std::memcmp(f.agent.online(), a.agent.online(), s.param_bytes()));
  EXPECT_LT(sf::test::rel_err(f.agent.online(), a.agent.online(), s.param_floats()), 5e-2);
  const std::vector<uint8_t> blob32 = save(f.agent, false);
  const sf::Result<sf::nn::Precision> p32 = DqnAgent::saved_precision(sf::Span<const uint8_t>(blob32.data(), blob32.size()));
  ASSERT_TRUE(p32.is_ok());
  EXPECT_EQ(p32.value(), sf::nn::Precision::kF32);

  // fp32 checkpoint -> bf16 learner: loads the same float32 state.
  Learner g(s, c16, 778);
  ASSERT_TRUE(g.agent.load(sf::Span<const uint8_t>(blob32.data(), blob32.size())).is_ok());
  EXPECT_EQ(0, std::memcmp(g.agent.online(), f.agent.online(), s.param_bytes()));
  EXPECT_EQ(g.agent.config().precision, sf::nn::Precision::kBf16);
}

TEST(Dqn, Bf16TwoTasksAreDeterministic) {
  const sf::Status supported = sf::nn::precision_supported(sf::nn::Precision::kBf16);
  if (!supported.is_ok()) GTEST_SKIP() << supported.message();
  DqnConfig c = small_config();
  c.learning_starts = 40;
  c.replay_capacity = 200;
  c.precision = sf::nn::Precision::kBf16;
  c.tasks = 2;
  const sf::nn::CnnShape s = kTinyCnn;
  sf::host::ThreadPool pool(2);
  std::vector<float> results[2];
  for (int run_i = 0; run_i < 2; ++run_i) {
    Learner l(s, c, 3, &pool);
    Corridor env;
    sf::Pcg32 env_rng(4);
    bool in_ep = false;
    run(l.agent, env, env_rng, 60, in_ep);
    EXPECT_GT(l.agent.grad_steps(), 10u);
    results[run_i].assign(l.agent.online(), l.agent.online() + s.param_floats());
  }
  EXPECT_EQ(0, std::memcmp(results[0].data(), results[1].data(), results[0].size() * sizeof(float)));
}

}  // namespace
