// Learning on the controller from slow features (SPEC section 5 on the device): the frozen
// int8 backbone's hidden activations stream into IncSFA (features/incsfa.h), and a small DQN
// head (feature_dqn.h) learns Q-values from the k slowest features, from a ring of
// transitions in RAM.
//
// The ring stores each state as the backbone's int8 hidden layer (D bytes, frames stored once
// as in replay.h), not as features: IncSFA keeps changing while it runs, so features are
// computed when a batch is sampled, through a snapshot of the IncSFA map (a k x D Projection
// refreshed every snapshot_every steps, so a batch costs k*D MACs per state instead of
// IncSFA's D*K + K*k). Gradient steps start once the first snapshot exists.
//
// Per environment step: one IncSFA update, the transition stored, and on schedule one head
// gradient step (batch sampled uniformly, features of s and s', head forward/backward, Adam).
#pragma once

#include <cstddef>
#include <cstdint>

#include "slowfeat/core/arena.h"
#include "slowfeat/core/rng.h"
#include "slowfeat/core/status.h"
#include "slowfeat/features/incsfa.h"
#include "slowfeat/features/projection.h"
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
};

class SlowFeatureLearner {
 public:
  static size_t arena_bytes(const SlowFeatureLearnerConfig& c);
  // Checks the config (incsfa.input_dim == state_dim, incsfa.output_dim == head.features).
  Status init(const SlowFeatureLearnerConfig& c, Arena& arena, Pcg32& init_rng, const Pcg32& rng);

  // The first state of an episode (D int8 values).
  Status begin_episode(const int8_t* state);
  // One environment step from the latest state. `episode_end`: terminated or truncated (the
  // next call must be begin_episode). Sets *trained when a gradient step ran.
  Status observe(uint32_t action, float reward, const int8_t* next_state, bool terminated, bool episode_end,
                 bool* trained = nullptr);

  // The head's greedy action (and Q-values, if q != nullptr) for a state, through the current
  // snapshot; 0 before the first snapshot.
  uint32_t greedy(const int8_t* state, float* q = nullptr);
  // Slow features of a state through the snapshot (k floats).
  void features(const int8_t* state, float* out);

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

}  // namespace rl
}  // namespace sf
