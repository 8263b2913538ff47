#include "slowfeat/nn/linear_adam.h"

#include <cmath>

#if defined(__AVX512F__)
#include <immintrin.h>

#include "adam_avx512.h"
#include "tile_kernels.h"
#define SF_NN_LINEAR_ADAM_FUSED 1
#else
#define SF_NN_LINEAR_ADAM_FUSED 0
#endif

namespace sf {
namespace nn {

namespace {

// a . b in double, 8 independent partial sums (vectorisable without reassociation; a fixed
// order, hence deterministic).
double dot_f64(const float* a, const float* b, uint32_t n) {
  double acc[8] = {};
  uint32_t i = 0;
  for (; i + 8 <= n; i += 8)
    for (int j = 0; j < 8; ++j) acc[j] += static_cast<double>(a[i + j]) * static_cast<double>(b[i + j]);
  double total = 0.0;
  for (; i < n; ++i) total += static_cast<double>(a[i]) * b[i];
  for (double x : acc) total += x;
  return total;
}

}  // namespace

double linear_weight_grad_sq(const LinearBatchSlice* slices, uint32_t count, uint32_t in, uint32_t out) {
  // Pairs (n, m) with n <= m in batch order; off-diagonal terms count twice.
  double sum = 0.0;
  for (uint32_t sa = 0; sa < count; ++sa)
    for (uint32_t i = 0; i < slices[sa].rows; ++i) {
      const float* xi = slices[sa].x + i * slices[sa].ldx;
      const float* yi = slices[sa].dy + i * slices[sa].ldy;
      for (uint32_t sb = sa; sb < count; ++sb)
        for (uint32_t j = sb == sa ? i : 0; j < slices[sb].rows; ++j) {
          const double gx = dot_f64(xi, slices[sb].x + j * slices[sb].ldx, in);
          const double gy = dot_f64(yi, slices[sb].dy + j * slices[sb].ldy, out);
          sum += (sb == sa && j == i ? 1.0 : 2.0) * gx * gy;
        }
    }
  return sum;
}

void adam_linear_f32_reference(const AdamCoefficients& k, float grad_scale, const LinearBatchSlice* slices,
                               uint32_t count, uint32_t in, uint32_t, uint32_t row0, uint32_t row1, float* w,
                               float* m, float* v) {
  for (uint32_t o = row0; o < row1; ++o)
    for (uint32_t i = 0; i < in; ++i) {
      float g = 0.0f;
      for (uint32_t s = 0; s < count; ++s)
        for (uint32_t n = 0; n < slices[s].rows; ++n) g += slices[s].dy[n * slices[s].ldy + o] * slices[s].x[n * slices[s].ldx + i];
      const size_t at = static_cast<size_t>(o) * in + i;
      const float gs = g * grad_scale;
      const float mi = k.b1 * m[at] + k.a1 * gs;
      const float vi = k.b2 * v[at] + k.a2 * gs * gs;
      m[at] = mi;
      v[at] = vi;
      w[at] -= k.step * mi / (std::sqrt(vi) * k.inv_sqrt_bc2 + k.eps);
    }
}

bool adam_linear_f32_fused() { return SF_NN_LINEAR_ADAM_FUSED != 0; }

#if defined(__AVX512F__)

namespace {

// One R x 16V tile of W: its gradient dW[o][i] = sum_n dy[n][o] x[n][i] accumulated in
// registers over the slices (the broadcast form of linear_f32_backward's dW, the same order),
// then the Adam update of the tile.
struct AdamTileF32 {
  const AdamLanes& k;
  const LinearBatchSlice* slices;
  uint32_t count, in, row0;
  float *w, *m, *v;

  template <int R, int V>
  void run(uint32_t r0, uint32_t c0, __mmask16 last) const {
    __m512 acc[R][V];
    tiles::zero_tile(acc);
    const uint32_t o0 = row0 + r0;
    for (uint32_t s = 0; s < count; ++s)
      tiles::bcast_accumulate<tiles::F32, R, V>(acc, slices[s].dy + o0, 1, slices[s].ldy, slices[s].x + c0,
                                               slices[s].ldx, slices[s].rows, last);
#pragma GCC unroll 8
    for (int r = 0; r < R; ++r)
#pragma GCC unroll 8
      for (int c = 0; c < V; ++c) {
        const size_t at = static_cast<size_t>(o0 + r) * in + c0 + 16 * c;
        if (c + 1 < V || last == 0xffff)
          adam_lanes(k, acc[r][c], w + at, m + at, v + at);
        else
          adam_lanes_masked(k, acc[r][c], w + at, m + at, v + at, last);
      }
  }
};

}  // namespace

void adam_linear_f32(const AdamCoefficients& k, float grad_scale, const LinearBatchSlice* slices, uint32_t count,
                     uint32_t in, uint32_t, uint32_t row0, uint32_t row1, float* w, float* m, float* v) {
  if (row1 <= row0) return;
  const AdamLanes lanes(k, grad_scale);
  // Row tile by row tile: W, m and v are streamed once, in address order.
  tiles::for_each_tile<4, 6>(row1 - row0, in, true, AdamTileF32{lanes, slices, count, in, row0, w, m, v});
}

#else

void adam_linear_f32(const AdamCoefficients& k, float grad_scale, const LinearBatchSlice* slices, uint32_t count,
                     uint32_t in, uint32_t out, uint32_t row0, uint32_t row1, float* w, float* m, float* v) {
  adam_linear_f32_reference(k, grad_scale, slices, count, in, out, row0, row1, w, m, v);
}

#endif

}  // namespace nn
}  // namespace sf
