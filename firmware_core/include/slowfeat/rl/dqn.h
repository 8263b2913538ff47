// DQN learner (Mnih et al. 2015) with the SPEC section 3 defaults: replay of 50,000
// transitions, Adam 1e-3, batch 32, gamma 0.99, Huber loss on the taken action's Q,
// gradient-norm clip 10, learning starts after 1,000 steps, one gradient step every 4
// environment steps, hard target copy every 1,000 steps, epsilon 1.0 -> 0.05 linearly,
// double DQN and n-step returns optional. All memory comes from one Arena at init
// (arena_bytes() says exactly how much); act/observe/train never allocate.
//
// Which defaults govern: DqnConfig{} is SPEC section 3, for a library user who builds a
// learner by hand. The `slowfeat` program and its profiles start from
// experiment::TrainConfig::default_dqn() instead (host_sim/src/experiment/train_config.cpp),
// which changes what the learning study chose (docs/learning.md); run.json records every value
// a run used.
//
// The loop a caller writes (the agent never touches the environment):
//
//   agent.begin_episode(frame, extra);                 // first observation of an episode
//   while (episode runs) {
//     a = agent.act(frame, extra);                     // epsilon from the schedule
//     (frame, reward, terminated, truncated) = env.step(a);
//     agent.observe(a, reward, frame, extra, terminated);
//   }
//
// observe() stores the transition and, on schedule, runs train_step() (every train_every
// steps once learning_starts steps are stored) and update_target() (every
// target_update_every steps). A time-limit truncation needs nothing special: the next
// begin_episode() ends the episode, and targets bootstrap through it.
//
// Acting and learning use separate workspaces, so greedy()/act*() may run between (or, from
// one thread, interleaved with) training steps without changing what training computes.
// Evaluation draws its epsilon decisions from a generator the caller passes in, never from
// the training generator: evaluating in the middle of a run leaves the run bit-identical.
#pragma once

#include <cstddef>
#include <cstdint>

#include "slowfeat/core/arena.h"
#include "slowfeat/core/blob.h"
#include "slowfeat/core/rng.h"
#include "slowfeat/core/status.h"
#include "slowfeat/nn/cnn.h"
#include "slowfeat/nn/cnn_bf16.h"
#include "slowfeat/nn/optim_bf16.h"
#include "slowfeat/nn/linear_adam.h"
#include "slowfeat/nn/optim.h"
#include "slowfeat/nn/precision.h"
#include "slowfeat/nn/parallel.h"
#include "slowfeat/rl/replay.h"

namespace sf {
namespace rl {

struct DqnConfig {
  uint32_t replay_capacity = 50000;
  uint32_t batch = 32;
  float gamma = 0.99f;
  nn::AdamConfig adam{};
  float huber_delta = 1.0f;
  float grad_clip_norm = 10.0f;      // <= 0 disables clipping
  uint64_t learning_starts = 1000;   // environment steps before the first gradient step
  uint32_t train_every = 4;          // environment steps per gradient step
  uint64_t target_update_every = 1000;
  // Polyak (soft) target: 0 = the hard copy every target_update_every steps (SPEC, Mnih et al.);
  // in (0, 1] the target moves by target_tau of the way to the online weights after every
  // gradient step instead (target_update_every is then unused).
  float target_tau = 0.0f;
  // Rewards are multiplied by this before they are stored: the regression targets' scale
  // against huber_delta (the environment's reward, Eq. 3, is unchanged; evaluation never
  // sees it).
  float reward_scale = 1.0f;
  float epsilon_start = 1.0f;
  float epsilon_end = 0.05f;
  // Steps of the linear decay. No default: it depends on the run's length (SPEC: 25% of the
  // run's environment steps), so init() refuses 0.
  uint64_t epsilon_decay_steps = 0;
  float eval_epsilon = 0.05f;        // act_eval()
  bool double_dqn = false;
  // Advantage learning (Bellemare et al. 2016, "Increasing the action gap"): the target
  // subtracts advantage_alpha x (max_b Q_target(s, b) - Q_target(s, a)), so that actions worse
  // than the greedy one lose value faster than plain Bellman targets let them; at the fixed
  // point the gaps are 1 / (1 - alpha) times wider and the greedy action is unchanged. For the
  // paper's reward, whose gaps are ~0.1 on values of 10-13 (docs/learning.md). In [0, 1);
  // 0 = plain targets (one more target forward per train step otherwise).
  float advantage_alpha = 0.0f;
  // n-step returns: the target sums up to n discounted rewards of the same episode and
  // bootstraps with gamma^m from the state m <= n steps later (1 = the paper's one-step DQN).
  uint32_t n_step = 1;
  uint32_t tasks = 1;                // split of one train step (1 or 2; 2 = both host cores)
  // Products of the train step: fp32, or bf16 (conv and fc1 GEMMs in bf16 with float32
  // accumulation, float32 master weights / gradients / Adam; AVX512-BF16 hosts only, init
  // says so elsewhere). Acting stays float32 either way. See slowfeat/nn/precision.h.
  nn::Precision precision = nn::Precision::kF32;
};

constexpr size_t kDqnCounterCount = 4;

// Argument checks: init() checks the whole config (ranges, every float finite), the shape
// (nn::check_cnn_shape) and the arena once, so the per-step calls check only what the caller
// hands them each step. act*/greedy() return kNoAction (q untouched, no random draw) before a
// successful init() or for a null frame (or null extra when shape.extra > 0);
// begin_episode()/observe() store and count nothing for those, or for an action outside
// 0..actions-1 or a NaN/Inf reward; train_step() returns 0 and update_target() does nothing
// before init(); save()/load() return kInvalidArgument before init().
class DqnAgent {
 public:
  static constexpr uint32_t kNoAction = 0xFFFFFFFFu;

  static constexpr uint32_t per_task(const DqnConfig& c) { return (c.batch + c.tasks - 1) / c.tasks; }
  // Learner memory, excluding the replay buffer: online, target, gradient (one per task) and
  // the two Adam moment blocks.
  static constexpr size_t learner_param_bytes(const nn::CnnShape& s, const DqnConfig& c) {
    return (4 + static_cast<size_t>(c.tasks)) * Arena::worst_case_bytes(s.param_bytes());
  }
  // Train path in bf16: each task's bf16 scratch, the bf16 copies of the online (forward and
  // backward layouts) and target (forward) weights.
  static constexpr size_t bf16_bytes(const nn::CnnShape& s, const DqnConfig& c) {
    return c.precision == nn::Precision::kBf16
               ? c.tasks * nn::CnnBf16Scratch::arena_bytes(s, per_task(c), true) +
                     nn::CnnBf16Weights::arena_bytes(s, true) + nn::CnnBf16Weights::arena_bytes(s, false)
               : 0;
  }
  static constexpr size_t workspace_bytes(const nn::CnnShape& s, const DqnConfig& c) {
    const uint32_t b = per_task(c);
    return c.tasks * (nn::CnnWorkspace::arena_bytes(s, b, true, keeps_im2col(c)) +
                      nn::CnnWorkspace::arena_bytes(s, b, false)) +
           nn::CnnWorkspace::arena_bytes(s, 1, false) + bf16_bytes(s, c) +
           2 * Arena::worst_case_bytes(c.batch * sizeof(void*)) +
           2 * Arena::worst_case_bytes(static_cast<size_t>(c.batch) * s.extra * sizeof(float)) +
           2 * Arena::worst_case_bytes(c.batch * sizeof(float)) +
           3 * Arena::worst_case_bytes(c.batch * sizeof(uint32_t)) + Arena::worst_case_bytes(2 * sizeof(double));
  }
  static constexpr size_t arena_bytes(const nn::CnnShape& s, const DqnConfig& c) {
    return learner_param_bytes(s, c) + workspace_bytes(s, c) +
           ReplayBuffer::arena_bytes(c.replay_capacity, s.frame_bytes(), s.extra);
  }
  // Size of a learner checkpoint blob (with or without the replay buffer).
  static constexpr size_t state_blob_bytes(const nn::CnnShape& s, const DqnConfig& c, bool with_replay) {
    size_t r = blob_record_bytes(8 * sizeof(uint32_t)) + 4 * blob_record_bytes(s.param_bytes()) +
               blob_record_bytes(kDqnCounterCount * sizeof(uint64_t)) + blob_record_bytes(4 * sizeof(uint64_t)) +
               blob_record_bytes(sizeof(uint32_t));
    if (with_replay) {
      const size_t slots = ReplayBuffer::slots_for(c.replay_capacity);
      r += blob_record_bytes(slots * s.frame_bytes()) + blob_record_bytes(slots * sizeof(float)) +
           blob_record_bytes(slots * sizeof(uint32_t)) + blob_record_bytes(slots) + blob_record_bytes(3 * sizeof(uint64_t));
      if (s.extra) r += blob_record_bytes(slots * sizeof(float) * s.extra);
    }
    return blob_bytes_for(r);
  }

  // `init_rng` draws the initial weights; `rng` (copied) drives exploration and sampling.
  // `parallel` must outlive the agent and offer config.tasks workers (nullptr: serial).
  Status init(const nn::CnnShape& shape, const DqnConfig& config, Arena& arena, Pcg32& init_rng, const Pcg32& rng,
              nn::ParallelFor* parallel = nullptr);

  // Action of the training policy: epsilon from the schedule at the current step, the draw
  // from the training generator.
  uint32_t act(const uint8_t* frame, const float* extra);
  // Epsilon-greedy action with the given epsilon and generator (one uniform draw per call,
  // plus one for the random action when it is taken). Leaves the training state untouched.
  uint32_t act_with_epsilon(const uint8_t* frame, const float* extra, float epsilon, Pcg32& rng);
  // Evaluation policy: act_with_epsilon with config.eval_epsilon.
  uint32_t act_eval(const uint8_t* frame, const float* extra, Pcg32& rng) {
    return act_with_epsilon(frame, extra, config_.eval_epsilon, rng);
  }
  // Greedy action of the online network; q (if not null) receives the Q-values [actions].
  // `extra` is [shape.extra] floats (nullptr when extra == 0).
  uint32_t greedy(const uint8_t* frame, const float* extra, float* q = nullptr);

  // Episode bookkeeping: the first observation, then one observe() per environment step.
  // A time-limit truncation needs nothing special (the next begin_episode ends the episode;
  // targets bootstrap through it); `terminated` stops bootstrapping.
  void begin_episode(const uint8_t* frame, const float* extra);
  void observe(uint32_t action, float reward, const uint8_t* next_frame, const float* next_extra, bool terminated);

  // One gradient step on a sampled batch (observe() calls it on schedule). Returns the loss;
  // a no-op returning 0 while the replay holds no transition.
  float train_step();
  // Hard copy online -> target (every target_update_every steps when target_tau is 0).
  void update_target();
  // target += target_tau * (online - target) (after every gradient step when target_tau > 0).
  void soft_update_target();

  float epsilon() const { return schedule_.at(env_steps_); }
  uint64_t env_steps() const { return env_steps_; }
  uint64_t grad_steps() const { return grad_steps_; }
  uint64_t episodes() const { return episodes_; }
  float last_loss() const { return last_loss_; }
  float last_grad_norm() const { return last_grad_norm_; }
  const nn::CnnShape& shape() const { return shape_; }
  const DqnConfig& config() const { return config_; }
  // Writable weights: the bf16 copy is then rebuilt from them at the next train step.
  float* online() {
    bf16_stale_ = true;
    return online_;
  }
  const float* online() const { return online_; }
  const float* target() const { return target_; }
  ReplayBuffer& replay() { return replay_; }

  // Whole learner state in the versioned blob format (kind "dqn-learner"): network, target,
  // Adam moments, counters, RNG state and, optionally, the replay buffer.
  Result<size_t> save(Span<uint8_t> out, bool with_replay) const;
  // Restores a state saved by an agent of the same shape and replay capacity, in either
  // precision: the state is float32, and this agent goes on in its own config().precision.
  Status load(Span<const uint8_t> blob);
  // The precision the checkpoint was written with (fp32 for checkpoints older than the
  // record), so that a driver resuming a run can configure the agent as it was.
  static Result<nn::Precision> saved_precision(Span<const uint8_t> blob);

 private:
  struct Task {
    nn::CnnWorkspace learn;
    nn::CnnWorkspace act;
    nn::CnnBf16Scratch bf16;  // precision bf16 only
    float* grads = nullptr;
    double loss = 0.0;
    double grad_sq = 0.0;     // one task: the gradient's squared norm, from the backward
  };
  // The learning workspaces keep each layer's im2col for backward only in fp32 (the bf16
  // backward packs its own operands from the layer inputs).
  static constexpr bool keeps_im2col(const DqnConfig& c) { return c.precision == nn::Precision::kF32; }
  // fp32 forms fc1's weight gradient inside Adam (linear_adam.h); bf16 stores it as a bf16
  // product (faster there, docs/network.md).
  static constexpr bool fc1_grad_in_adam(const DqnConfig& c) { return c.precision == nn::Precision::kF32; }
  // Rows of the batch that task t learns from: [t * per_task, + task_rows).
  static constexpr uint32_t task_rows(const DqnConfig& c, uint32_t t) {
    return (t + 1) * per_task(c) <= c.batch ? per_task(c) : c.batch - t * per_task(c);
  }
  // The products of this learner's passes (cnn.h): float32, or bf16 from `w` (precision bf16).
  nn::CnnProducts products(const nn::CnnBf16Weights& w, nn::CnnBf16Scratch& scratch, bool fc1_f32) const {
    return config_.precision == nn::Precision::kBf16 ? nn::CnnProducts{&w, &scratch, fc1_f32} : nn::CnnProducts{};
  }
  void refresh_bf16();
  static void run_task(void* self, uint32_t task);
  static void run_reduce(void* self, uint32_t task);
  static void run_adam(void* self, uint32_t task);
  void train_rows(uint32_t task);

  nn::CnnShape shape_{};
  DqnConfig config_{};
  EpsilonSchedule schedule_{};
  nn::SerialFor serial_;
  nn::ParallelFor* parallel_ = nullptr;
  Task tasks_[2];
  nn::CnnWorkspace act_ws_;     // batch-1 acting, never shared with training
  float* online_ = nullptr;
  float* target_ = nullptr;
  float* adam_m_ = nullptr;
  float* adam_v_ = nullptr;
  nn::CnnBf16Weights online_bf16_;  // precision bf16: refreshed by every Adam step
  nn::CnnBf16Weights target_bf16_;  // copied from online_bf16_ with the target
  bool bf16_stale_ = false;         // the copies must be rebuilt from online_ / target_
  ReplayBuffer replay_;
  Pcg32 rng_;
  // Per-batch scratch.
  const uint8_t** frames_ = nullptr;
  const uint8_t** next_frames_ = nullptr;
  float* extras_ = nullptr;
  float* next_extras_ = nullptr;
  float* y_ = nullptr;         // rewards, then targets
  float* discount_ = nullptr;  // bootstrap factor: gamma^m, 0 at termination
  uint32_t* slots_ = nullptr;
  uint32_t* actions_ = nullptr;
  uint32_t* best_ = nullptr;   // double DQN: argmax of the online net on s'
  double* partial_norm_ = nullptr;
  // fc1_grad_in_adam: Adam forms fc1's weight gradient from each task's fc1 input and output
  // gradient, which stay where init() put them (learn.flat, learn.dz), so this is set once.
  nn::LinearGradFactors fc1_factors_{};
  float grad_scale_ = 1.0f;
  uint64_t env_steps_ = 0;
  uint64_t grad_steps_ = 0;
  uint64_t adam_t_ = 0;
  uint64_t episodes_ = 0;
  float last_loss_ = 0.0f;
  float last_grad_norm_ = 0.0f;
  bool ready_ = false;  // init() succeeded
};

}  // namespace rl
}  // namespace sf
