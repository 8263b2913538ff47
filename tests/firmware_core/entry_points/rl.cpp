// Bad-argument cases of sf::rl (rl/).
#include "entry_points.h"

#include "slowfeat/core/rng.h"
#include "slowfeat/nn/cnn.h"
#include "slowfeat/quant/model.h"
#include "slowfeat/rl/dqn.h"
#include "slowfeat/rl/replay.h"
#include "slowfeat/rl/feature_dqn.h"
#include "slowfeat/rl/slow_feature_learner.h"
#include "slowfeat/rl/hil_wire.h"

namespace sf_entry_points {
namespace {

struct TinyReplay {
  std::vector<uint8_t> memory;
  sf::rl::ReplayBuffer r;
  TinyReplay() : memory(sf::rl::ReplayBuffer::arena_bytes(4, 6, 2)) {
    sf::Arena arena(memory.data(), memory.size());
    EXPECT_TRUE(r.init(4, 6, 2, arena).is_ok());
  }
};

void replay_init() {
  std::vector<uint8_t> memory(sf::rl::ReplayBuffer::arena_bytes(4, 6, 2));
  sf::Arena arena(memory.data(), memory.size());
  sf::rl::ReplayBuffer r;
  EXPECT_STATUS(r.init(0, 6, 2, arena), StatusCode::kInvalidArgument);
  EXPECT_STATUS(r.init(4, 0, 2, arena), StatusCode::kInvalidArgument);
  EXPECT_STATUS(r.init(0xFFFFFFFFu, 6, 2, arena), StatusCode::kInvalidArgument);  // slots = 2^32
  sf::Arena small(memory.data(), 100);
  EXPECT_STATUS(r.init(4, 6, 2, small), StatusCode::kOutOfMemory);
  EXPECT_EQ(r.slots(), 0u);  // nothing half set up
}

void replay_begin_episode() {
  sf::rl::ReplayBuffer never;
  const uint8_t frame[6] = {};
  const float extra[2] = {};
  never.begin_episode(frame, extra);  // before init: nothing stored, no crash
  TinyReplay t;
  t.r.begin_episode(nullptr, extra);
  t.r.begin_episode(frame, nullptr);  // extra = 2 needs extra features
  uint64_t cur[3];
  t.r.cursor(cur);
  EXPECT_EQ(cur[1], 0u);  // no slot filled
}

void replay_add_step() {
  TinyReplay t;
  const uint8_t frame[6] = {};
  const float extra[2] = {};
  t.r.begin_episode(frame, extra);
  t.r.add_step(1, 0.5f, false, nullptr, extra);
  t.r.add_step(1, 0.5f, false, frame, nullptr);
  EXPECT_EQ(t.r.size(), 0u);
}

void replay_sample_index() {
  TinyReplay t;
  sf::Pcg32 rng(1);
  EXPECT_EQ(t.r.sample_index(rng), sf::rl::ReplayBuffer::kNoSlot);  // empty: no endless loop
  sf::rl::ReplayBuffer never;
  EXPECT_EQ(never.sample_index(rng), sf::rl::ReplayBuffer::kNoSlot);
}

void replay_get() {
  TinyReplay t;
  const sf::rl::Transition tr = t.r.get(sf::rl::ReplayBuffer::kNoSlot);
  EXPECT_EQ(tr.frame, nullptr);
  EXPECT_EQ(tr.next_frame, nullptr);
  EXPECT_EQ(sf::rl::ReplayBuffer().get(0).frame, nullptr);
}

void replay_n_step_return() {
  TinyReplay t;
  const sf::rl::ReplayBuffer::NStep ns = t.r.n_step_return(99, 3, 0.9f);
  EXPECT_EQ(ns.ret, 0.0f);
  EXPECT_EQ(ns.discount, 0.0f);
}

void replay_cursor() {
  TinyReplay t;
  t.r.cursor(nullptr);  // no crash
}

void replay_set_cursor() {
  TinyReplay t;
  EXPECT_STATUS(t.r.set_cursor(nullptr), StatusCode::kInvalidArgument);
  const uint64_t bad[3] = {99, 0, 0};
  EXPECT_STATUS(t.r.set_cursor(bad), StatusCode::kCorrupt);
  const uint64_t more_transitions[3] = {0, 2, 3};
  EXPECT_STATUS(t.r.set_cursor(more_transitions), StatusCode::kCorrupt);
}

sf::rl::DqnConfig tiny_dqn_config() {
  sf::rl::DqnConfig c;
  c.replay_capacity = 8;
  c.batch = 2;
  c.epsilon_decay_steps = 10;
  c.learning_starts = 1000;
  return c;
}

// An initialised agent over kTiny with its arena memory.
struct TinyAgent {
  std::vector<uint8_t> memory;
  sf::rl::DqnAgent agent;
  TinyAgent() : memory(sf::rl::DqnAgent::arena_bytes(kTiny, tiny_dqn_config()) + 64) {
    sf::Arena arena(memory.data(), memory.size());
    sf::Pcg32 init_rng(1), rng(2);
    EXPECT_TRUE(agent.init(kTiny, tiny_dqn_config(), arena, init_rng, rng).is_ok());
  }
};

void dqn_init() {
  std::vector<uint8_t> memory(sf::rl::DqnAgent::arena_bytes(kTiny, tiny_dqn_config()) + 64);
  sf::Pcg32 init_rng(1), rng(2);
  sf::rl::DqnAgent agent;
  std::vector<uint8_t> frame(kTiny.frame_bytes(), 3);
  const float extra[2] = {0, 0};
  const auto refuses = [&](const sf::nn::CnnShape& s, const sf::rl::DqnConfig& c, StatusCode code) {
    sf::Arena arena(memory.data(), memory.size());
    EXPECT_STATUS(agent.init(s, c, arena, init_rng, rng), code);
    EXPECT_EQ(agent.greedy(frame.data(), extra), sf::rl::DqnAgent::kNoAction);  // still unusable
  };
  sf::rl::DqnConfig c = tiny_dqn_config();
  c.epsilon_decay_steps = 0;
  refuses(kTiny, c, StatusCode::kInvalidArgument);
  c = tiny_dqn_config();
  c.gamma = kNaN;
  refuses(kTiny, c, StatusCode::kInvalidArgument);
  c = tiny_dqn_config();
  c.adam.lr = kInf;
  refuses(kTiny, c, StatusCode::kInvalidArgument);
  c = tiny_dqn_config();
  c.adam.beta1 = 1.0f;
  refuses(kTiny, c, StatusCode::kInvalidArgument);
  c = tiny_dqn_config();
  c.huber_delta = 0.0f;
  refuses(kTiny, c, StatusCode::kInvalidArgument);
  c = tiny_dqn_config();
  c.grad_clip_norm = kNaN;
  refuses(kTiny, c, StatusCode::kInvalidArgument);
  c = tiny_dqn_config();
  c.epsilon_start = 1.5f;
  refuses(kTiny, c, StatusCode::kInvalidArgument);
  c = tiny_dqn_config();
  c.tasks = 3;
  refuses(kTiny, c, StatusCode::kInvalidArgument);
  sf::nn::CnnShape s = kTiny;
  s.actions = 0;
  refuses(s, tiny_dqn_config(), StatusCode::kInvalidArgument);
  sf::Arena small(memory.data(), memory.size() / 3);
  EXPECT_STATUS(agent.init(kTiny, tiny_dqn_config(), small, init_rng, rng), StatusCode::kOutOfMemory);
  EXPECT_EQ(agent.greedy(frame.data(), extra), sf::rl::DqnAgent::kNoAction);
}

void dqn_greedy() {
  sf::rl::DqnAgent never;
  std::vector<uint8_t> frame(kTiny.frame_bytes(), 3);
  const float extra[2] = {0, 0};
  float q[3] = {kSentinel, kSentinel, kSentinel};
  EXPECT_EQ(never.greedy(frame.data(), extra, q), sf::rl::DqnAgent::kNoAction);
  TinyAgent t;
  EXPECT_EQ(t.agent.greedy(nullptr, extra, q), sf::rl::DqnAgent::kNoAction);
  EXPECT_EQ(t.agent.greedy(frame.data(), nullptr, q), sf::rl::DqnAgent::kNoAction);  // extra = 2
  EXPECT_TRUE(all_equal(q, 3, kSentinel));
  EXPECT_LT(t.agent.greedy(frame.data(), extra, q), kTiny.actions);  // and the valid call works
}

void dqn_act_with_epsilon() {
  TinyAgent t;
  sf::Pcg32 rng(9);
  const sf::Pcg32State before = rng.state();
  EXPECT_EQ(t.agent.act_with_epsilon(nullptr, nullptr, 1.0f, rng), sf::rl::DqnAgent::kNoAction);
  EXPECT_EQ(rng.state().state, before.state);  // no draw for a refused call
}

void dqn_act() {
  sf::rl::DqnAgent never;
  EXPECT_EQ(never.act(nullptr, nullptr), sf::rl::DqnAgent::kNoAction);
}

void dqn_begin_episode() {
  TinyAgent t;
  std::vector<uint8_t> frame(kTiny.frame_bytes(), 3);
  t.agent.begin_episode(nullptr, nullptr);
  t.agent.begin_episode(frame.data(), nullptr);  // extra = 2
  EXPECT_EQ(t.agent.episodes(), 0u);
  sf::rl::DqnAgent never;
  never.begin_episode(frame.data(), nullptr);  // no crash
}

void dqn_observe() {
  TinyAgent t;
  std::vector<uint8_t> frame(kTiny.frame_bytes(), 3);
  const float extra[2] = {0, 0};
  t.agent.begin_episode(frame.data(), extra);
  t.agent.observe(kTiny.actions, 1.0f, frame.data(), extra, false);  // action out of range
  t.agent.observe(0, kNaN, frame.data(), extra, false);
  t.agent.observe(0, kInf, frame.data(), extra, false);
  t.agent.observe(0, 1.0f, nullptr, extra, false);
  t.agent.observe(0, 1.0f, frame.data(), nullptr, false);
  EXPECT_EQ(t.agent.env_steps(), 0u);
  EXPECT_EQ(t.agent.replay().size(), 0u);
  sf::rl::DqnAgent never;
  never.observe(0, 1.0f, frame.data(), extra, false);  // no crash
}

void dqn_train_step() {
  sf::rl::DqnAgent never;
  EXPECT_EQ(never.train_step(), 0.0f);  // nothing to learn from, no crash
}

void dqn_update_target() {
  sf::rl::DqnAgent never;
  never.update_target();  // no crash
}

void dqn_soft_update_target() {
  sf::rl::DqnAgent never;
  never.soft_update_target();  // no crash
}

void dqn_save() {
  sf::rl::DqnAgent never;
  uint8_t buf[64];
  EXPECT_STATUS(never.save(sf::Span<uint8_t>(buf, sizeof(buf)), false).status(), StatusCode::kInvalidArgument);
  TinyAgent t;
  std::memset(buf, kSentinelByte, sizeof(buf));
  EXPECT_STATUS(t.agent.save(sf::Span<uint8_t>(buf, sizeof(buf)), false).status(), StatusCode::kOutOfMemory);
  EXPECT_TRUE(all_equal(buf, sizeof(buf), kSentinelByte));
}

void dqn_load() {
  sf::rl::DqnAgent never;
  TinyAgent t;
  std::vector<uint8_t> blob(sf::rl::DqnAgent::state_blob_bytes(kTiny, tiny_dqn_config(), false));
  const auto n = t.agent.save(sf::Span<uint8_t>(blob.data(), blob.size()), false);
  ASSERT_TRUE(n.is_ok());
  EXPECT_STATUS(never.load(sf::Span<const uint8_t>(blob.data(), n.value())), StatusCode::kInvalidArgument);
  EXPECT_STATUS(t.agent.load(sf::Span<const uint8_t>(nullptr, 0)), StatusCode::kTruncated);
}

void dqn_saved_precision() {
  EXPECT_STATUS(sf::rl::DqnAgent::saved_precision(sf::Span<const uint8_t>(nullptr, 0)).status(), StatusCode::kTruncated);
  const std::vector<uint8_t> other = small_blob();
  EXPECT_STATUS(sf::rl::DqnAgent::saved_precision(sf::Span<const uint8_t>(other.data(), other.size())).status(),
                StatusCode::kWrongKind);
  TinyAgent t;
  std::vector<uint8_t> blob(sf::rl::DqnAgent::state_blob_bytes(kTiny, tiny_dqn_config(), false));
  const auto n = t.agent.save(sf::Span<uint8_t>(blob.data(), blob.size()), false);
  ASSERT_TRUE(n.is_ok());
  EXPECT_STATUS(sf::rl::DqnAgent::saved_precision(sf::Span<const uint8_t>(blob.data(), n.value() - 1)).status(),
                StatusCode::kTruncated);
  const sf::Result<sf::nn::Precision> p = sf::rl::DqnAgent::saved_precision(sf::Span<const uint8_t>(blob.data(), n.value()));
  ASSERT_TRUE(p.is_ok());  // and the valid call
  EXPECT_EQ(p.value(), sf::nn::Precision::kF32);
}

// --- the on-device learner (rl/feature_dqn.h, rl/slow_feature_learner.h) ---
sf::rl::FeatureDqnConfig tiny_head() {
  sf::rl::FeatureDqnConfig c;
  c.features = 2;
  c.hidden = 3;
  c.actions = 2;
  c.batch = 2;
  return c;
}

struct TinyHead {
  std::vector<uint64_t> memory;
  sf::Arena arena;
  sf::rl::FeatureDqn head;
  TinyHead() : memory(sf::rl::FeatureDqn::arena_bytes(tiny_head()) / 8 + 1), arena(memory.data(), memory.size() * 8) {
    sf::Pcg32 rng(3);
    EXPECT_TRUE(head.init(tiny_head(), arena, rng).is_ok());
  }
};

void feature_dqn_arena_bytes() { EXPECT_GT(sf::rl::FeatureDqn::arena_bytes(tiny_head()), 0u); }

void feature_dqn_init() {
  std::vector<uint64_t> memory(sf::rl::FeatureDqn::arena_bytes(tiny_head()) / 8 + 1);
  sf::Arena arena(memory.data(), memory.size() * 8);
  sf::rl::FeatureDqn h;
  sf::Pcg32 rng(3);
  sf::rl::FeatureDqnConfig c = tiny_head();
  c.features = 0;
  EXPECT_STATUS(h.init(c, arena, rng), StatusCode::kInvalidArgument);
  c = tiny_head();
  c.gamma = 1.5f;
  EXPECT_STATUS(h.init(c, arena, rng), StatusCode::kInvalidArgument);
  c = tiny_head();
  c.target_update_every = 0;
  EXPECT_STATUS(h.init(c, arena, rng), StatusCode::kInvalidArgument);
  sf::Arena small(memory.data(), 64);
  EXPECT_STATUS(h.init(tiny_head(), small, rng), StatusCode::kOutOfMemory);
}

void feature_dqn_q_values() {
  sf::rl::FeatureDqn never;
  const float f[2] = {1, 2};
  float q[2] = {kSentinel, kSentinel};
  never.q_values(f, q);
  TinyHead t;
  t.head.q_values(nullptr, q);
  EXPECT_TRUE(all_equal(q, 2, kSentinel));
  t.head.q_values(f, nullptr);  // no crash
}

void feature_dqn_greedy() {
  sf::rl::FeatureDqn never;
  const float f[2] = {1, 2};
  EXPECT_EQ(never.greedy(f), 0u);
  TinyHead t;
  EXPECT_EQ(t.head.greedy(nullptr), 0u);
}

void feature_dqn_train_batch() {
  sf::rl::FeatureDqn never;
  const float s[4] = {1, 2, 3, 4}, r[2] = {0, 1}, nd[2] = {1, 1};
  const uint32_t a[2] = {0, 1};
  EXPECT_EQ(never.train_batch(s, a, r, nd, s), 0.0f);
  TinyHead t;
  const std::vector<float> before(t.head.online(), t.head.online() + sf::rl::FeatureDqn::param_floats(tiny_head()));
  EXPECT_EQ(t.head.train_batch(nullptr, a, r, nd, s), 0.0f);
  EXPECT_EQ(t.head.train_batch(s, nullptr, r, nd, s), 0.0f);
  EXPECT_EQ(t.head.train_batch(s, a, r, nd, nullptr), 0.0f);
  EXPECT_EQ(t.head.grad_steps(), 0u);
  for (size_t i = 0; i < before.size(); ++i) EXPECT_EQ(t.head.online()[i], before[i]);
}

void feature_dqn_update_target() {
  sf::rl::FeatureDqn never;
  never.update_target();  // before init: nothing, no crash
}

void feature_dqn_load_online() {
  sf::rl::FeatureDqn never;
  std::vector<float> w(sf::rl::FeatureDqn::param_floats(tiny_head()), 0.5f);
  EXPECT_STATUS(never.load_online(w.data()), StatusCode::kInvalidArgument);
  TinyHead t;
  EXPECT_STATUS(t.head.load_online(nullptr), StatusCode::kInvalidArgument);
  const float first = t.head.online()[0];
  w[3] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_STATUS(t.head.load_online(w.data()), StatusCode::kNumerical);
  EXPECT_EQ(t.head.online()[0], first);  // unchanged
}

sf::rl::SlowFeatureLearnerConfig tiny_learner() {
  sf::rl::SlowFeatureLearnerConfig c;
  c.state_dim = 4;
  c.state_quant = sf::quant::ActQuant{0.1f, -128};
  c.incsfa.input_dim = 4;
  c.incsfa.output_dim = 2;
  c.incsfa.whitening_dim = 3;
  c.head = tiny_head();
  c.replay_capacity = 8;
  c.learning_starts = 2;
  c.snapshot_every = 2;
  c.train_every = 1;
  return c;
}

struct TinyLearner {
  std::vector<uint64_t> memory;
  sf::Arena arena;
  sf::rl::SlowFeatureLearner learner;
  TinyLearner()
      : memory(sf::rl::SlowFeatureLearner::arena_bytes(tiny_learner()) / 8 + 1), arena(memory.data(), memory.size() * 8) {
    sf::Pcg32 init(1), rng(2), act(3);
    EXPECT_TRUE(learner.init(tiny_learner(), arena, init, rng, act).is_ok());
  }
};

void sfl_arena_bytes() { EXPECT_GT(sf::rl::SlowFeatureLearner::arena_bytes(tiny_learner()), 0u); }

void sfl_init() {
  std::vector<uint64_t> memory(sf::rl::SlowFeatureLearner::arena_bytes(tiny_learner()) / 8 + 1);
  sf::Arena arena(memory.data(), memory.size() * 8);
  sf::rl::SlowFeatureLearner l;
  sf::Pcg32 init(1), rng(2), act(3);
  sf::rl::SlowFeatureLearnerConfig c = tiny_learner();
  c.incsfa.output_dim = 1;  // the head takes 2
  EXPECT_STATUS(l.init(c, arena, init, rng, act), StatusCode::kInvalidArgument);
  c = tiny_learner();
  c.replay_capacity = 1;  // below the batch
  EXPECT_STATUS(l.init(c, arena, init, rng, act), StatusCode::kInvalidArgument);
  c = tiny_learner();
  c.epsilon.decay_steps = 0;
  EXPECT_STATUS(l.init(c, arena, init, rng, act), StatusCode::kInvalidArgument);
  sf::Arena small(memory.data(), 64);
  EXPECT_STATUS(l.init(tiny_learner(), small, init, rng, act), StatusCode::kOutOfMemory);
  EXPECT_FALSE(l.has_snapshot());
}

void sfl_begin_episode() {
  sf::rl::SlowFeatureLearner never;
  const int8_t h[4] = {1, 2, 3, 4};
  EXPECT_STATUS(never.begin_episode(h), StatusCode::kInvalidArgument);
  TinyLearner t;
  EXPECT_STATUS(t.learner.begin_episode(nullptr), StatusCode::kInvalidArgument);
  EXPECT_EQ(t.learner.incsfa().samples(), 0u);
}

void sfl_observe() {
  sf::rl::SlowFeatureLearner never;
  const int8_t h[4] = {1, 2, 3, 4};
  EXPECT_STATUS(never.observe(0, 0.0f, h, false, false), StatusCode::kInvalidArgument);
  TinyLearner t;
  ASSERT_TRUE(t.learner.begin_episode(h).is_ok());
  EXPECT_STATUS(t.learner.observe(2, 0.0f, h, false, false), StatusCode::kInvalidArgument);  // 2 actions
  EXPECT_STATUS(t.learner.observe(0, std::nanf(""), h, false, false), StatusCode::kInvalidArgument);
  EXPECT_STATUS(t.learner.observe(0, 0.0f, nullptr, false, false), StatusCode::kInvalidArgument);
  EXPECT_EQ(t.learner.env_steps(), 0u);
}

void sfl_greedy() {
  sf::rl::SlowFeatureLearner never;
  const int8_t h[4] = {1, 2, 3, 4};
  float q[2] = {kSentinel, kSentinel};
  EXPECT_EQ(never.greedy(h, q), 0u);  // before init(): the default config's 9 actions are not q's 2
  EXPECT_TRUE(all_equal(q, 2, kSentinel));
  TinyLearner t;
  EXPECT_EQ(t.learner.greedy(nullptr, q), 0u);  // before a snapshot / null: action 0, zero Q
  EXPECT_EQ(q[0], 0.0f);
}

void sfl_features() {
  // A state without a snapshot or null pointers: nothing written (the hot path has no Status).
  TinyLearner t;
  float f[2] = {kSentinel, kSentinel};
  t.learner.features(nullptr, f);
  EXPECT_TRUE(all_equal(f, 2, kSentinel));
  sf::rl::SlowFeatureLearner never;
  const int8_t h[4] = {1, 2, 3, 4};
  never.features(h, f);
  EXPECT_TRUE(all_equal(f, 2, kSentinel));
}

void sfl_act() {
  sf::rl::SlowFeatureLearner never;
  const int8_t h[4] = {1, 2, 3, 4};
  EXPECT_EQ(never.act(h), 0u);
  TinyLearner t;
  EXPECT_EQ(t.learner.act(nullptr), 0u);
}

void sfl_policy_blob_bytes() { EXPECT_GT(sf::rl::SlowFeatureLearner::policy_blob_bytes(tiny_learner()), 0u); }

void sfl_save_policy() {
  std::vector<uint8_t> out(sf::rl::SlowFeatureLearner::policy_blob_bytes(tiny_learner()), kSentinelByte);
  sf::rl::SlowFeatureLearner never;
  EXPECT_STATUS(never.save_policy(sf::Span<uint8_t>(out.data(), out.size())).status(), StatusCode::kInvalidArgument);
  TinyLearner t;  // no snapshot yet
  EXPECT_STATUS(t.learner.save_policy(sf::Span<uint8_t>(out.data(), out.size())).status(), StatusCode::kInvalidArgument);
  const int8_t h[4] = {1, 2, 3, 4}, h2[4] = {4, 3, 2, 1};
  ASSERT_TRUE(t.learner.begin_episode(h).is_ok());
  for (int i = 0; i < 4; ++i) ASSERT_TRUE(t.learner.observe(0, 0.0f, i % 2 ? h : h2, false, false).is_ok());
  EXPECT_STATUS(t.learner.save_policy(sf::Span<uint8_t>(out.data(), 40)).status(), StatusCode::kOutOfMemory);
  EXPECT_TRUE(t.learner.save_policy(sf::Span<uint8_t>(out.data(), out.size())).is_ok());
}

void sfl_load_policy() {
  sf::rl::SlowFeatureLearner never;
  const uint8_t junk[64] = {};
  EXPECT_STATUS(never.load_policy(sf::Span<const uint8_t>(junk, sizeof(junk))), StatusCode::kInvalidArgument);
  TinyLearner t;
  EXPECT_STATUS(t.learner.load_policy(sf::Span<const uint8_t>(junk, sizeof(junk))), StatusCode::kBadMagic);
  const std::vector<uint8_t> other = small_blob();
  EXPECT_STATUS(t.learner.load_policy(sf::Span<const uint8_t>(other.data(), other.size())), StatusCode::kWrongKind);
  EXPECT_FALSE(t.learner.has_snapshot());
}

void sfl_set_policy() {
  sf::rl::SlowFeatureLearner never;
  std::vector<float> mean(4, 0.0f), matrix(8, 0.1f), head(sf::rl::FeatureDqn::param_floats(tiny_head()), 0.2f);
  std::vector<double> values(2, 1.0);
  EXPECT_STATUS(never.set_policy(mean.data(), matrix.data(), values.data(), head.data()), StatusCode::kInvalidArgument);
  TinyLearner t;
  EXPECT_STATUS(t.learner.set_policy(nullptr, matrix.data(), values.data(), head.data()), StatusCode::kInvalidArgument);
  EXPECT_STATUS(t.learner.set_policy(mean.data(), matrix.data(), values.data(), nullptr), StatusCode::kInvalidArgument);
  matrix[5] = std::numeric_limits<float>::infinity();
  EXPECT_STATUS(t.learner.set_policy(mean.data(), matrix.data(), values.data(), head.data()), StatusCode::kCorrupt);
  EXPECT_FALSE(t.learner.has_snapshot());
}

void hil_encode_config() {
  uint8_t out[sf::rl::kHilConfigBytes];
  std::memset(out, kSentinelByte, sizeof(out));
  sf::rl::encode_hil_config(tiny_learner(), nullptr, out);  // null generators: nothing written
  EXPECT_TRUE(all_equal(out, sizeof(out), kSentinelByte));
}

void hil_decode_config() {
  sf::rl::SlowFeatureLearnerConfig c = tiny_learner();
  sf::Pcg32State g[3];
  uint8_t in[sf::rl::kHilConfigBytes];
  sf::Pcg32 a(1), b(2), d(3);
  const sf::Pcg32State s[3] = {a.state(), b.state(), d.state()};
  sf::rl::encode_hil_config(c, s, in);
  EXPECT_STATUS(sf::rl::decode_hil_config(nullptr, sizeof(in), &c, g), StatusCode::kInvalidArgument);
  EXPECT_STATUS(sf::rl::decode_hil_config(in, sizeof(in), nullptr, g), StatusCode::kInvalidArgument);
  EXPECT_STATUS(sf::rl::decode_hil_config(in, sizeof(in) - 1, &c, g), StatusCode::kCorrupt);
  in[0] = 'S';
  EXPECT_STATUS(sf::rl::decode_hil_config(in, sizeof(in), &c, g), StatusCode::kCorrupt);
  in[0] = sf::rl::kHilConfig;
  in[2] ^= 1;  // magic
  EXPECT_STATUS(sf::rl::decode_hil_config(in, sizeof(in), &c, g), StatusCode::kCorrupt);
  in[2] ^= 1;
  sf::rl::SlowFeatureLearnerConfig back;
  ASSERT_TRUE(sf::rl::decode_hil_config(in, sizeof(in), &back, g).is_ok());  // and the round trip
  EXPECT_EQ(back.replay_capacity, c.replay_capacity);
  EXPECT_EQ(back.head.hidden, c.head.hidden);
  EXPECT_EQ(g[2].state, s[2].state);
}

void sfa_agent_init() {
  sf::rl::SlowFeatureAgent agent;
  sf::quant::QuantPolicy invalid;  // no layers: refused by the runner's validation
  std::vector<uint64_t> inference(64), memory(sf::rl::SlowFeatureLearner::arena_bytes(tiny_learner()) / 8 + 1);
  sf::Arena arena(memory.data(), memory.size() * 8);
  sf::Pcg32 init(1), rng(2), act(3);
  EXPECT_STATUS(agent.init(invalid, sf::Span<uint8_t>(reinterpret_cast<uint8_t*>(inference.data()), 512),
                           sf::quant::KernelPath::kPortable, tiny_learner(), arena, init, rng, act),
                StatusCode::kInvalidArgument);
  invalid.transfer = true;
  EXPECT_STATUS(agent.init(invalid, sf::Span<uint8_t>(reinterpret_cast<uint8_t*>(inference.data()), 512),
                           sf::quant::KernelPath::kPortable, tiny_learner(), arena, init, rng, act),
                StatusCode::kInvalidArgument);
  EXPECT_FALSE(agent.in_episode());
}

void sfa_agent_begin_episode() {
  sf::rl::SlowFeatureAgent never;
  std::vector<uint8_t> frame(64 * 64 * 3, 7);
  uint32_t a = 77;
  EXPECT_STATUS(never.begin_episode(frame.data(), &a), StatusCode::kInvalidArgument);  // runner not initialised
  EXPECT_STATUS(never.begin_episode(nullptr, &a), StatusCode::kInvalidArgument);
  EXPECT_STATUS(never.begin_episode(frame.data(), nullptr), StatusCode::kInvalidArgument);
  EXPECT_EQ(a, 77u);
}

void sfa_agent_step() {
  sf::rl::SlowFeatureAgent never;
  std::vector<uint8_t> frame(64 * 64 * 3, 7);
  uint32_t a = 77;
  EXPECT_STATUS(never.step(0.0f, frame.data(), false, false, &a), StatusCode::kInvalidArgument);  // no episode
  EXPECT_STATUS(never.step(0.0f, nullptr, false, false, &a), StatusCode::kInvalidArgument);
  EXPECT_STATUS(never.step(0.0f, frame.data(), false, false, nullptr), StatusCode::kInvalidArgument);
  EXPECT_EQ(a, 77u);
}

void sfa_agent_greedy() {
  sf::rl::SlowFeatureAgent never;
  std::vector<uint8_t> frame(64 * 64 * 3, 7);
  uint32_t a = 77;
  EXPECT_STATUS(never.greedy(frame.data(), &a), StatusCode::kInvalidArgument);
  EXPECT_STATUS(never.greedy(nullptr, &a), StatusCode::kInvalidArgument);
  EXPECT_EQ(a, 77u);
}

const EntryPointCase kCases[] = {
    {"sf::rl::ReplayBuffer::init", replay_init},
    {"sf::rl::ReplayBuffer::begin_episode", replay_begin_episode},
    {"sf::rl::ReplayBuffer::add_step", replay_add_step},
    {"sf::rl::ReplayBuffer::sample_index", replay_sample_index},
    {"sf::rl::ReplayBuffer::get", replay_get},
    {"sf::rl::ReplayBuffer::n_step_return", replay_n_step_return},
    {"sf::rl::ReplayBuffer::cursor", replay_cursor},
    {"sf::rl::ReplayBuffer::set_cursor", replay_set_cursor},
    {"sf::rl::DqnAgent::init", dqn_init},
    {"sf::rl::DqnAgent::greedy", dqn_greedy},
    {"sf::rl::DqnAgent::act_with_epsilon", dqn_act_with_epsilon},
    {"sf::rl::DqnAgent::act", dqn_act},
    {"sf::rl::DqnAgent::begin_episode", dqn_begin_episode},
    {"sf::rl::DqnAgent::observe", dqn_observe},
    {"sf::rl::DqnAgent::train_step", dqn_train_step},
    {"sf::rl::DqnAgent::update_target", dqn_update_target},
    {"sf::rl::DqnAgent::soft_update_target", dqn_soft_update_target},
    {"sf::rl::DqnAgent::save", dqn_save},
    {"sf::rl::DqnAgent::load", dqn_load},
    {"sf::rl::DqnAgent::saved_precision", dqn_saved_precision},
    {"sf::rl::FeatureDqn::arena_bytes", feature_dqn_arena_bytes},
    {"sf::rl::FeatureDqn::init", feature_dqn_init},
    {"sf::rl::FeatureDqn::q_values", feature_dqn_q_values},
    {"sf::rl::FeatureDqn::greedy", feature_dqn_greedy},
    {"sf::rl::FeatureDqn::train_batch", feature_dqn_train_batch},
    {"sf::rl::FeatureDqn::update_target", feature_dqn_update_target},
    {"sf::rl::FeatureDqn::load_online", feature_dqn_load_online},
    {"sf::rl::SlowFeatureLearner::arena_bytes", sfl_arena_bytes},
    {"sf::rl::SlowFeatureLearner::init", sfl_init},
    {"sf::rl::SlowFeatureLearner::begin_episode", sfl_begin_episode},
    {"sf::rl::SlowFeatureLearner::observe", sfl_observe},
    {"sf::rl::SlowFeatureLearner::greedy", sfl_greedy},
    {"sf::rl::SlowFeatureLearner::features", sfl_features},
    {"sf::rl::SlowFeatureLearner::act", sfl_act},
    {"sf::rl::SlowFeatureLearner::policy_blob_bytes", sfl_policy_blob_bytes},
    {"sf::rl::SlowFeatureLearner::save_policy", sfl_save_policy},
    {"sf::rl::SlowFeatureLearner::load_policy", sfl_load_policy},
    {"sf::rl::SlowFeatureLearner::set_policy", sfl_set_policy},
    {"sf::rl::encode_hil_config", hil_encode_config},
    {"sf::rl::decode_hil_config", hil_decode_config},
    {"sf::rl::SlowFeatureAgent::init", sfa_agent_init},
    {"sf::rl::SlowFeatureAgent::begin_episode", sfa_agent_begin_episode},
    {"sf::rl::SlowFeatureAgent::step", sfa_agent_step},
    {"sf::rl::SlowFeatureAgent::greedy", sfa_agent_greedy},
};

const CannotFail kCannotFail[] = {
    {"sf::rl::DqnAgent::run_task", "private: ParallelFor task of train_step()"},
    {"sf::rl::DqnAgent::run_reduce", "private: ParallelFor task of train_step()"},
    {"sf::rl::DqnAgent::run_adam", "private: ParallelFor task of train_step()"},
    {"sf::rl::DqnAgent::train_rows", "private: per-task part of train_step()"},
    {"sf::rl::DqnAgent::refresh_bf16", "private: rebuilds the bf16 copies after init/load/online() (no arguments)"},
    {"sf::rl::ReplayBuffer::write_slot", "private helper of begin_episode()/add_step()"},
    {"sf::rl::FeatureDqn::forward", "private: the forward pass of q_values()/greedy()/train_batch()"},
    {"sf::rl::SlowFeatureLearner::see", "private: the IncSFA update of begin_episode()/observe()"},
    {"sf::rl::SlowFeatureLearner::train", "private: the gradient step of observe()"},
};

}  // namespace

ModuleTables rl_entry_points() { return ModuleTables{"rl", kCases, {}, kCannotFail}; }

}  // namespace sf_entry_points
