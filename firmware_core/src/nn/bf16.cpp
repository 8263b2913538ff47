// bf16 packing (slowfeat/nn/bf16.h).
// Compiled for AVX512-BF16 by a target pragma whatever -march the build uses (callers check
// precision_supported() first); every header is included before the pragma so that nothing
// outside this file is compiled for that instruction set.
#include "slowfeat/nn/bf16.h"

#include <cstring>

#include "layer_checks.h"

#if SF_NN_BF16
#include <immintrin.h>

#pragma GCC push_options
#pragma GCC target("avx512f,avx512bw,avx512vl,avx512dq,avx512bf16,fma")
#include "bf16_lanes.h"

namespace sf {
namespace nn {

namespace {

inline __mmask16 mask_of(uint32_t n) { return bf16_lane_mask(n); }

void pack_row(const float* x, uint32_t n, uint32_t* out) {
  uint32_t i = 0;
  for (; i + 32 <= n; i += 32)
    _mm512_storeu_si512(out + i / 2, bf16_row_words(_mm512_loadu_ps(x + i), _mm512_loadu_ps(x + i + 16)));
  if (i < n) {
    const uint32_t left = n - i;
    const __m512 lo = _mm512_maskz_loadu_ps(mask_of(left), x + i);
    const __m512 hi = _mm512_maskz_loadu_ps(mask_of(left > 16 ? left - 16 : 0), x + i + 16);
    _mm512_mask_storeu_epi32(out + i / 2, mask_of(bf16_words(left)), bf16_row_words(lo, hi));
  }
}

void pack_pair(const float* r0, const float* r1, uint32_t n, uint32_t* out) {
  uint32_t i = 0;
  for (; i + 16 <= n; i += 16)
    _mm512_storeu_si512(out + i, bf16_pair_words(_mm512_loadu_ps(r0 + i), r1 ? _mm512_loadu_ps(r1 + i) : _mm512_setzero_ps()));
  if (i < n) {
    const __mmask16 m = mask_of(n - i);
    const __m512 a = _mm512_maskz_loadu_ps(m, r0 + i);
    const __m512 b = r1 ? _mm512_maskz_loadu_ps(m, r1 + i) : _mm512_setzero_ps();
    _mm512_mask_storeu_epi32(out + i, m, bf16_pair_words(a, b));
  }
}

}  // namespace

void bf16_pack_rows(const float* x, size_t ld, uint32_t rows, uint32_t n, uint32_t* out, size_t ld_out) {
  if (!detail::lines_ok(x, rows, ld, n) || !detail::lines_ok(out, rows, ld_out, bf16_words(n))) return;
  for (uint32_t r = 0; r < rows; ++r) pack_row(x + r * ld, n, out + r * ld_out);
}

void bf16_pack_row_pairs(const float* x, size_t ld, uint32_t rows, uint32_t n, uint32_t* out, size_t ld_out) {
  // (rows + 1) / 2 output rows of n pair words.
  if (!detail::lines_ok(x, rows, ld, n) || !detail::lines_ok(out, (rows + 1u) / 2u, ld_out, n)) return;
  for (uint32_t r = 0; r < rows; r += 2)
    pack_pair(x + r * ld, r + 1 < rows ? x + (r + 1) * ld : nullptr, n, out + (r / 2) * ld_out);
}

}  // namespace nn
}  // namespace sf

#pragma GCC pop_options

#else  // no bf16 on this build: precision_supported(kBf16) is false, so nothing calls these.

namespace sf {
namespace nn {

void bf16_pack_rows(const float*, size_t, uint32_t, uint32_t, uint32_t*, size_t) {}
void bf16_pack_row_pairs(const float*, size_t, uint32_t, uint32_t, uint32_t*, size_t) {}

}  // namespace nn
}  // namespace sf

#endif  // SF_NN_BF16
