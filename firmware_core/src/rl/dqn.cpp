#include "slowfeat/rl/dqn.h"

#include <cmath>
#include <cstring>

namespace sf {
namespace rl {

namespace {

constexpr const char* kKind = "dqn-learner";

uint32_t argmax(const float* q, uint32_t n) {
  uint32_t best = 0;
  for (uint32_t i = 1; i < n; ++i)
    if (q[i] > q[best]) best = i;
  return best;
}

// The "precision" record of a checkpoint (fp32 when absent: written before it existed).
Result<nn::Precision> read_precision(const BlobReader& r) {
  if (!r.find("precision").is_ok()) return nn::Precision::kF32;
  uint32_t p = 0;
  SF_RETURN_IF_ERROR(r.read("precision", DType::kU32, Shape(1), &p));
  if (p > static_cast<uint32_t>(nn::Precision::kBf16))
    return Status(StatusCode::kCorrupt, "dqn load: checkpoint has an unknown precision code");
  return static_cast<nn::Precision>(p);
}

// Contiguous share [begin, end) of `total` items for task t of `tasks`.
void share(size_t total, uint32_t t, uint32_t tasks, size_t& begin, size_t& end) {
  const size_t chunk = (total / tasks + 15u) & ~static_cast<size_t>(15u);
  begin = chunk * t < total ? chunk * t : total;
  end = t + 1 == tasks ? total : (begin + chunk < total ? begin + chunk : total);
}

}  // namespace

Status DqnAgent::init(const nn::CnnShape& shape, const DqnConfig& config, Arena& arena, Pcg32& init_rng,
                      const Pcg32& rng, nn::ParallelFor* parallel) {
  if (config.tasks < 1 || config.tasks > 2 || config.batch < config.tasks || config.train_every < 1 ||
      config.target_update_every < 1)
    return Status(StatusCode::kInvalidArgument, "dqn: tasks must be 1 or 2 (<= batch), periods >= 1");
  if (config.epsilon_decay_steps == 0)
    return Status(StatusCode::kInvalidArgument,
                  "dqn: epsilon_decay_steps is 0; set it (SPEC: 25% of the run's environment steps)");
  if (config.n_step < 1 || config.n_step > 100)
    return Status(StatusCode::kInvalidArgument, "dqn: n_step must be in 1..100");
  if (!(config.gamma >= 0.0f && config.gamma <= 1.0f) || !(config.eval_epsilon >= 0.0f && config.eval_epsilon <= 1.0f))
    return Status(StatusCode::kInvalidArgument, "dqn: gamma and eval_epsilon must lie in [0, 1]");
  if (!(config.epsilon_start >= 0.0f && config.epsilon_start <= 1.0f) ||
      !(config.epsilon_end >= 0.0f && config.epsilon_end <= 1.0f))
    return Status(StatusCode::kInvalidArgument, "dqn: epsilon_start and epsilon_end must lie in [0, 1]");
  const nn::AdamConfig& adam = config.adam;
  if (!(adam.lr >= 0.0f) || !std::isfinite(adam.lr) || !(adam.beta1 >= 0.0f && adam.beta1 < 1.0f) ||
      !(adam.beta2 >= 0.0f && adam.beta2 < 1.0f) || !(adam.eps >= 0.0f) || !std::isfinite(adam.eps))
    return Status(StatusCode::kInvalidArgument, "dqn: Adam needs a finite lr >= 0, betas in [0, 1), a finite eps >= 0");
  if (!(config.huber_delta > 0.0f) || !std::isfinite(config.huber_delta) || std::isnan(config.grad_clip_norm) ||
      std::isinf(config.grad_clip_norm))
    return Status(StatusCode::kInvalidArgument, "dqn: huber_delta must be finite > 0, grad_clip_norm finite");
  if (!(config.target_tau >= 0.0f && config.target_tau <= 1.0f))
    return Status(StatusCode::kInvalidArgument, "dqn: target_tau must lie in [0, 1] (0 = hard copies)");
  if (!(config.reward_scale > 0.0f) || !std::isfinite(config.reward_scale))
    return Status(StatusCode::kInvalidArgument, "dqn: reward_scale must be finite > 0");
  if (!(config.advantage_alpha >= 0.0f && config.advantage_alpha < 1.0f))
    return Status(StatusCode::kInvalidArgument, "dqn: advantage_alpha must lie in [0, 1) (0 = plain targets)");
  SF_RETURN_IF_ERROR(nn::check_cnn_shape(shape));
  ready_ = false;
  shape_ = shape;
  config_ = config;
  schedule_ = EpsilonSchedule{config.epsilon_start, config.epsilon_end, config.epsilon_decay_steps};
  parallel_ = parallel ? parallel : &serial_;
  if (config.tasks > 1 && parallel_->workers() < config.tasks)
    return Status(StatusCode::kInvalidArgument, "dqn: config.tasks exceeds the workers of the ParallelFor");
  SF_RETURN_IF_ERROR(nn::precision_supported(config.precision));
  const bool bf16 = config.precision == nn::Precision::kBf16;
  rng_ = rng;
  const size_t pf = shape.param_floats();
  online_ = arena.allocate_array<float>(pf).data();
  target_ = arena.allocate_array<float>(pf).data();
  adam_m_ = arena.allocate_array<float>(pf).data();
  adam_v_ = arena.allocate_array<float>(pf).data();
  if (!online_ || !target_ || !adam_m_ || !adam_v_) return Status(StatusCode::kOutOfMemory, "dqn: arena too small");
  const uint32_t b = per_task(config);
  for (uint32_t t = 0; t < config.tasks; ++t) {
    tasks_[t].grads = arena.allocate_array<float>(pf).data();
    if (!tasks_[t].grads) return Status(StatusCode::kOutOfMemory, "dqn: arena too small");
    std::memset(tasks_[t].grads, 0, pf * sizeof(float));
    SF_RETURN_IF_ERROR(tasks_[t].learn.init(shape, b, true, arena, keeps_im2col(config)));
    SF_RETURN_IF_ERROR(tasks_[t].act.init(shape, b, false, arena));
    if (bf16) SF_RETURN_IF_ERROR(tasks_[t].bf16.init(shape, b, true, arena));
  }
  fc1_factors_ = nn::LinearGradFactors{};
  if (fc1_grad_in_adam(config)) {
    nn::LinearGradFactors& f = fc1_factors_;
    f.in = shape.flat(), f.out = shape.hidden, f.ldx = shape.flat(), f.ldy = shape.head_in(), f.parts = config.tasks;
    for (uint32_t t = 0; t < config.tasks; ++t)
      f.x[t] = tasks_[t].learn.flat, f.dy[t] = tasks_[t].learn.dz, f.n[t] = task_rows(config, t);
  }
  if (bf16) {
    SF_RETURN_IF_ERROR(online_bf16_.init(shape, true, arena));
    SF_RETURN_IF_ERROR(target_bf16_.init(shape, false, arena));
  }
  SF_RETURN_IF_ERROR(act_ws_.init(shape, 1, false, arena));
  frames_ = arena.allocate_array<const uint8_t*>(config.batch).data();
  next_frames_ = arena.allocate_array<const uint8_t*>(config.batch).data();
  extras_ = arena.allocate_array<float>(static_cast<size_t>(config.batch) * shape.extra).data();
  next_extras_ = arena.allocate_array<float>(static_cast<size_t>(config.batch) * shape.extra).data();
  y_ = arena.allocate_array<float>(config.batch).data();
  discount_ = arena.allocate_array<float>(config.batch).data();
  slots_ = arena.allocate_array<uint32_t>(config.batch).data();
  actions_ = arena.allocate_array<uint32_t>(config.batch).data();
  best_ = arena.allocate_array<uint32_t>(config.batch).data();
  partial_norm_ = arena.allocate_array<double>(2).data();
  if (!frames_ || !next_frames_ || !y_ || !discount_ || !slots_ || !actions_ || !best_ || !partial_norm_ ||
      (shape.extra && (!extras_ || !next_extras_)))
    return Status(StatusCode::kOutOfMemory, "dqn: arena too small");
  SF_RETURN_IF_ERROR(replay_.init(config.replay_capacity, shape.frame_bytes(), shape.extra, arena));
  nn::cnn_init_params(shape, online_, init_rng);
  std::memcpy(target_, online_, shape.param_bytes());
  std::memset(adam_m_, 0, shape.param_bytes());
  std::memset(adam_v_, 0, shape.param_bytes());
  bf16_stale_ = true;
  refresh_bf16();
  env_steps_ = grad_steps_ = adam_t_ = episodes_ = 0;
  ready_ = true;
  return Status::ok();
}

// Rebuilds the bf16 copies from the float32 weights (after init, load, or a write through
// online()); a no-op in fp32 or when they are current.
void DqnAgent::refresh_bf16() {
  if (!bf16_stale_ || config_.precision != nn::Precision::kBf16) return;
  nn::cnn_bf16_convert(shape_, online_, online_bf16_);
  nn::cnn_bf16_convert(shape_, target_, target_bf16_);
  bf16_stale_ = false;
}

uint32_t DqnAgent::greedy(const uint8_t* frame, const float* extra, float* q) {
  if (!ready_ || frame == nullptr || (shape_.extra && extra == nullptr)) return kNoAction;
  nn::CnnWorkspace& ws = act_ws_;
  nn::cnn_load_frames(shape_, &frame, 1, ws.x0);
  nn::cnn_forward(shape_, online_, 1, extra, ws);
  if (q) std::memcpy(q, ws.q, sizeof(float) * shape_.actions);
  return argmax(ws.q, shape_.actions);
}

uint32_t DqnAgent::act_with_epsilon(const uint8_t* frame, const float* extra, float epsilon, Pcg32& rng) {
  if (!ready_ || frame == nullptr || (shape_.extra && extra == nullptr)) return kNoAction;
  // One uniform draw per decision whatever the outcome, so the stream stays aligned.
  if (rng.uniform() < epsilon) return rng.below(shape_.actions);
  return greedy(frame, extra);
}

uint32_t DqnAgent::act(const uint8_t* frame, const float* extra) {
  return act_with_epsilon(frame, extra, epsilon(), rng_);
}

void DqnAgent::begin_episode(const uint8_t* frame, const float* extra) {
  if (!ready_ || frame == nullptr || (shape_.extra && extra == nullptr)) return;
  replay_.begin_episode(frame, extra);
  ++episodes_;
}

void DqnAgent::observe(uint32_t action, float reward, const uint8_t* next_frame, const float* next_extra,
                       bool terminated) {
  if (!ready_ || action >= shape_.actions || !std::isfinite(reward) || next_frame == nullptr ||
      (shape_.extra && next_extra == nullptr))
    return;
  replay_.add_step(action, reward * config_.reward_scale, terminated, next_frame, next_extra);
  ++env_steps_;
  if (env_steps_ >= config_.learning_starts && env_steps_ % config_.train_every == 0 && replay_.size() > 0) {
    train_step();
    if (config_.target_tau > 0.0f) soft_update_target();
  }
  if (config_.target_tau == 0.0f && env_steps_ % config_.target_update_every == 0) update_target();
}

void DqnAgent::soft_update_target() {
  if (!ready_) return;
  const float tau = config_.target_tau;
  const size_t n = shape_.param_floats();
  float* t = target_;
  const float* o = online_;
  for (size_t i = 0; i < n; ++i) t[i] += tau * (o[i] - t[i]);
  if (config_.precision == nn::Precision::kBf16) nn::cnn_bf16_convert(shape_, target_, target_bf16_);
}

void DqnAgent::update_target() {
  if (!ready_) return;
  std::memcpy(target_, online_, shape_.param_bytes());
  if (config_.precision == nn::Precision::kBf16 && !bf16_stale_) nn::cnn_bf16_copy(shape_, online_bf16_, target_bf16_);
}

void DqnAgent::run_task(void* self, uint32_t task) { static_cast<DqnAgent*>(self)->train_rows(task); }

void DqnAgent::train_rows(uint32_t t) {
  Task& task = tasks_[t];
  const uint32_t b = per_task(config_);
  const uint32_t row0 = t * b;
  const uint32_t n = task_rows(config_, t);
  const uint32_t a_n = shape_.actions, k = shape_.extra;
  const float* ex = k ? extras_ + static_cast<size_t>(row0) * k : nullptr;
  const float* next_ex = k ? next_extras_ + static_cast<size_t>(row0) * k : nullptr;
  // The network passes of this precision (bf16: conv and fc1 products from the bf16 copies;
  // `grad_pass`: the pass the gradient is taken through, with fc1 in float32, cnn.h).
  auto forward = [&](const float* params, const nn::CnnBf16Weights& w, const float* extra, nn::CnnWorkspace& ws,
                     bool grad_pass) { nn::cnn_forward(shape_, params, n, extra, ws, products(w, task.bf16, grad_pass)); };
  // Targets: y = R + discount * max_a Q_target(s', a) (double DQN: Q_target(s', argmax_a Q(s', a)))
  // with R the (n-step) discounted reward sum and s' the state it ends in; discount is 0 at
  // termination (truncated transitions do bootstrap).
  nn::cnn_load_frames(shape_, next_frames_ + row0, n, task.act.x0);
  if (config_.double_dqn) {
    forward(online_, online_bf16_, next_ex, task.act, false);
    for (uint32_t i = 0; i < n; ++i) best_[row0 + i] = argmax(task.act.q + static_cast<size_t>(i) * a_n, a_n);
  }
  forward(target_, target_bf16_, next_ex, task.act, false);
  for (uint32_t i = 0; i < n; ++i) {
    const float* q = task.act.q + static_cast<size_t>(i) * a_n;
    const float next = q[config_.double_dqn ? best_[row0 + i] : argmax(q, a_n)];
    y_[row0 + i] += discount_[row0 + i] * next;
  }
  // Advantage learning: minus alpha x the taken action's gap below the greedy one at s, by the
  // target network.
  if (config_.advantage_alpha > 0.0f) {
    nn::cnn_load_frames(shape_, frames_ + row0, n, task.act.x0);
    forward(target_, target_bf16_, ex, task.act, false);
    for (uint32_t i = 0; i < n; ++i) {
      const float* q = task.act.q + static_cast<size_t>(i) * a_n;
      y_[row0 + i] -= config_.advantage_alpha * (q[argmax(q, a_n)] - q[actions_[row0 + i]]);
    }
  }
  // Online forward; Huber loss on the taken action's Q, averaged over the whole batch.
  nn::cnn_load_frames(shape_, frames_ + row0, n, task.learn.x0);
  forward(online_, online_bf16_, ex, task.learn, true);
  std::memset(task.learn.dq, 0, sizeof(float) * n * a_n);
  double loss = 0.0;
  for (uint32_t i = 0; i < n; ++i) {
    const float pred = task.learn.q[static_cast<size_t>(i) * a_n + actions_[row0 + i]];
    const float target = y_[row0 + i];
    loss += static_cast<double>(nn::huber_f32_forward(&pred, &target, 1, config_.huber_delta));
    float g;
    nn::huber_f32_backward(&pred, &target, 1, config_.huber_delta, &g);
    task.learn.dq[static_cast<size_t>(i) * a_n + actions_[row0 + i]] = g / static_cast<float>(config_.batch);
  }
  task.loss = loss;
  // Accumulate into the gradient block, which Adam (task 0) and the reduction (others) leave
  // zeroed. With one task the block is then the whole gradient but fc1's weight, and its norm
  // comes from the backward's kernels as they write it (no pass over the block).
  double* const sq = config_.tasks == 1 ? &task.grad_sq : nullptr;
  // fp32 (fc1_grad_in_adam): fc1's weight gradient is left to Adam (run_adam), which forms
  // it from task.learn.flat and task.learn.dz: the 8 MB tensor is never written, read and
  // cleared. bf16 forms it in the backward (its stored bf16 product).
  nn::cnn_backward(shape_, online_, n, task.learn, task.grads, true, sq, !fc1_grad_in_adam(config_),
                   products(online_bf16_, task.bf16, true));
}

// Sums the task gradients into tasks_[0].grads over this task's share of the block, and the
// share's squared norm.
void DqnAgent::run_reduce(void* self, uint32_t t) {
  DqnAgent& a = *static_cast<DqnAgent*>(self);
  size_t begin, end;
  share(a.shape_.param_floats(), t, a.config_.tasks, begin, end);
  float* g = a.tasks_[0].grads;
  // fc1's weight gradient formed in Adam is not in the block (zero in every task): skip it.
  const bool fused = fc1_grad_in_adam(a.config_);
  const size_t skip0 = fused ? a.shape_.tensor_offset(6) : end, skip1 = fused ? a.shape_.tensor_offset(7) : end;
  double sq = 0.0;
  auto reduce = [&](size_t from, size_t to) {
    if (from >= to) return;
    for (uint32_t other = 1; other < a.config_.tasks; ++other) {
      float* h = a.tasks_[other].grads;
      for (size_t i = from; i < to; ++i) {
        g[i] += h[i];
        h[i] = 0.0f;
      }
    }
    const float norm = nn::grad_norm_f32(g + from, to - from);
    sq += static_cast<double>(norm) * norm;
  };
  reduce(begin, end < skip0 ? end : skip0);
  reduce(begin > skip1 ? begin : skip1, end);
  a.partial_norm_[t] = sq;
}

void DqnAgent::run_adam(void* self, uint32_t t) {
  DqnAgent& a = *static_cast<DqnAgent*>(self);
  const nn::AdamCoefficients k = nn::AdamCoefficients::at(a.config_.adam, a.adam_t_);
  // bf16: the same update, and the bf16 copy of the new weights written in the same pass.
  if (a.config_.precision == nn::Precision::kBf16)
    return nn::adam_f32_step_bf16(k, a.grad_scale_, a.shape_, a.online_, a.tasks_[0].grads, a.adam_m_, a.adam_v_,
                                  a.online_bf16_, t, a.config_.tasks);
  // fp32: task 0 updates every tensor but fc1's weight (34 K floats on the paper network)
  // from the block; fc1's rows are shared out, their gradient formed in the update itself.
  const nn::CnnShape& s = a.shape_;
  const size_t w0 = s.tensor_offset(6), w1 = s.tensor_offset(7);
  float* g = a.tasks_[0].grads;
  if (t == 0) {
    nn::adam_f32_apply(k, a.grad_scale_, a.online_, g, a.adam_m_, a.adam_v_, w0, true);
    nn::adam_f32_apply(k, a.grad_scale_, a.online_ + w1, g + w1, a.adam_m_ + w1, a.adam_v_ + w1,
                       s.param_floats() - w1, true);
  }
  const uint32_t tasks = a.config_.tasks;
  const uint32_t r0 = static_cast<uint32_t>(static_cast<uint64_t>(s.hidden) * t / tasks);
  const uint32_t r1 = static_cast<uint32_t>(static_cast<uint64_t>(s.hidden) * (t + 1) / tasks);
  nn::linear_adam_f32(k, a.grad_scale_, a.fc1_factors_, a.online_ + w0, a.adam_m_ + w0, a.adam_v_ + w0, r0, r1);
}

float DqnAgent::train_step() {
  if (replay_.size() == 0) return 0.0f;  // nothing to learn from yet
  // All random draws happen here, on the calling thread, before any work is split.
  const uint32_t k = shape_.extra;
  for (uint32_t i = 0; i < config_.batch; ++i) {
    const uint32_t s = replay_.sample_index(rng_);
    const Transition tr = replay_.get(s);
    slots_[i] = s;
    frames_[i] = tr.frame;
    actions_[i] = tr.action;
    const ReplayBuffer::NStep ns = replay_.n_step_return(s, config_.n_step, config_.gamma);
    const Transition last = ns.last == s ? tr : replay_.get(ns.last);
    next_frames_[i] = last.next_frame;
    y_[i] = ns.ret;
    discount_[i] = ns.discount;
    if (k) {
      std::memcpy(extras_ + static_cast<size_t>(i) * k, tr.extra, sizeof(float) * k);
      std::memcpy(next_extras_ + static_cast<size_t>(i) * k, last.next_extra, sizeof(float) * k);
    }
  }
  refresh_bf16();
  const uint32_t tasks = config_.tasks;
  parallel_->run(&DqnAgent::run_task, this, tasks);
  double sq = 0.0, loss = 0.0;
  if (tasks == 1) {
    sq = tasks_[0].grad_sq;
  } else {
    parallel_->run(&DqnAgent::run_reduce, this, tasks);
    for (uint32_t t = 0; t < tasks; ++t) sq += partial_norm_[t];
  }
  for (uint32_t t = 0; t < tasks; ++t) loss += tasks_[t].loss;
  // fc1's weight gradient, not in the block: its squared norm from the batch's Gram
  // matrices (linear_adam.h), over the tasks' rows in batch order.
  if (fc1_grad_in_adam(config_)) sq += nn::linear_weight_grad_sq(fc1_factors_);
  last_grad_norm_ = static_cast<float>(std::sqrt(sq));
  grad_scale_ = config_.grad_clip_norm > 0.0f ? nn::clip_scale(last_grad_norm_, config_.grad_clip_norm) : 1.0f;
  ++adam_t_;
  parallel_->run(&DqnAgent::run_adam, this, tasks);
  ++grad_steps_;
  last_loss_ = static_cast<float>(loss / config_.batch);
  return last_loss_;
}

Result<size_t> DqnAgent::save(Span<uint8_t> out, bool with_replay) const {
  if (!ready_) return Status(StatusCode::kInvalidArgument, "dqn save: agent not initialised");
  if (out.size() < state_blob_bytes(shape_, config_, with_replay))
    return Status(StatusCode::kOutOfMemory, "dqn save: buffer smaller than state_blob_bytes()");
  BlobWriter w(out, kKind);
  const uint32_t sh[8] = {shape_.in_channels, shape_.in_size, shape_.conv1, shape_.conv2,
                          shape_.conv3,       shape_.hidden,  shape_.extra, shape_.actions};
  const uint32_t pf = static_cast<uint32_t>(shape_.param_floats());
  (void)w.add("shape", DType::kU32, Shape(8), sh);
  (void)w.add("online", DType::kF32, Shape(pf), online_);
  (void)w.add("target", DType::kF32, Shape(pf), target_);
  (void)w.add("adam.m", DType::kF32, Shape(pf), adam_m_);
  (void)w.add("adam.v", DType::kF32, Shape(pf), adam_v_);
  const uint64_t counters[kDqnCounterCount] = {env_steps_, grad_steps_, adam_t_, episodes_};
  (void)w.add("counters", DType::kU64, Shape(kDqnCounterCount), counters);
  const Pcg32State st = rng_.state();
  uint32_t spare_bits;
  std::memcpy(&spare_bits, &st.spare_normal, sizeof(spare_bits));
  const uint64_t rng[4] = {st.state, st.increment, spare_bits, st.has_spare_normal};
  (void)w.add("rng", DType::kU64, Shape(4), rng);
  const uint32_t precision = static_cast<uint32_t>(config_.precision);
  (void)w.add("precision", DType::kU32, Shape(1), &precision);
  if (with_replay) {
    const ReplayBuffer& r = replay_;
    const uint32_t slots = static_cast<uint32_t>(r.slots());
    (void)w.add("replay.frames", DType::kU8, Shape(slots, static_cast<uint32_t>(r.frame_bytes())), r.frames());
    if (shape_.extra) (void)w.add("replay.extra", DType::kF32, Shape(slots, shape_.extra), r.extras());
    (void)w.add("replay.reward", DType::kF32, Shape(slots), r.rewards());
    (void)w.add("replay.action", DType::kU32, Shape(slots), r.actions());
    (void)w.add("replay.flags", DType::kU8, Shape(slots), r.flags());
    uint64_t cur[3];
    r.cursor(cur);
    (void)w.add("replay.cursor", DType::kU64, Shape(3), cur);
  }
  return w.finish();
}

Status DqnAgent::load(Span<const uint8_t> blob) {
  if (!ready_) return Status(StatusCode::kInvalidArgument, "dqn load: agent not initialised");
  const Result<BlobReader> opened = BlobReader::open(blob, kKind);
  SF_RETURN_IF_ERROR(opened.status());
  const BlobReader& r = opened.value();
  uint32_t sh[8];
  SF_RETURN_IF_ERROR(r.read("shape", DType::kU32, Shape(8), sh));
  const uint32_t mine[8] = {shape_.in_channels, shape_.in_size, shape_.conv1, shape_.conv2,
                            shape_.conv3,       shape_.hidden,  shape_.extra, shape_.actions};
  if (std::memcmp(sh, mine, sizeof(sh)) != 0)
    return Status(StatusCode::kShapeMismatch, "dqn load: checkpoint is for another network shape");
  // Read everything into place only after every record is known to exist with the right
  // shape, so a bad checkpoint leaves the agent unchanged.
  const uint32_t pf = static_cast<uint32_t>(shape_.param_floats());
  const char* const blocks[4] = {"online", "target", "adam.m", "adam.v"};
  for (const char* name : blocks) {
    const Result<BlobTensor> t = r.find(name);
    SF_RETURN_IF_ERROR(t.status());
    if (t.value().dtype != DType::kF32 || t.value().shape != Shape(pf))
      return Status(StatusCode::kShapeMismatch, "dqn load: parameter block has the wrong size");
  }
  uint64_t counters[kDqnCounterCount], rng[4];
  SF_RETURN_IF_ERROR(r.read("counters", DType::kU64, Shape(kDqnCounterCount), counters));
  SF_RETURN_IF_ERROR(r.read("rng", DType::kU64, Shape(4), rng));
  SF_RETURN_IF_ERROR(read_precision(r).status());
  const bool with_replay = r.find("replay.cursor").is_ok();
  const uint32_t slots = static_cast<uint32_t>(replay_.slots());
  uint64_t cur[3] = {};
  if (with_replay) {
    SF_RETURN_IF_ERROR(r.read("replay.cursor", DType::kU64, Shape(3), cur));
    struct Expect {
      const char* name;
      DType dtype;
      Shape shape;
    };
    const Expect expect[5] = {
        {"replay.frames", DType::kU8, Shape(slots, static_cast<uint32_t>(replay_.frame_bytes()))},
        {"replay.reward", DType::kF32, Shape(slots)},
        {"replay.action", DType::kU32, Shape(slots)},
        {"replay.flags", DType::kU8, Shape(slots)},
        {"replay.extra", DType::kF32, Shape(slots, shape_.extra)}};
    for (int i = 0; i < (shape_.extra ? 5 : 4); ++i) {
      const Result<BlobTensor> f = r.find(expect[i].name);
      SF_RETURN_IF_ERROR(f.status());
      if (f.value().dtype != expect[i].dtype || f.value().shape != expect[i].shape)
        return Status(StatusCode::kShapeMismatch, "dqn load: replay buffer has another capacity or layout");
    }
  }
  SF_RETURN_IF_ERROR(r.read("online", DType::kF32, Shape(pf), online_));
  SF_RETURN_IF_ERROR(r.read("target", DType::kF32, Shape(pf), target_));
  SF_RETURN_IF_ERROR(r.read("adam.m", DType::kF32, Shape(pf), adam_m_));
  SF_RETURN_IF_ERROR(r.read("adam.v", DType::kF32, Shape(pf), adam_v_));
  if (with_replay) {
    SF_RETURN_IF_ERROR(r.read("replay.frames", DType::kU8, Shape(slots, static_cast<uint32_t>(replay_.frame_bytes())),
                              replay_.frames()));
    if (shape_.extra)
      SF_RETURN_IF_ERROR(r.read("replay.extra", DType::kF32, Shape(slots, shape_.extra), replay_.extras()));
    SF_RETURN_IF_ERROR(r.read("replay.reward", DType::kF32, Shape(slots), replay_.rewards()));
    SF_RETURN_IF_ERROR(r.read("replay.action", DType::kU32, Shape(slots), replay_.actions()));
    SF_RETURN_IF_ERROR(r.read("replay.flags", DType::kU8, Shape(slots), replay_.flags()));
    SF_RETURN_IF_ERROR(replay_.set_cursor(cur));
  }
  env_steps_ = counters[0];
  grad_steps_ = counters[1];
  adam_t_ = counters[2];
  episodes_ = counters[3];
  Pcg32State st;
  st.state = rng[0];
  st.increment = rng[1];
  const uint32_t spare_bits = static_cast<uint32_t>(rng[2]);
  std::memcpy(&st.spare_normal, &spare_bits, sizeof(spare_bits));
  st.has_spare_normal = static_cast<uint32_t>(rng[3]);
  rng_.set_state(st);
  // The checkpoint holds the float32 state only; this agent's precision rebuilds its copies.
  bf16_stale_ = true;
  refresh_bf16();
  return Status::ok();
}

Result<nn::Precision> DqnAgent::saved_precision(Span<const uint8_t> blob) {
  const Result<BlobReader> opened = BlobReader::open(blob, kKind);
  SF_RETURN_IF_ERROR(opened.status());
  return read_precision(opened.value());
}

}  // namespace rl
}  // namespace sf
