// Private to src/nn: the Adam update of 16 floats in AVX-512, the arithmetic of
// adam_f32_apply written out (the same operations in the same order as the compiler makes of
// optim.cpp's scalar loop, one FMA each for the moments and the denominator), so that the
// fused bf16 pass (optim_bf16.cpp) and the float32 step give identical bits. Internal
// linkage: included by translation units compiled for different instruction sets.
#pragma once

#include <immintrin.h>

#include "slowfeat/nn/optim.h"

namespace sf {
namespace nn {
namespace {

struct AdamLanes {
  __m512 step, inv_sqrt_bc2, b1, b2, a1, a2, eps, scale;
  AdamLanes(const AdamCoefficients& k, float grad_scale)
      : step(_mm512_set1_ps(k.step)),
        inv_sqrt_bc2(_mm512_set1_ps(k.inv_sqrt_bc2)),
        b1(_mm512_set1_ps(k.b1)),
        b2(_mm512_set1_ps(k.b2)),
        a1(_mm512_set1_ps(k.a1)),
        a2(_mm512_set1_ps(k.a2)),
        eps(_mm512_set1_ps(k.eps)),
        scale(_mm512_set1_ps(grad_scale)) {}
};

// Updates 16 floats at p, m, v from the unscaled gradient lanes g; returns the new p. (The
// gradient may come from memory or straight from a GEMM tile's registers, linear_adam.cpp.)
inline __m512 adam_lanes_of(const AdamLanes& k, float* p, __m512 g, float* m, float* v) {
  const __m512 gs = _mm512_mul_ps(g, k.scale);
  const __m512 mi = _mm512_fmadd_ps(_mm512_loadu_ps(m), k.b1, _mm512_mul_ps(k.a1, gs));
  const __m512 vi = _mm512_fmadd_ps(_mm512_loadu_ps(v), k.b2, _mm512_mul_ps(_mm512_mul_ps(k.a2, gs), gs));
  const __m512 den = _mm512_fmadd_ps(_mm512_sqrt_ps(vi), k.inv_sqrt_bc2, k.eps);
  const __m512 pn = _mm512_sub_ps(_mm512_loadu_ps(p), _mm512_div_ps(_mm512_mul_ps(mi, k.step), den));
  _mm512_storeu_ps(m, mi);
  _mm512_storeu_ps(v, vi);
  _mm512_storeu_ps(p, pn);
  return pn;
}

// The same on the lanes of `mask` only (a row's last partial vector); zero elsewhere.
// Masked stores are slow on some CPUs (Zen), hence two functions, not one with a mask.
inline __m512 adam_lanes_of_masked(const AdamLanes& k, float* p, __m512 g, float* m, float* v, __mmask16 mask) {
  const __m512 gs = _mm512_mul_ps(g, k.scale);
  const __m512 mi = _mm512_fmadd_ps(_mm512_maskz_loadu_ps(mask, m), k.b1, _mm512_mul_ps(k.a1, gs));
  const __m512 vi = _mm512_fmadd_ps(_mm512_maskz_loadu_ps(mask, v), k.b2, _mm512_mul_ps(_mm512_mul_ps(k.a2, gs), gs));
  const __m512 den = _mm512_fmadd_ps(_mm512_sqrt_ps(vi), k.inv_sqrt_bc2, k.eps);
  const __m512 pn = _mm512_sub_ps(_mm512_maskz_loadu_ps(mask, p), _mm512_div_ps(_mm512_mul_ps(mi, k.step), den));
  _mm512_mask_storeu_ps(m, mask, mi);
  _mm512_mask_storeu_ps(v, mask, vi);
  _mm512_mask_storeu_ps(p, mask, pn);
  return pn;
}

// adam_lanes_of with the gradient read from g (and zeroed at `clear` unless it is nullptr).
inline __m512 adam_lanes(const AdamLanes& k, float* p, const float* g, float* m, float* v, float* clear) {
  const __m512 pn = adam_lanes_of(k, p, _mm512_loadu_ps(g), m, v);
  if (clear) _mm512_storeu_ps(clear, _mm512_setzero_ps());
  return pn;
}

inline __m512 adam_lanes_masked(const AdamLanes& k, float* p, const float* g, float* m, float* v, float* clear,
                                __mmask16 mask) {
  const __m512 pn = adam_lanes_of_masked(k, p, _mm512_maskz_loadu_ps(mask, g), m, v, mask);
  if (clear) _mm512_mask_storeu_ps(clear, mask, _mm512_setzero_ps());
  return pn;
}

// n floats, whole vectors then the masked rest.
inline void adam_range(const AdamLanes& k, float* p, const float* g, float* m, float* v, float* clear, size_t n) {
  size_t i = 0;
  for (; i + 16 <= n; i += 16) adam_lanes(k, p + i, g + i, m + i, v + i, clear ? clear + i : nullptr);
  if (i < n)
    adam_lanes_masked(k, p + i, g + i, m + i, v + i, clear ? clear + i : nullptr,
                      static_cast<__mmask16>((1u << (n - i)) - 1u));
}

}  // namespace
}  // namespace nn
}  // namespace sf
