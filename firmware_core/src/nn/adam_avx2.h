// Private to src/nn: the Adam update of 8 floats in AVX2 + FMA, the same operations in the
// same order as adam_avx512.h's 16 lanes (one FMA each for the moments and the denominator),
// so that a host without AVX-512 computes the bits of one with it. Internal linkage: included
// by translation units compiled for different instruction sets.
#pragma once

#include <immintrin.h>

#include <cstdint>

#include "slowfeat/nn/optim.h"

namespace sf {
namespace nn {
namespace {

struct AdamLanes8 {
  __m256 step, inv_sqrt_bc2, b1, b2, a1, a2, eps, scale;
  AdamLanes8(const AdamCoefficients& k, float grad_scale)
      : step(_mm256_set1_ps(k.step)),
        inv_sqrt_bc2(_mm256_set1_ps(k.inv_sqrt_bc2)),
        b1(_mm256_set1_ps(k.b1)),
        b2(_mm256_set1_ps(k.b2)),
        a1(_mm256_set1_ps(k.a1)),
        a2(_mm256_set1_ps(k.a2)),
        eps(_mm256_set1_ps(k.eps)),
        scale(_mm256_set1_ps(grad_scale)) {}
};

// The lanes i < n of an 8-lane mask for _mm256_maskload_ps / _mm256_maskstore_ps.
inline __m256i lane_mask8(uint32_t n) {
  const __m256i index = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  return _mm256_cmpgt_epi32(_mm256_set1_epi32(static_cast<int>(n >= 8 ? 8 : n)), index);
}

// Updates 8 floats at p, m, v from the unscaled gradient lanes g.
inline void adam8_of(const AdamLanes8& k, float* p, __m256 g, float* m, float* v) {
  const __m256 gs = _mm256_mul_ps(g, k.scale);
  const __m256 mi = _mm256_fmadd_ps(_mm256_loadu_ps(m), k.b1, _mm256_mul_ps(k.a1, gs));
  const __m256 vi = _mm256_fmadd_ps(_mm256_loadu_ps(v), k.b2, _mm256_mul_ps(_mm256_mul_ps(k.a2, gs), gs));
  const __m256 den = _mm256_fmadd_ps(_mm256_sqrt_ps(vi), k.inv_sqrt_bc2, k.eps);
  _mm256_storeu_ps(m, mi);
  _mm256_storeu_ps(v, vi);
  _mm256_storeu_ps(p, _mm256_sub_ps(_mm256_loadu_ps(p), _mm256_div_ps(_mm256_mul_ps(mi, k.step), den)));
}

// The same on the lanes of `mask` only (a row's last partial vector); nothing is touched
// elsewhere (masked-off lanes compute on zeros and are not stored).
inline void adam8_of_masked(const AdamLanes8& k, float* p, __m256 g, float* m, float* v, __m256i mask) {
  const __m256 gs = _mm256_mul_ps(g, k.scale);
  const __m256 mi = _mm256_fmadd_ps(_mm256_maskload_ps(m, mask), k.b1, _mm256_mul_ps(k.a1, gs));
  const __m256 vi = _mm256_fmadd_ps(_mm256_maskload_ps(v, mask), k.b2, _mm256_mul_ps(_mm256_mul_ps(k.a2, gs), gs));
  const __m256 den = _mm256_fmadd_ps(_mm256_sqrt_ps(vi), k.inv_sqrt_bc2, k.eps);
  _mm256_maskstore_ps(m, mask, mi);
  _mm256_maskstore_ps(v, mask, vi);
  _mm256_maskstore_ps(p, mask, _mm256_sub_ps(_mm256_maskload_ps(p, mask), _mm256_div_ps(_mm256_mul_ps(mi, k.step), den)));
}

}  // namespace
}  // namespace nn
}  // namespace sf
