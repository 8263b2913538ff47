// adam_linear_bf16 and its operands (slowfeat/nn/linear_adam.h). Compiled for AVX512-BF16 by
// a target pragma, as layers_bf16.cpp.
#include "slowfeat/nn/bf16.h"
#include "slowfeat/nn/linear_adam.h"

#if SF_NN_BF16
#include <immintrin.h>

#pragma GCC push_options
#pragma GCC target("avx512f,avx512bw,avx512vl,avx512dq,avx512bf16,fma")
#define SF_NN_TILES_BF16 1
#include "adam_avx512.h"
#include "bf16_lanes.h"
#include "tile_kernels.h"

namespace sf {
namespace nn {

void linear_bf16_pack_slice(const LinearBatchSlice& slice, uint32_t in, uint32_t out, uint32_t* x_pairs,
                            uint32_t* dy_pairs) {
  bf16_pack_row_pairs(slice.x, slice.ldx, slice.rows, in, x_pairs, in);
  bf16_pack_row_pairs(slice.dy, slice.ldy, slice.rows, out, dy_pairs, out);
}

namespace {

// Sample rows a and b of pair words p ([pairs][n]): row 2j is the low halves of row j,
// row 2j + 1 the high halves.
inline __m512 sample_lanes(const uint32_t* p, size_t n, uint32_t row, uint32_t i, __mmask16 mask) {
  const __m512i w = _mm512_maskz_loadu_epi32(mask, p + (row / 2) * n + i);
  return _mm512_castsi512_ps(row % 2 ? _mm512_and_si512(w, _mm512_set1_epi32(static_cast<int>(0xffff0000u)))
                                     : _mm512_slli_epi32(w, 16));
}

// Row a . row b of the samples in two slices' pair words, in double.
double dot_samples(const uint32_t* pa, uint32_t ra, const uint32_t* pb, uint32_t rb, uint32_t n) {
  __m512d acc0 = _mm512_setzero_pd(), acc1 = _mm512_setzero_pd();
  for (uint32_t i = 0; i < n; i += 16) {
    const __mmask16 mask = bf16_lane_mask(n - i);
    const __m512 a = sample_lanes(pa, n, ra, i, mask), b = sample_lanes(pb, n, rb, i, mask);
    // bf16 x bf16 is exact in float32: one product, then sums in double.
    const __m512 prod = _mm512_mul_ps(a, b);
    acc0 = _mm512_add_pd(acc0, _mm512_cvtps_pd(_mm512_castps512_ps256(prod)));
    acc1 = _mm512_add_pd(acc1, _mm512_cvtps_pd(_mm256_castpd_ps(_mm512_extractf64x4_pd(_mm512_castps_pd(prod), 1))));
  }
  return _mm512_reduce_add_pd(_mm512_add_pd(acc0, acc1));
}

}  // namespace

double linear_weight_grad_sq_bf16(const LinearBf16Slice* slices, uint32_t count, uint32_t in, uint32_t out) {
  // Each slice holds 2 * pairs sample rows (an odd slice's last row is zeros, adding nothing).
  double sum = 0.0;
  for (uint32_t sa = 0; sa < count; ++sa)
    for (uint32_t i = 0; i < 2 * slices[sa].pairs; ++i)
      for (uint32_t sb = sa; sb < count; ++sb)
        for (uint32_t j = sb == sa ? i : 0; j < 2 * slices[sb].pairs; ++j) {
          const double gx = dot_samples(slices[sa].x_pairs, i, slices[sb].x_pairs, j, in);
          const double gy = dot_samples(slices[sa].dy_pairs, i, slices[sb].dy_pairs, j, out);
          sum += (sb == sa && j == i ? 1.0 : 2.0) * gx * gy;
        }
  return sum;
}

namespace {

// adam_linear_f32's tile with the bf16 product, and the updated rows' bf16 copies written
// from the registers: row words per row, pair words per pair of rows (tiles start at even
// rows; an odd last row pairs with zeros).
struct AdamTileBf16 {
  const AdamLanes& k;
  const LinearBf16Slice* slices;
  uint32_t count, in, out, row0;
  float *w, *m, *v;
  uint32_t *w_rows, *w_pairs;

  template <int R, int V>
  void run(uint32_t r0, uint32_t c0, __mmask16 last) const {
    __m512 acc[R][V];
    tiles::zero_tile(acc);
    const uint32_t o0 = row0 + r0, iw = bf16_words(in);
    for (uint32_t s = 0; s < count; ++s)
      tiles::bcast_accumulate<tiles::Bf16, R, V>(acc, slices[s].dy_pairs + o0, 1, out, slices[s].x_pairs + c0, in,
                                                slices[s].pairs, last);
#pragma GCC unroll 8
    for (int r = 0; r < R; ++r)
#pragma GCC unroll 8
      for (int c = 0; c < V; ++c) {
        const size_t at = static_cast<size_t>(o0 + r) * in + c0 + 16 * c;
        const bool full = c + 1 < V || last == 0xffff;
        acc[r][c] = full ? adam_lanes(k, acc[r][c], w + at, m + at, v + at)
                         : adam_lanes_masked(k, acc[r][c], w + at, m + at, v + at, last);
        uint32_t* words = w_rows + static_cast<size_t>(o0 + r) * iw + (c0 + 16 * c) / 2;
        const __m256i rw = reinterpret_cast<__m256i>(_mm512_cvtneps_pbh(acc[r][c]));
        if (full)
          _mm256_storeu_si256(reinterpret_cast<__m256i*>(words), rw);
        else
          _mm256_mask_storeu_epi32(words, static_cast<__mmask8>((1u << ((__builtin_popcount(last) + 1) / 2)) - 1u), rw);
      }
    if (w_pairs == nullptr) return;
#pragma GCC unroll 8
    for (int r = 0; r < R; r += 2)
#pragma GCC unroll 8
      for (int c = 0; c < V; ++c) {
        const __m512 hi = r + 1 < R ? acc[r + 1][c] : _mm512_setzero_ps();
        _mm512_mask_storeu_epi32(w_pairs + static_cast<size_t>((o0 + r) / 2) * in + c0 + 16 * c,
                                 c + 1 < V ? static_cast<__mmask16>(0xffffu) : last, bf16_pair_words(acc[r][c], hi));
      }
  }
};

}  // namespace

void adam_linear_bf16(const AdamCoefficients& k, float grad_scale, const LinearBf16Slice* slices, uint32_t count,
                      uint32_t in, uint32_t out, uint32_t row0, uint32_t row1, float* w, float* m, float* v,
                      uint32_t* w_rows, uint32_t* w_pairs) {
  if (row1 <= row0) return;
  const AdamLanes lanes(k, grad_scale);
  tiles::for_each_tile<4, 6>(row1 - row0, in, true,
                             AdamTileBf16{lanes, slices, count, in, out, row0, w, m, v, w_rows, w_pairs});
}

}  // namespace nn
}  // namespace sf

#pragma GCC pop_options
#endif  // SF_NN_BF16
