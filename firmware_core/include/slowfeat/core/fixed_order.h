// Float kernels in a fixed order of operations, for code that must compute the same bits on
// every IEEE-754 target (the on-device learner: rl/slow_feature_learner.h). Compiled without
// floating-point contraction (-ffp-contract=off, as firmware_core/CMakeLists.txt builds the
// learner's sources) they give identical results on the host, vectorised or not (four partial
// sums map onto SIMD lanes without reassociation), and on the Cortex-M7.
#pragma once

#include <cstdint>

namespace sf {

// a . b over n floats: four partial sums (i mod 4), combined as (s0 + s1) + (s2 + s3).
inline float dot_fixed_order(const float* a, const float* b, uint32_t n) {
  float s0 = 0.0f, s1 = 0.0f, s2 = 0.0f, s3 = 0.0f;
  uint32_t i = 0;
  for (; i + 4 <= n; i += 4) {
    s0 += a[i] * b[i];
    s1 += a[i + 1] * b[i + 1];
    s2 += a[i + 2] * b[i + 2];
    s3 += a[i + 3] * b[i + 3];
  }
  for (; i < n; ++i) s0 += a[i] * b[i];
  return (s0 + s1) + (s2 + s3);
}

}  // namespace sf
