// Private to src/nn, for translation units compiled for AVX512-BF16: float32 lanes to the
// two bf16 word layouts of slowfeat/nn/bf16.h (round to nearest even, VCVTNE2PS2BF16;
// bf16_from_float is the scalar reference). Internal linkage.
#pragma once

#include <immintrin.h>

namespace sf {
namespace nn {
namespace {

// 32 consecutive floats (lo = first 16) -> 16 row words (x[2j], x[2j+1]).
inline __m512i bf16_row_words(__m512 lo, __m512 hi) {
  return _mm512_castps_si512(reinterpret_cast<__m512>(_mm512_cvtne2ps_pbh(hi, lo)));
}

// 16 floats of two rows -> 16 pair words (r0[j], r1[j]).
inline __m512i bf16_pair_words(__m512 r0, __m512 r1) {
  const __m512i interleave = _mm512_set_epi16(31, 15, 30, 14, 29, 13, 28, 12, 27, 11, 26, 10, 25, 9, 24, 8, 23, 7,
                                              22, 6, 21, 5, 20, 4, 19, 3, 18, 2, 17, 1, 16, 0);
  const __m512i both = _mm512_castps_si512(reinterpret_cast<__m512>(_mm512_cvtne2ps_pbh(r1, r0)));
  return _mm512_permutexvar_epi16(interleave, both);
}

inline __mmask16 bf16_lane_mask(uint32_t n) {
  return static_cast<__mmask16>(n >= 16 ? 0xffffu : (1u << n) - 1u);
}

}  // namespace
}  // namespace nn
}  // namespace sf
