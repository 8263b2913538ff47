#include "slowfeat/nn/optim.h"

#include <cmath>
#include <limits>

#include "fixed_order_sum.h"
#include "optim_checks.h"

#if defined(__AVX512F__)
#include "adam_avx512.h"
#endif

namespace sf {
namespace nn {

namespace {

// What adam_f32_step refuses in its config and step number (optim.h, "Argument checks").
bool adam_config_ok(const AdamConfig& c, uint64_t t) {
  return t >= 1 && std::isfinite(c.lr) && c.beta1 >= 0.0f && c.beta1 < 1.0f && c.beta2 >= 0.0f && c.beta2 < 1.0f &&
         c.eps >= 0.0f && std::isfinite(c.eps);
}

}  // namespace

AdamCoefficients AdamCoefficients::at(const AdamConfig& c, uint64_t t) {
  if (!adam_config_ok(c, t)) {
    const float nan = std::numeric_limits<float>::quiet_NaN();
    return AdamCoefficients{nan, nan, nan, nan, nan, nan, nan};
  }
  const double bc1 = 1.0 - std::pow(static_cast<double>(c.beta1), static_cast<double>(t));
  const double bc2 = 1.0 - std::pow(static_cast<double>(c.beta2), static_cast<double>(t));
  return AdamCoefficients{static_cast<float>(c.lr / bc1), static_cast<float>(1.0 / std::sqrt(bc2)),
                          c.beta1, c.beta2, 1.0f - c.beta1, 1.0f - c.beta2, c.eps};
}

namespace {

// Updates n elements; clear (grads itself, or nullptr) is zeroed as it is read.
void adam_impl(const AdamCoefficients& k, float grad_scale, float* params, const float* grads, float* clear, float* m,
               float* v, size_t n) {
#if defined(__AVX512F__)
  adam_range(AdamLanes(k, grad_scale), params, grads, m, v, clear, n);
#else
  const float step = k.step, inv_sqrt_bc2 = k.inv_sqrt_bc2, b1 = k.b1, b2 = k.b2, a1 = k.a1, a2 = k.a2, eps = k.eps;
  for (size_t i = 0; i < n; ++i) {
    const float g = grads[i] * grad_scale;
    const float mi = b1 * m[i] + a1 * g;
    const float vi = b2 * v[i] + a2 * g * g;
    m[i] = mi;
    v[i] = vi;
    params[i] -= step * mi / (std::sqrt(vi) * inv_sqrt_bc2 + eps);
    if (clear) clear[i] = 0.0f;
  }
#endif
}

}  // namespace

namespace {

bool adam_args_ok(const AdamConfig& c, uint64_t t, float grad_scale, const float* params, const float* grads,
                  const float* m, const float* v, size_t n) {
  if (n != 0 && (params == nullptr || grads == nullptr || m == nullptr || v == nullptr)) return false;
  return adam_config_ok(c, t) && std::isfinite(grad_scale);
}

}  // namespace

// The coefficients come from AdamCoefficients::at(), which gives NaN ones for a config or
// step adam_f32_step refuses; those are refused here with the per-call arguments.
void adam_f32_apply(const AdamCoefficients& k, float grad_scale, float* params, float* grads, float* m, float* v,
                    size_t n, bool clear) {
  if (n != 0 && (params == nullptr || grads == nullptr || m == nullptr || v == nullptr)) return;
  if (!std::isfinite(grad_scale) || !detail::adam_coefficients_ok(k)) return;
  adam_impl(k, grad_scale, params, grads, clear ? grads : nullptr, m, v, n);
}

void adam_f32_step(const AdamConfig& c, uint64_t t, float grad_scale, float* params, const float* grads, float* m,
                   float* v, size_t n) {
  if (!adam_args_ok(c, t, grad_scale, params, grads, m, v, n)) return;
  adam_impl(AdamCoefficients::at(c, t), grad_scale, params, grads, nullptr, m, v, n);
}

void adam_f32_step_and_clear(const AdamConfig& c, uint64_t t, float grad_scale, float* params, float* grads, float* m,
                             float* v, size_t n) {
  if (!adam_args_ok(c, t, grad_scale, params, grads, m, v, n)) return;
  adam_impl(AdamCoefficients::at(c, t), grad_scale, params, grads, grads, m, v, n);
}

double detail::fixed_order_dot(const float* a, const float* b, size_t n) {
  float acc[16] = {};
  size_t i = 0;
  for (; i + 16 <= n; i += 16)
    for (int j = 0; j < 16; ++j) acc[j] += a[i + j] * b[i + j];
  double total = 0.0;
  for (; i < n; ++i) total += static_cast<double>(a[i]) * b[i];
  for (float x : acc) total += x;
  return total;
}

float grad_norm_f32(const float* g, size_t n) {
  if (g == nullptr && n != 0) return std::numeric_limits<float>::quiet_NaN();
  return static_cast<float>(std::sqrt(detail::fixed_order_sum_squares(g, n)));
}

float clip_scale(float norm, float max_norm) {
  const float s = max_norm / (norm + 1e-6f);
  return s < 1.0f ? s : 1.0f;
}

}  // namespace nn
}  // namespace sf
