#include "slowfeat/rl/slow_feature_learner.h"

#include <cstring>

namespace sf {
namespace rl {

size_t SlowFeatureLearner::arena_bytes(const SlowFeatureLearnerConfig& c) {
  const uint32_t k = c.head.features;
  const size_t b = c.head.batch;
  return features::IncSfa::arena_bytes(c.incsfa) + features::Projection::arena_bytes(c.state_dim, k) +
         FeatureDqn::arena_bytes(c.head) + ReplayBuffer::arena_bytes(c.replay_capacity, c.state_dim, 0) +
         Arena::worst_case_bytes(c.state_dim * sizeof(float)) + 2 * Arena::worst_case_bytes(b * k * sizeof(float)) +
         3 * Arena::worst_case_bytes(b * sizeof(float)) + Arena::worst_case_bytes(k * sizeof(float));
}

Status SlowFeatureLearner::init(const SlowFeatureLearnerConfig& c, Arena& arena, Pcg32& init_rng, const Pcg32& rng) {
  if (c.state_dim == 0 || c.incsfa.input_dim != c.state_dim || c.incsfa.output_dim != c.head.features)
    return Status(StatusCode::kInvalidArgument,
                  "slow feature learner: IncSFA must map the D-unit state to the head's k features");
  if (!(c.state_quant.scale > 0.0f) || c.replay_capacity < c.head.batch || c.train_every == 0 || c.snapshot_every == 0)
    return Status(StatusCode::kInvalidArgument,
                  "slow feature learner: positive state scale, replay >= batch, nonzero train and snapshot periods");
  c_ = c;
  SF_RETURN_IF_ERROR(incsfa_.init(c.incsfa, arena, init_rng));
  Result<features::Projection> p = features::Projection::allocate(arena, c.state_dim, c.head.features);
  if (!p.is_ok()) return p.status();
  snapshot_ = p.value();
  SF_RETURN_IF_ERROR(head_.init(c.head, arena, init_rng));
  SF_RETURN_IF_ERROR(replay_.init(c.replay_capacity, c.state_dim, 0, arena));
  const size_t b = c.head.batch, k = c.head.features;
  x_ = arena.allocate_array<float>(c.state_dim).data();
  s_ = arena.allocate_array<float>(b * k).data();
  s2_ = arena.allocate_array<float>(b * k).data();
  a_ = arena.allocate_array<uint32_t>(b).data();
  r_ = arena.allocate_array<float>(b).data();
  not_done_ = arena.allocate_array<float>(b).data();
  f_ = arena.allocate_array<float>(k).data();
  if (!x_ || !s_ || !s2_ || !a_ || !r_ || !not_done_ || !f_) return Status(StatusCode::kOutOfMemory, "slow feature learner: arena too small");
  rng_ = rng;
  has_snapshot_ = false;
  env_steps_ = 0;
  return Status::ok();
}

Status SlowFeatureLearner::see(const int8_t* state) {
  const quant::ActQuant& q = c_.state_quant;
  for (uint32_t i = 0; i < c_.state_dim; ++i) x_[i] = quant::dequantize_value(state[i], q);
  return incsfa_.update(x_);
}

Status SlowFeatureLearner::begin_episode(const int8_t* state) {
  if (!x_ || !state) return Status(StatusCode::kInvalidArgument, "slow feature learner: not initialised, or null state");
  incsfa_.end_trajectory();
  SF_RETURN_IF_ERROR(see(state));
  replay_.begin_episode(reinterpret_cast<const uint8_t*>(state), nullptr);
  return Status::ok();
}

Status SlowFeatureLearner::observe(uint32_t action, float reward, const int8_t* next_state, bool terminated,
                                   bool episode_end, bool* trained) {
  if (trained) *trained = false;
  if (!x_ || !next_state) return Status(StatusCode::kInvalidArgument, "slow feature learner: not initialised, or null state");
  if (action >= c_.head.actions || !(reward == reward))
    return Status(StatusCode::kInvalidArgument, "slow feature learner: action out of range or NaN reward");
  SF_RETURN_IF_ERROR(see(next_state));
  replay_.add_step(action, reward, terminated, reinterpret_cast<const uint8_t*>(next_state), nullptr);
  ++env_steps_;
  if (episode_end) incsfa_.end_trajectory();
  if (env_steps_ < c_.learning_starts) return Status::ok();
  if (!has_snapshot_ || env_steps_ % c_.snapshot_every == 0) {
    SF_RETURN_IF_ERROR(incsfa_.export_projection(snapshot_));
    has_snapshot_ = true;
  }
  if (env_steps_ % c_.train_every == 0 && replay_.size() >= c_.head.batch) {
    train();
    if (trained) *trained = true;
  }
  return Status::ok();
}

void SlowFeatureLearner::features(const int8_t* state, float* out) {
  // y = W (x - mean), centred once (Projection::apply centres per output row), then k dot
  // products of D: the bulk of a gradient step's cost, 2 x batch of them per step.
  const quant::ActQuant& q = c_.state_quant;
  const uint32_t d = c_.state_dim;
  const float* mean = snapshot_.mean.data();
  for (uint32_t i = 0; i < d; ++i) x_[i] = quant::dequantize_value(state[i], q) - mean[i];
  const float* w = snapshot_.matrix.data();
  for (uint32_t r = 0; r < c_.head.features; ++r, w += d) {
    float s0 = 0.0f, s1 = 0.0f, s2 = 0.0f, s3 = 0.0f;  // four chains: the FPU's latency, not one long sum
    uint32_t i = 0;
    for (; i + 4 <= d; i += 4) {
      s0 += w[i] * x_[i];
      s1 += w[i + 1] * x_[i + 1];
      s2 += w[i + 2] * x_[i + 2];
      s3 += w[i + 3] * x_[i + 3];
    }
    for (; i < d; ++i) s0 += w[i] * x_[i];
    out[r] = (s0 + s1) + (s2 + s3);
  }
}

void SlowFeatureLearner::train() {
  const uint32_t b = c_.head.batch, k = c_.head.features;
  for (uint32_t i = 0; i < b; ++i) {
    const Transition t = replay_.get(replay_.sample_index(rng_));
    features(reinterpret_cast<const int8_t*>(t.frame), s_ + static_cast<size_t>(i) * k);
    features(reinterpret_cast<const int8_t*>(t.next_frame), s2_ + static_cast<size_t>(i) * k);
    a_[i] = t.action;
    r_[i] = t.reward;
    not_done_[i] = t.terminated ? 0.0f : 1.0f;
  }
  (void)head_.train_batch(s_, a_, r_, not_done_, s2_);
}

uint32_t SlowFeatureLearner::greedy(const int8_t* state, float* q) {
  if (!has_snapshot_ || !state) {
    if (q)
      for (uint32_t a = 0; a < c_.head.actions; ++a) q[a] = 0.0f;
    return 0;
  }
  features(state, f_);
  if (q) head_.q_values(f_, q);
  return head_.greedy(f_);
}

}  // namespace rl
}  // namespace sf
