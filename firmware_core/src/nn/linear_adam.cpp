#include "slowfeat/nn/linear_adam.h"

#include <cmath>
#include <limits>

#include "fixed_order_sum.h"
#include "optim_checks.h"

#if defined(__AVX512F__)
#include <immintrin.h>

#include "adam_avx512.h"
#elif defined(__AVX2__) && defined(__FMA__)
#include <immintrin.h>

#include "adam_avx2.h"
#endif

namespace sf {
namespace nn {

namespace {

bool factors_ok(const LinearGradFactors& f) {
  if (f.in == 0 || f.out == 0 || f.parts == 0 || f.parts > LinearGradFactors::kMaxParts) return false;
  if (f.x_stride() < f.in || f.y_stride() < f.out) return false;
  for (uint32_t p = 0; p < f.parts; ++p)
    if (f.n[p] && (f.x[p] == nullptr || f.dy[p] == nullptr)) return false;
  return true;
}

#if defined(__AVX512F__)
inline __mmask16 lanes(uint32_t n) { return static_cast<__mmask16>(n >= 16 ? 0xffffu : (1u << n) - 1u); }
#endif

// a . b over n floats in a fixed order: 64 partial sums (four vectors, for the FMA latency)
// on AVX-512, else 16 (vectorisable without reassociation).
double dot(const float* a, const float* b, uint32_t n) {
#if defined(__AVX512F__)
  __m512 acc[4] = {_mm512_setzero_ps(), _mm512_setzero_ps(), _mm512_setzero_ps(), _mm512_setzero_ps()};
  uint32_t i = 0;
  for (; i + 64 <= n; i += 64)
    for (int q = 0; q < 4; ++q)
      acc[q] = _mm512_fmadd_ps(_mm512_loadu_ps(a + i + 16 * q), _mm512_loadu_ps(b + i + 16 * q), acc[q]);
  for (; i + 16 <= n; i += 16) acc[0] = _mm512_fmadd_ps(_mm512_loadu_ps(a + i), _mm512_loadu_ps(b + i), acc[0]);
  if (i < n) {
    const __mmask16 m = lanes(n - i);
    acc[1] = _mm512_fmadd_ps(_mm512_maskz_loadu_ps(m, a + i), _mm512_maskz_loadu_ps(m, b + i), acc[1]);
  }
  return static_cast<double>(_mm512_reduce_add_ps(_mm512_add_ps(_mm512_add_ps(acc[0], acc[1]), _mm512_add_ps(acc[2], acc[3]))));
#else
  return detail::fixed_order_dot(a, b, n);
#endif
}

// Sample j of the concatenated parts: its x and dy rows.
struct SampleRows {
  const float* x;
  const float* dy;
};
SampleRows sample(const LinearGradFactors& f, uint32_t j) {
  uint32_t p = 0;
  while (j >= f.n[p]) j -= f.n[p++];
  return SampleRows{f.x[p] + static_cast<size_t>(j) * f.x_stride(), f.dy[p] + static_cast<size_t>(j) * f.y_stride()};
}

#if defined(__AVX512F__)
// One R x 16V register tile of the weight gradient: one FMA per sample in sample order from
// zero, dy broadcast and rows of x as lanes (the per-element order of linear_f32_backward's dW).
template <int R, int V>
inline void linear_grad_tile(const LinearGradFactors& f, uint32_t r0, uint32_t c0, __mmask16 last, __m512 (&acc)[R][V]) {
#pragma GCC unroll 8
  for (int r = 0; r < R; ++r)
#pragma GCC unroll 8
    for (int c = 0; c < V; ++c) acc[r][c] = _mm512_setzero_ps();
  const size_t ldx = f.x_stride(), ldy = f.y_stride();
  for (uint32_t p = 0; p < f.parts; ++p) {
    const float* x = f.x[p] + c0;
    const float* dy = f.dy[p] + r0;
    for (uint32_t s = 0; s < f.n[p]; ++s) {
      __m512 b[V];
#pragma GCC unroll 8
      for (int c = 0; c < V; ++c) {
        b[c] = c + 1 < V ? _mm512_loadu_ps(x + 16 * c) : _mm512_maskz_loadu_ps(last, x + 16 * c);
        __asm__("" : "+v"(b[c]));  // one load per vector, not one per multiply-add (tile_kernels.h)
      }
#pragma GCC unroll 8
      for (int r = 0; r < R; ++r) {
        const __m512 a = _mm512_set1_ps(dy[r]);
#pragma GCC unroll 8
        for (int c = 0; c < V; ++c) acc[r][c] = _mm512_fmadd_ps(a, b[c], acc[r][c]);
      }
      x += ldx;
      dy += ldy;
    }
  }
}

// One R x 16V tile of W at (r0, c0): its gradient in registers, then Adam on W, m, v.
template <int R, int V>
void tile(const AdamLanes& k, const LinearGradFactors& f, float* w, float* m, float* v, uint32_t r0, uint32_t c0,
          __mmask16 last) {
  __m512 acc[R][V];
  const size_t in = f.in;
  // The rows' W, m and v two tiles ahead, requested while this tile's products run (without
  // it the pass took 2.13 instead of 1.94 ms, BM_Part/9). Only inside the rows (no pointer
  // past the tensor); the first tiles of the next rows are left to the hardware prefetchers.
  for (int r = 0; r < R && c0 + 3 * 16 * V <= in; ++r) {
    const size_t ahead = static_cast<size_t>(r0 + r) * in + c0 + 2 * 16 * V;
    for (int c = 0; c < V; ++c) {
      _mm_prefetch(reinterpret_cast<const char*>(w + ahead + 16 * c), _MM_HINT_T0);
      _mm_prefetch(reinterpret_cast<const char*>(m + ahead + 16 * c), _MM_HINT_T0);
      _mm_prefetch(reinterpret_cast<const char*>(v + ahead + 16 * c), _MM_HINT_T0);
    }
  }
  linear_grad_tile<R, V>(f, r0, c0, last, acc);
#pragma GCC unroll 8
  for (int r = 0; r < R; ++r) {
    const size_t at = static_cast<size_t>(r0 + r) * in + c0;
#pragma GCC unroll 8
    for (int c = 0; c < V; ++c) {
      const size_t i = at + 16 * c;
      if (c + 1 < V || last == 0xffff)
        adam_lanes_of(k, w + i, acc[r][c], m + i, v + i);
      else
        adam_lanes_of_masked(k, w + i, acc[r][c], m + i, v + i, last);
    }
  }
}

template <int R, int V>
void dispatch(int r, int c, const AdamLanes& k, const LinearGradFactors& f, float* w, float* m, float* v, uint32_t r0,
              uint32_t c0, __mmask16 last) {
  if constexpr (R > 1) {
    if (r < R) return dispatch<R - 1, V>(r, c, k, f, w, m, v, r0, c0, last);
  }
  if constexpr (V > 1) {
    if (c < V) return dispatch<R, V - 1>(r, c, k, f, w, m, v, r0, c0, last);
  }
  tile<R, V>(k, f, w, m, v, r0, c0, last);
}

// Row tile by row tile, each across the whole row: W, m and v are read and written in
// address order (R streams each), while the batch's x (128 KiB per 1,024 inputs of 32
// samples) is re-read from L2 once per row tile. 4 x 4 measured best of 2 x 8, 4 x 6, 8 x 3
// and 4 x 4 (BM_Part/9: 2.9, 2.2, 2.2, 2.1 ms on the paper network's fc1).
constexpr int kRows = 4, kVectors = 4;
void update(const AdamCoefficients& coef, float grad_scale, const LinearGradFactors& f, float* w, float* m, float* v,
            uint32_t row0, uint32_t row1) {
  const AdamLanes k(coef, grad_scale);
  for (uint32_t r0 = row0; r0 < row1; r0 += kRows) {
    const int nr = row1 - r0 >= static_cast<uint32_t>(kRows) ? kRows : static_cast<int>(row1 - r0);
    for (uint32_t c0 = 0; c0 < f.in; c0 += 16 * kVectors) {
      const uint32_t left = f.in - c0;
      const int nv = left >= 16u * kVectors ? kVectors : static_cast<int>((left + 15) / 16);
      dispatch<kRows, kVectors>(nr, nv, k, f, w, m, v, r0, c0, lanes(left - 16u * (nv - 1)));
    }
  }
}
#elif defined(__AVX2__) && defined(__FMA__)
// The same register tiles in 8 lanes, for hosts without AVX-512 (the portable loop below,
// which walks the batch once per weight with strided loads, made this pass 77 % of the
// paper network's train step there). The per-element arithmetic is the AVX-512 tile's: one
// FMA per sample in sample order from zero, then adam8_of.
template <int R, int V>
inline void linear_grad_tile8(const LinearGradFactors& f, uint32_t r0, uint32_t c0, __m256i last, bool partial,
                              __m256 (&acc)[R][V]) {
#pragma GCC unroll 8
  for (int r = 0; r < R; ++r)
#pragma GCC unroll 8
    for (int c = 0; c < V; ++c) acc[r][c] = _mm256_setzero_ps();
  const size_t ldx = f.x_stride(), ldy = f.y_stride();
  for (uint32_t p = 0; p < f.parts; ++p) {
    const float* x = f.x[p] + c0;
    const float* dy = f.dy[p] + r0;
    for (uint32_t s = 0; s < f.n[p]; ++s) {
      __m256 b[V];
#pragma GCC unroll 8
      for (int c = 0; c < V; ++c) b[c] = c + 1 < V || !partial ? _mm256_loadu_ps(x + 8 * c) : _mm256_maskload_ps(x + 8 * c, last);
#pragma GCC unroll 8
      for (int r = 0; r < R; ++r) {
        const __m256 a = _mm256_broadcast_ss(dy + r);
#pragma GCC unroll 8
        for (int c = 0; c < V; ++c) acc[r][c] = _mm256_fmadd_ps(a, b[c], acc[r][c]);
      }
      x += ldx;
      dy += ldy;
    }
  }
}

template <int R, int V>
void tile8(const AdamLanes8& k, const LinearGradFactors& f, float* w, float* m, float* v, uint32_t r0, uint32_t c0,
           __m256i last, bool partial) {
  __m256 acc[R][V];
  linear_grad_tile8<R, V>(f, r0, c0, last, partial, acc);
  const size_t in = f.in;
#pragma GCC unroll 8
  for (int r = 0; r < R; ++r) {
    const size_t at = static_cast<size_t>(r0 + r) * in + c0;
#pragma GCC unroll 8
    for (int c = 0; c < V; ++c) {
      const size_t i = at + 8 * c;
      if (c + 1 < V || !partial)
        adam8_of(k, w + i, acc[r][c], m + i, v + i);
      else
        adam8_of_masked(k, w + i, acc[r][c], m + i, v + i, last);
    }
  }
}

template <int R, int V>
void dispatch8(int r, int c, const AdamLanes8& k, const LinearGradFactors& f, float* w, float* m, float* v,
               uint32_t r0, uint32_t c0, __m256i last, bool partial) {
  if constexpr (R > 1) {
    if (r < R) return dispatch8<R - 1, V>(r, c, k, f, w, m, v, r0, c0, last, partial);
  }
  if constexpr (V > 1) {
    if (c < V) return dispatch8<R, V - 1>(r, c, k, f, w, m, v, r0, c0, last, partial);
  }
  tile8<R, V>(k, f, w, m, v, r0, c0, last, partial);
}

// 4 x 2 vectors: 8 accumulators, 2 rows of x and a broadcast fit AVX2's 16 registers.
constexpr int kRows = 4, kVectors = 2;
void update(const AdamCoefficients& coef, float grad_scale, const LinearGradFactors& f, float* w, float* m, float* v,
            uint32_t row0, uint32_t row1) {
  const AdamLanes8 k(coef, grad_scale);
  for (uint32_t r0 = row0; r0 < row1; r0 += kRows) {
    const int nr = row1 - r0 >= static_cast<uint32_t>(kRows) ? kRows : static_cast<int>(row1 - r0);
    for (uint32_t c0 = 0; c0 < f.in; c0 += 8 * kVectors) {
      const uint32_t left = f.in - c0;
      const int nv = left >= 8u * kVectors ? kVectors : static_cast<int>((left + 7) / 8);
      const uint32_t tail = left - 8u * (nv - 1);  // lanes of the last vector, 1..8
      dispatch8<kRows, kVectors>(nr, nv, k, f, w, m, v, r0, c0, lane_mask8(tail), tail < 8);
    }
  }
}
#else
// Portable: element by element, the arithmetic of adam_f32_apply's scalar loop.
void update(const AdamCoefficients& k, float grad_scale, const LinearGradFactors& f, float* w, float* m, float* v,
            uint32_t row0, uint32_t row1) {
  const size_t ldx = f.x_stride(), ldy = f.y_stride();
  for (uint32_t o = row0; o < row1; ++o) {
    for (uint32_t i = 0; i < f.in; ++i) {
      float g = 0.0f;
      for (uint32_t p = 0; p < f.parts; ++p)
        for (uint32_t s = 0; s < f.n[p]; ++s) g += f.dy[p][s * ldy + o] * f.x[p][s * ldx + i];
      g *= grad_scale;
      const size_t at = static_cast<size_t>(o) * f.in + i;
      const float mi = k.b1 * m[at] + k.a1 * g;
      const float vi = k.b2 * v[at] + k.a2 * g * g;
      m[at] = mi;
      v[at] = vi;
      w[at] -= k.step * mi / (std::sqrt(vi) * k.inv_sqrt_bc2 + k.eps);
    }
  }
}
#endif

}  // namespace

double linear_weight_grad_sq(const LinearGradFactors& f) {
  if (!factors_ok(f)) return std::numeric_limits<double>::quiet_NaN();
  uint32_t total = 0;
  for (uint32_t p = 0; p < f.parts; ++p) total += f.n[p];
  // sum over sample pairs (j, l) of (dy_j . dy_l)(x_j . x_l): the diagonal once, each
  // off-diagonal pair twice.
  double sq = 0.0;
  for (uint32_t j = 0; j < total; ++j) {
    const SampleRows a = sample(f, j);
    for (uint32_t l = 0; l <= j; ++l) {
      const SampleRows b = sample(f, l);
      const double term = dot(a.dy, b.dy, f.out) * dot(a.x, b.x, f.in);
      sq += l == j ? term : 2.0 * term;
    }
  }
  return sq < 0.0 ? 0.0 : sq;  // rounding can leave a zero gradient's sum slightly negative
}

void linear_adam_f32(const AdamCoefficients& k, float grad_scale, const LinearGradFactors& f, float* w, float* m,
                     float* v, uint32_t row0, uint32_t row1) {
  if (!factors_ok(f) || w == nullptr || m == nullptr || v == nullptr || row0 > row1 || row1 > f.out ||
      !std::isfinite(grad_scale) || !detail::adam_coefficients_ok(k))
    return;
  update(k, grad_scale, f, w, m, v, row0, row1);
}

}  // namespace nn
}  // namespace sf
