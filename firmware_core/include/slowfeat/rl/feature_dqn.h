// A small DQN head over feature vectors (k inputs -> H hidden units, ReLU -> actions, or a
// linear head with H = 0), for learning on the controller from slow features. Float32, not
// fixed point: the Cortex-M7 has a single-precision FPU with a one-cycle multiply-accumulate,
// the head is tiny (k*H + H*A weights), and its gradients and Adam moments span more orders
// of magnitude than a fixed-point format holds without per-tensor rescaling.
//
// Training as the main DQN (SPEC section 3): Huber loss on the taken action's Q against
// r + gamma * (1 - terminated) * max_a' Q_target(s', a'), gradient-norm clipping, Adam, a hard
// target copy every target_update_every gradient steps. Built from the nn layers (linear,
// ReLU, Huber, Adam); all memory from one Arena at init; train_batch() allocates nothing.
#pragma once

#include <cstddef>
#include <cstdint>

#include "slowfeat/core/arena.h"
#include "slowfeat/core/rng.h"
#include "slowfeat/core/status.h"
#include "slowfeat/nn/gemm.h"
#include "slowfeat/nn/optim.h"

namespace sf {
namespace rl {

struct FeatureDqnConfig {
  uint32_t features = 16;  // k
  uint32_t hidden = 32;    // H; 0 = linear head
  uint32_t actions = 9;
  uint32_t batch = 32;
  float gamma = 0.99f;
  nn::AdamConfig adam{};
  float huber_delta = 1.0f;
  float grad_clip_norm = 10.0f;  // <= 0: no clipping
  uint32_t target_update_every = 250;  // gradient steps
};

class FeatureDqn {
 public:
  // Floats of one parameter block (W1, b1, W2, b2; or W, b for a linear head).
  static constexpr size_t param_floats(const FeatureDqnConfig& c) {
    return c.hidden ? static_cast<size_t>(c.hidden) * c.features + c.hidden + static_cast<size_t>(c.actions) * c.hidden +
                          c.actions
                    : static_cast<size_t>(c.actions) * c.features + c.actions;
  }
  static size_t arena_bytes(const FeatureDqnConfig& c);

  // PyTorch's default initialisation of each layer (uniform +-1/sqrt(fan_in)) from init_rng.
  Status init(const FeatureDqnConfig& c, Arena& arena, Pcg32& init_rng);

  // Online Q-values of one feature vector (k floats) into q (actions floats).
  void q_values(const float* features, float* q);
  uint32_t greedy(const float* features);

  // One gradient step on a batch (config.batch rows): s, s2 [B][k], a [B], r [B],
  // not_done [B] (0 at termination). Returns the mean Huber loss.
  float train_batch(const float* s, const uint32_t* a, const float* r, const float* not_done, const float* s2);
  void update_target();

  uint64_t grad_steps() const { return steps_; }
  float last_loss() const { return last_loss_; }
  const FeatureDqnConfig& config() const { return c_; }
  const float* online() const { return online_; }

 private:
  // Forward of n rows through `params`; leaves the hidden layer in h1_ (when H > 0), Q in q.
  void forward(const float* params, const float* x, uint32_t n, float* q);

  FeatureDqnConfig c_{};
  float* online_ = nullptr;
  float* target_ = nullptr;
  float* grads_ = nullptr;
  float* m_ = nullptr;
  float* v_ = nullptr;
  float* h1_ = nullptr;   // [B][H]
  float* q_ = nullptr;    // [B][A]
  float* q2_ = nullptr;   // [B][A] target net on s'
  float* dq_ = nullptr;   // [B][A]
  float* dh1_ = nullptr;  // [B][H]
  float* pred_ = nullptr; // [B]
  float* y_ = nullptr;    // [B]
  nn::GemmScratch gemm_;
  uint64_t steps_ = 0;
  float last_loss_ = 0.0f;
};

}  // namespace rl
}  // namespace sf
