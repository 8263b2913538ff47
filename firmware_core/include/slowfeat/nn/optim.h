// Adam (Kingma & Ba 2015, PyTorch's formulation) and gradient-norm clipping over flat
// parameter / gradient / moment blocks of the same layout.
#pragma once

#include <cstddef>
#include <cstdint>

namespace sf {
namespace nn {

struct AdamConfig {
  float lr = 1e-3f;  // SPEC section 3: 0.001, no decay
  float beta1 = 0.9f;
  float beta2 = 0.999f;
  float eps = 1e-8f;
};

// The step-t constants of the update below (bias corrections folded in), computed once per
// step so that the update can run over pieces of the block (see adam_f32_apply).
struct AdamCoefficients {
  float step;          // lr / (1 - beta1^t)
  float inv_sqrt_bc2;  // 1 / sqrt(1 - beta2^t)
  float b1, b2, a1, a2, eps;
  // All NaN for t = 0 or a config adam_f32_step refuses; the functions taking coefficients
  // (adam_f32_apply, adam_f32_step_bf16, linear_adam_f32) then do nothing.
  static AdamCoefficients at(const AdamConfig& c, uint64_t t);
};

// Argument checks (O(1) per call, the loops are O(n)): the step functions do nothing (params
// and moments untouched) for a null block when n > 0, t = 0 (no bias correction exists), a
// config that is not finite lr, betas in [0, 1), finite eps >= 0, or a NaN/Inf grad_scale.
// adam_f32_apply refuses the same per-call arguments and NaN coefficients (AdamCoefficients::at).
// grad_norm_f32 returns NaN for a null block with n > 0. clip_scale cannot fail: it needs
// max_norm > 0 (DqnConfig disables clipping before calling it) and gives 1 for a NaN norm
// (the NaN stays in the gradient it would scale, where the caller's check sees it).
//
// One Adam step t (1-based, after increment) with gradients scaled by `grad_scale` (the
// clipping factor, fused here to save a pass over memory):
//   g = scale * grad; m = b1 m + (1-b1) g; v = b2 v + (1-b2) g^2
//   p -= (lr / (1 - b1^t)) * m / (sqrt(v) / sqrt(1 - b2^t) + eps)        (torch.optim.Adam)
void adam_f32_step(const AdamConfig& c, uint64_t t, float grad_scale, float* params, const float* grads, float* m,
                   float* v, size_t n);
// The same step, then grads = 0 in the same pass (for gradients accumulated by the next
// backward: cheaper than a separate memset of the block).
void adam_f32_step_and_clear(const AdamConfig& c, uint64_t t, float grad_scale, float* params, float* grads, float* m,
                             float* v, size_t n);

// The update of adam_f32_step over n elements with precomputed coefficients, grads zeroed
// after use when `clear`. Elementwise: running it piece by piece gives the same bits.
void adam_f32_apply(const AdamCoefficients& k, float grad_scale, float* params, float* grads, float* m, float* v,
                    size_t n, bool clear);

// L2 norm of a gradient block (fixed summation order: deterministic).
float grad_norm_f32(const float* grads, size_t n);
// torch.nn.utils.clip_grad_norm_'s factor: min(1, max_norm / (norm + 1e-6)).
float clip_scale(float norm, float max_norm);

}  // namespace nn
}  // namespace sf
