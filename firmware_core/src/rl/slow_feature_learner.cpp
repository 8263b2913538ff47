#include "slowfeat/rl/slow_feature_learner.h"

#include <cmath>
#include <cstring>

#include "slowfeat/core/blob.h"
#include "slowfeat/core/fixed_order.h"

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

Status SlowFeatureLearner::init(const SlowFeatureLearnerConfig& c, Arena& arena, Pcg32& init_rng, const Pcg32& rng,
                                const Pcg32& act_rng) {
  if (c.state_dim == 0 || c.incsfa.input_dim != c.state_dim || c.incsfa.output_dim != c.head.features)
    return Status(StatusCode::kInvalidArgument,
                  "slow feature learner: IncSFA must map the D-unit state to the head's k features");
  if (!(c.state_quant.scale > 0.0f) || c.replay_capacity < c.head.batch || c.train_every == 0 || c.snapshot_every == 0)
    return Status(StatusCode::kInvalidArgument,
                  "slow feature learner: positive state scale, replay >= batch, nonzero train and snapshot periods");
  if (!(c.epsilon.start >= 0.0f && c.epsilon.start <= 1.0f && c.epsilon.end >= 0.0f && c.epsilon.end <= 1.0f) ||
      c.epsilon.decay_steps == 0)
    return Status(StatusCode::kInvalidArgument, "slow feature learner: epsilon in [0, 1] and a nonzero decay");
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
  act_rng_ = act_rng;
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
  // The refresh (k x K x D multiply-adds) and a gradient step never share a step, so that the
  // longest step is one or the other: refreshes fall one step after a multiple of
  // snapshot_every (never a gradient step when snapshot_every is a multiple of train_every, as
  // by default), and a step that refreshes anyway (the first snapshot) skips its gradient step.
  const bool refresh = !has_snapshot_ || env_steps_ % c_.snapshot_every == (c_.snapshot_every > 1 ? 1u : 0u);
  if (refresh) {
    SF_RETURN_IF_ERROR(incsfa_.export_projection(snapshot_));
    has_snapshot_ = true;
  }
  if (!refresh && env_steps_ % c_.train_every == 0 && replay_.size() >= c_.head.batch) {
    train();
    if (trained) *trained = true;
  }
  return Status::ok();
}

void SlowFeatureLearner::features(const int8_t* state, float* out) {
  // y = W (x - mean), centred once (Projection::apply centres per output row), then k dot
  // products of D (four chains: the FPU's latency, not one long sum): the bulk of a gradient
  // step's cost, 2 x batch of them per step.
  if (!x_ || !state || !out || !has_snapshot_) return;
  const quant::ActQuant& q = c_.state_quant;
  const uint32_t d = c_.state_dim;
  const float* mean = snapshot_.mean.data();
  for (uint32_t i = 0; i < d; ++i) x_[i] = quant::dequantize_value(state[i], q) - mean[i];
  const float* w = snapshot_.matrix.data();
  for (uint32_t r = 0; r < c_.head.features; ++r, w += d) out[r] = dot_fixed_order(w, x_, d);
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
  if (!x_) return 0;  // before init(): c_ is not the caller's config, so q's length is unknown
  if (!has_snapshot_ || !state) {
    if (q)
      for (uint32_t a = 0; a < c_.head.actions; ++a) q[a] = 0.0f;
    return 0;
  }
  features(state, f_);
  if (q) head_.q_values(f_, q);
  return head_.greedy(f_);
}

uint32_t SlowFeatureLearner::act(const int8_t* state) {
  if (!x_ || !state) return 0;
  if (act_rng_.uniform() < c_.epsilon.at(env_steps_)) return act_rng_.below(c_.head.actions);
  return greedy(state);
}

size_t SlowFeatureLearner::policy_blob_bytes(const SlowFeatureLearnerConfig& c) {
  const size_t d = c.state_dim, k = c.head.features;
  const size_t records[6] = {4 * 4, 2 * 4, d * 4, k * d * 4, k * 8, FeatureDqn::param_floats(c.head) * 4};
  size_t n = 0;
  for (size_t r : records) n += blob_record_bytes(r);
  return blob_bytes_for(n);
}

Result<size_t> SlowFeatureLearner::save_policy(Span<uint8_t> out) const {
  if (!x_ || !has_snapshot_) return Status(StatusCode::kInvalidArgument, "slow feature learner: no snapshot to save yet");
  const uint32_t meta[4] = {c_.state_dim, c_.head.features, c_.head.hidden, c_.head.actions};
  const float quant[2] = {c_.state_quant.scale, static_cast<float>(c_.state_quant.zero_point)};
  BlobWriter w(out, kControllerHeadBlobKind);
  (void)w.add("meta", DType::kU32, Shape(4), meta);
  (void)w.add("state_quant", DType::kF32, Shape(2), quant);
  (void)w.add("mean", DType::kF32, Shape(c_.state_dim), snapshot_.mean.data());
  (void)w.add("matrix", DType::kF32, Shape(c_.head.features, c_.state_dim), snapshot_.matrix.data());
  (void)w.add("values", DType::kF64, Shape(c_.head.features), snapshot_.values.data());
  (void)w.add("head", DType::kF32, Shape(static_cast<uint32_t>(FeatureDqn::param_floats(c_.head))), head_.online());
  return w.finish();
}

Status SlowFeatureLearner::load_policy(Span<const uint8_t> blob) {
  if (!x_) return Status(StatusCode::kInvalidArgument, "slow feature learner: not initialised");
  Result<BlobReader> r = BlobReader::open(blob, kControllerHeadBlobKind);
  if (!r.is_ok()) return r.status();
  const BlobReader& reader = r.value();
  uint32_t meta[4];
  float quant[2];
  SF_RETURN_IF_ERROR(reader.read("meta", DType::kU32, Shape(4), meta));
  SF_RETURN_IF_ERROR(reader.read("state_quant", DType::kF32, Shape(2), quant));
  if (meta[0] != c_.state_dim || meta[1] != c_.head.features || meta[2] != c_.head.hidden || meta[3] != c_.head.actions)
    return Status(StatusCode::kShapeMismatch, "slow feature learner: the policy has other D, k, hidden units or actions");
  if (quant[0] != c_.state_quant.scale || quant[1] != static_cast<float>(c_.state_quant.zero_point))
    return Status(StatusCode::kShapeMismatch, "slow feature learner: the policy was learned on another backbone quantisation");
  // Every record checked (shape, finite) before anything is copied.
  const uint32_t d = c_.state_dim, k = c_.head.features, np = static_cast<uint32_t>(FeatureDqn::param_floats(c_.head));
  const char* const names[4] = {"mean", "matrix", "values", "head"};
  const Shape shapes[4] = {Shape(d), Shape(k, d), Shape(k), Shape(np)};
  const DType types[4] = {DType::kF32, DType::kF32, DType::kF64, DType::kF32};
  for (int i = 0; i < 4; ++i) {
    const Result<BlobTensor> t = reader.find(names[i]);
    if (!t.is_ok()) return t.status();
    if (t.value().dtype != types[i] || t.value().shape != shapes[i])
      return Status(StatusCode::kShapeMismatch, "slow feature learner: a policy record has another shape");
  }
  const float* arrays[4];
  for (int i = 0; i < 4; ++i) arrays[i] = reinterpret_cast<const float*>(reader.find(names[i]).value().data);
  return set_policy(arrays[0], arrays[1], reinterpret_cast<const double*>(arrays[2]), arrays[3]);
}

Status SlowFeatureLearner::set_policy(const float* mean, const float* matrix, const double* values, const float* head) {
  if (!x_ || !mean || !matrix || !values || !head)
    return Status(StatusCode::kInvalidArgument, "slow feature learner: not initialised, or a null array");
  const uint32_t d = c_.state_dim, k = c_.head.features;
  const size_t np = FeatureDqn::param_floats(c_.head);
  for (size_t i = 0; i < d; ++i)
    if (!std::isfinite(mean[i])) return Status(StatusCode::kCorrupt, "slow feature learner: non-finite value in the policy");
  for (size_t i = 0; i < static_cast<size_t>(k) * d; ++i)
    if (!std::isfinite(matrix[i])) return Status(StatusCode::kCorrupt, "slow feature learner: non-finite value in the policy");
  for (size_t i = 0; i < k; ++i)
    if (!std::isfinite(values[i])) return Status(StatusCode::kCorrupt, "slow feature learner: non-finite value in the policy");
  for (size_t i = 0; i < np; ++i)
    if (!std::isfinite(head[i])) return Status(StatusCode::kCorrupt, "slow feature learner: non-finite value in the policy");
  std::memcpy(snapshot_.mean.data(), mean, d * sizeof(float));
  std::memcpy(snapshot_.matrix.data(), matrix, static_cast<size_t>(k) * d * sizeof(float));
  std::memcpy(snapshot_.values.data(), values, k * sizeof(double));
  SF_RETURN_IF_ERROR(head_.load_online(head));
  snapshot_.method = features::ProjectionMethod::kIncSfa;
  has_snapshot_ = true;
  return Status::ok();
}

Status SlowFeatureAgent::init(const quant::QuantPolicy& backbone, Span<uint8_t> inference_arena, quant::KernelPath path,
                              SlowFeatureLearnerConfig c, Arena& learner_arena, Pcg32& init_rng, const Pcg32& rng,
                              const Pcg32& act_rng) {
  in_episode_ = false;
  if (backbone.transfer || backbone.net.shape.extra != 0)
    return Status(StatusCode::kInvalidArgument, "slow feature agent: the backbone must be a plain network (no transfer, no extra inputs)");
  SF_RETURN_IF_ERROR(runner_.init(backbone, inference_arena, path));
  c.state_dim = runner_.backbone_hidden_size();
  c.state_quant = runner_.backbone_hidden_quant();
  c.incsfa.input_dim = c.state_dim;
  return learner_.init(c, learner_arena, init_rng, rng, act_rng);
}

Status SlowFeatureAgent::begin_episode(const uint8_t* frame, uint32_t* action) {
  if (!frame || !action) return Status(StatusCode::kInvalidArgument, "slow feature agent: null frame or action");
  SF_RETURN_IF_ERROR(runner_.run(frame));
  if (hook_) hook_(hook_context_, "backbone");
  const int8_t* state = runner_.backbone_hidden();
  SF_RETURN_IF_ERROR(learner_.begin_episode(state));
  last_action_ = *action = learner_.act(state);
  if (hook_) hook_(hook_context_, "learn");
  in_episode_ = true;
  return Status::ok();
}

Status SlowFeatureAgent::step(float reward, const uint8_t* frame, bool terminated, bool episode_end, uint32_t* action,
                              bool* trained) {
  if (trained) *trained = false;
  if (!frame || !action) return Status(StatusCode::kInvalidArgument, "slow feature agent: null frame or action");
  if (!in_episode_) return Status(StatusCode::kInvalidArgument, "slow feature agent: step() outside an episode");
  SF_RETURN_IF_ERROR(runner_.run(frame));
  if (hook_) hook_(hook_context_, "backbone");
  const int8_t* state = runner_.backbone_hidden();
  SF_RETURN_IF_ERROR(learner_.observe(last_action_, reward, state, terminated, episode_end, trained));
  if (episode_end) {
    in_episode_ = false;
    *action = 0;
  } else {
    last_action_ = *action = learner_.act(state);
  }
  if (hook_) hook_(hook_context_, "learn");
  return Status::ok();
}

Status SlowFeatureAgent::greedy(const uint8_t* frame, uint32_t* action) {
  if (!frame || !action) return Status(StatusCode::kInvalidArgument, "slow feature agent: null frame or action");
  SF_RETURN_IF_ERROR(runner_.run(frame));
  *action = learner_.greedy(runner_.backbone_hidden());
  return Status::ok();
}

}  // namespace rl
}  // namespace sf

