// Learning on the controller from slow features (SPEC section 5 on the device): the frozen
// int8 backbone's hidden activations stream into IncSFA (features/incsfa.h), and a small DQN
// head (feature_dqn.h) learns Q-values from the k slowest features, from a ring of
// transitions in RAM.
//
// The ring stores each state as the backbone's int8 hidden layer (D bytes, frames stored once
// as in replay.h), not as features: IncSFA keeps changing while it runs, so features are
// computed when a batch is sampled, through a snapshot of the IncSFA map (a k x D Projection
// refreshed every snapshot_every steps, so a batch costs k*D MACs per state instead of
// IncSFA's D*K + K*k). Gradient steps start once the first snapshot exists; a refresh and a
// gradient step never share a step (the longest step is the board's budget).
//
// Per environment step: one IncSFA update, the transition stored, and on schedule one head
// gradient step (batch sampled uniformly, features of s and s', head forward/backward, Adam).
//
// SlowFeatureAgent puts the frozen int8 backbone (quant/policy_runner.h) in front: frame in,
// epsilon-greedy action out, learning as it goes. It is the whole on-device learner, and the
// one implementation of it: the host's `controller` transfer mode and the board's
// hardware-in-the-loop image both step this class, and with the same generators they compute
// the same bits (every float operation here and in IncSFA / the head is a fixed-order loop
// compiled without contraction; no libm beyond sqrt).
#pragma once

#include <cstddef>
#include <cstdint>

#include "slowfeat/core/arena.h"
#include "slowfeat/core/rng.h"
#include "slowfeat/core/status.h"
#include "slowfeat/features/incsfa.h"
#include "slowfeat/features/projection.h"
#include "slowfeat/core/span.h"
#include "slowfeat/quant/model.h"
#include "slowfeat/quant/policy_runner.h"
#include "slowfeat/quant/requant.h"
#include "slowfeat/rl/feature_dqn.h"
#include "slowfeat/rl/replay.h"

namespace sf {
namespace rl {

struct SlowFeatureLearnerConfig {
  uint32_t state_dim = 0;          // D: the backbone's hidden units
  quant::ActQuant state_quant{};   // dequantisation of the int8 states
  features::IncSfaParams incsfa{}; // input_dim = D, output_dim = head.features
  FeatureDqnConfig head{};
  uint32_t replay_capacity = 1000; // transitions
  uint32_t train_every = 4;        // environment steps per gradient step
  uint32_t learning_starts = 200;  // environment steps before the first snapshot / gradient step
  uint32_t snapshot_every = 100;   // environment steps between refreshes of the feature map
  EpsilonSchedule epsilon{};       // act(): exploration by environment step
};

// The blob of what greedy() uses (the feature-map snapshot and the head's online weights):
// the `controller` mode's model checkpoints. Records "meta" u32[4] {D, k, H, actions},
// "state_quant" f32[2] {scale, zero point}, "mean" f32[D], "matrix" f32[k, D], "values"
// f64[k], "head" f32[param_floats].
constexpr const char* kControllerHeadBlobKind = "controller-head";

class SlowFeatureLearner {
 public:
  static size_t arena_bytes(const SlowFeatureLearnerConfig& c);
  // Checks the config (incsfa.input_dim == state_dim, incsfa.output_dim == head.features).
  // init_rng draws the initial IncSFA vectors and head weights; `rng` (replay sampling) and
  // `act_rng` (exploration) are copied in.
  Status init(const SlowFeatureLearnerConfig& c, Arena& arena, Pcg32& init_rng, const Pcg32& rng,
              const Pcg32& act_rng);

  // The first state of an episode (D int8 values).
  Status begin_episode(const int8_t* state);
  // One environment step from the latest state. `episode_end`: terminated or truncated (the
  // next call must be begin_episode). Sets *trained when a gradient step ran.
  Status observe(uint32_t action, float reward, const int8_t* next_state, bool terminated, bool episode_end,
                 bool* trained = nullptr);

  // The head's greedy action (and Q-values, if q != nullptr) for a state, through the current
  // snapshot; 0 (and zero Q-values) before the first snapshot or for a null state; 0 and q
  // untouched before init().
  uint32_t greedy(const int8_t* state, float* q = nullptr);
  // Slow features of a state through the snapshot (k floats); nothing written before the first
  // snapshot or for a null pointer.
  void features(const int8_t* state, float* out);
  // Epsilon-greedy on the head: with probability epsilon.at(env_steps()) a uniform action
  // (from act_rng), else greedy(). 0 for a null state or before init().
  uint32_t act(const int8_t* state);
  float epsilon() const { return c_.epsilon.at(env_steps_); }

  // The greedy policy as a blob (kControllerHeadBlobKind); kInvalidArgument before the
  // first snapshot, kOutOfMemory for a short `out`.
  static size_t policy_blob_bytes(const SlowFeatureLearnerConfig& c);
  Result<size_t> save_policy(Span<uint8_t> out) const;
  // Loads a saved policy into the snapshot and the head (for evaluating a checkpoint): the
  // blob must have this learner's D, k, H, actions and state quantisation (kShapeMismatch);
  // a damaged one is refused (kCorrupt, ...) and changes nothing.
  Status load_policy(Span<const uint8_t> blob);
  // The same from arrays (mean [D], matrix [k x D], values [k], head [param_floats]): a
  // policy received from the board. Non-finite values: kCorrupt, nothing changed.
  Status set_policy(const float* mean, const float* matrix, const double* values, const float* head);
  const features::Projection& snapshot() const { return snapshot_; }
  const SlowFeatureLearnerConfig& config() const { return c_; }

  bool has_snapshot() const { return has_snapshot_; }
  uint64_t env_steps() const { return env_steps_; }
  const FeatureDqn& head() const { return head_; }
  const features::IncSfa& incsfa() const { return incsfa_; }
  const ReplayBuffer& replay() const { return replay_; }

 private:
  Status see(const int8_t* state);  // dequantise and update IncSFA
  void train();

  SlowFeatureLearnerConfig c_{};
  features::IncSfa incsfa_;
  features::Projection snapshot_{};
  FeatureDqn head_;
  ReplayBuffer replay_;
  Pcg32 rng_;
  Pcg32 act_rng_;
  bool has_snapshot_ = false;
  uint64_t env_steps_ = 0;
  float* x_ = nullptr;         // [D] dequantised state
  float* s_ = nullptr;         // [B][k]
  float* s2_ = nullptr;        // [B][k]
  uint32_t* a_ = nullptr;      // [B]
  float* r_ = nullptr;         // [B]
  float* not_done_ = nullptr;  // [B]
  float* f_ = nullptr;         // [k] features of one state
};

// The frozen int8 backbone and the learner, stepped frame by frame. The backbone is a
// QuantPolicy without transfer (the source network's export); its hidden layer (fc1's int8
// output) is the learner's state.
class SlowFeatureAgent {
 public:
  // Learner arena bytes for `c` (its state_dim and state_quant are filled in by init from
  // the backbone); the inference arena is PolicyRunner::arena_bytes(backbone, path).
  static size_t learner_arena_bytes(const SlowFeatureLearnerConfig& c) { return SlowFeatureLearner::arena_bytes(c); }
  // `c.state_dim`, `c.state_quant` and `c.incsfa.input_dim` are taken from the backbone.
  // Refuses a transfer policy or one with external inputs (kInvalidArgument).
  Status init(const quant::QuantPolicy& backbone, Span<uint8_t> inference_arena, quant::KernelPath path,
              SlowFeatureLearnerConfig c, Arena& learner_arena, Pcg32& init_rng, const Pcg32& rng,
              const Pcg32& act_rng);

  // The first frame of an episode: the action to take.
  Status begin_episode(const uint8_t* frame, uint32_t* action);
  // The outcome of the last action: reward, the frame it led to, terminated (goal reached) and
  // episode_end (terminated or truncated). Unless the episode ended, *action is the next one.
  Status step(float reward, const uint8_t* frame, bool terminated, bool episode_end, uint32_t* action,
              bool* trained = nullptr);
  // Greedy action of a frame through the current snapshot and head (evaluation).
  Status greedy(const uint8_t* frame, uint32_t* action);

  SlowFeatureLearner& learner() { return learner_; }
  const SlowFeatureLearner& learner() const { return learner_; }
  const quant::PolicyRunner& runner() const { return runner_; }
  // Set between begin_episode() and the end of the episode.
  bool in_episode() const { return in_episode_; }

  // Called between the backbone and the learner: the board's instruction counter marks them.
  using StepHook = void (*)(void* context, const char* step);
  void set_step_hook(StepHook hook, void* context) {
    hook_ = hook;
    hook_context_ = context;
  }

 private:
  quant::PolicyRunner runner_;
  SlowFeatureLearner learner_;
  uint32_t last_action_ = 0;
  bool in_episode_ = false;
  StepHook hook_ = nullptr;
  void* hook_context_ = nullptr;
};

}  // namespace rl
}  // namespace sf
