// Private to src/nn: one R x 16V register tile of a linear layer's weight gradient,
// dW[o][i] = sum_n dy[n][o] x[n][i] (slowfeat/nn/linear_adam.h), for the Adam passes that
// consume it from the registers (linear_adam.cpp in fp32, optim_bf16.cpp with the bf16
// copies). One FMA per sample in sample order from zero, dy broadcast and rows of x as lanes:
// the per-element order of linear_f32_backward's dW. Internal linkage: included by
// translation units compiled for different instruction sets.
#pragma once

#include <immintrin.h>

#include "slowfeat/nn/linear_adam.h"

namespace sf {
namespace nn {
namespace {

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

inline __mmask16 linear_grad_lanes(uint32_t n) { return static_cast<__mmask16>(n >= 16 ? 0xffffu : (1u << n) - 1u); }

}  // namespace
}  // namespace nn
}  // namespace sf
