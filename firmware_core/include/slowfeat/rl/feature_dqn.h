// A small DQN head over feature vectors (k inputs -> H hidden units, ReLU -> actions, or a
// linear head with H = 0), for learning on the controller from slow features. Float32, not
// fixed point: the Cortex-M7 has a single-precision FPU with a one-cycle multiply-accumulate,
// the head is tiny (k*H + H*A weights), and its gradients and Adam moments span more orders
// of magnitude than a fixed-point format holds without per-tensor rescaling.
//
// Training as the main DQN (SPEC section 3): Huber loss on the taken action's Q against
// r + gamma * (1 - terminated) * max_a' Q_target(s', a'), gradient-norm clipping, Adam, a hard
// target copy every target_update_every gradient steps. All memory from one Arena at init;
// train_batch() allocates nothing.
//
// Arithmetic: its own small fixed-order loops (not the nn GEMM, whose host build is AVX-512
// with a blocking of its own), no libm beyond sqrt, and compiled without floating-point
// contraction, so that the head computes the same bits on the host and on the Cortex-M7 (the
// hardware-in-the-loop run checks it: docs/controller.md).
#pragma once

#include <cstddef>
#include <cstdint>

#include "slowfeat/core/arena.h"
#include "slowfeat/core/rng.h"
#include "slowfeat/core/status.h"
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
  float last_grad_norm() const { return last_norm_; }  // before clipping
  const FeatureDqnConfig& config() const { return c_; }
  const float* online() const { return online_; }
  // Replaces the online (and target) weights by param_floats() values: a trained head loaded
  // for evaluation. kInvalidArgument before init() or for a null pointer; NaN/Inf: kNumerical.
  Status load_online(const float* params);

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
  uint64_t steps_ = 0;
  double beta1_pow_ = 1.0, beta2_pow_ = 1.0;  // Adam's beta^t
  float last_loss_ = 0.0f;
  float last_norm_ = 0.0f;
};

}  // namespace rl
}  // namespace sf
