// The O(1) check every function taking AdamCoefficients makes (optim.h, "Argument checks"),
// so that adam_f32_apply, adam_f32_step_bf16 and linear_adam_f32 refuse what adam_f32_step
// refuses: AdamCoefficients::at() gives NaN coefficients for t = 0 or a config adam_f32_step
// refuses, and these functions then do nothing.
#pragma once

#include <cmath>

#include "slowfeat/nn/optim.h"

namespace sf {
namespace nn {
namespace detail {

inline bool adam_coefficients_ok(const AdamCoefficients& k) {
  return !(std::isnan(k.step) || std::isnan(k.inv_sqrt_bc2) || std::isnan(k.b1) || std::isnan(k.b2) ||
           std::isnan(k.a1) || std::isnan(k.a2) || std::isnan(k.eps));
}

}  // namespace detail
}  // namespace nn
}  // namespace sf
