// AVX-512 kernels for the batched linear layer (fc1: 32 x 4096 -> 512 in the paper network)
// that read the weight matrix in place. Eigen's gebp must first pack W (8 MB for fc1) into
// panels, which cost as much as a third of the product itself; here W is streamed once from
// memory per call and the small operand (x or dy, <= 512 KB) is re-read from L2.
// Summation order is fixed by the shapes alone, so results are deterministic.
#pragma once

#include <cstddef>
#include <cstdint>

// Included by layers.cpp only (compiled with SLOWFEAT_NN_ARCH), hence header-only.
#if defined(__AVX512F__)
#define SF_NN_LINEAR_AVX512 1
#include <immintrin.h>

namespace sf {
namespace nn {
namespace avx512 {

namespace detail {

// R rows of W times C rows of x over one chunk of i: R*C accumulators of 16 partial sums
// each, reduced and added to y at the end of the chunk.
template <int R, int C>
inline void dot_tile(uint32_t len, const float* x, uint32_t ldx, const float* w, uint32_t ldw, float* y,
                     uint32_t ldy) {
  __m512 acc[R][C];
  for (int r = 0; r < R; ++r)
    for (int c = 0; c < C; ++c) acc[r][c] = _mm512_setzero_ps();
  for (uint32_t i = 0; i < len; i += 16) {
    __m512 wv[R];
    for (int r = 0; r < R; ++r) wv[r] = _mm512_loadu_ps(w + static_cast<size_t>(r) * ldw + i);
    for (int c = 0; c < C; ++c) {
      __m512 xv = _mm512_loadu_ps(x + static_cast<size_t>(c) * ldx + i);
      // Keep xv in a register: otherwise GCC folds the load into each of the R FMAs, which
      // makes the loop load-port bound (R loads per x vector instead of one).
      __asm__("" : "+v"(xv));
      for (int r = 0; r < R; ++r) acc[r][c] = _mm512_fmadd_ps(wv[r], xv, acc[r][c]);
    }
  }
  for (int r = 0; r < R; ++r)
    for (int c = 0; c < C; ++c) y[static_cast<size_t>(c) * ldy + r] += _mm512_reduce_add_ps(acc[r][c]);
}

template <int R>
void dot_rows(uint32_t batch, uint32_t len, const float* x, uint32_t ldx, const float* w, uint32_t ldw, float* y,
              uint32_t ldy) {
  uint32_t n = 0;
  for (; n + 8 <= batch; n += 8)
    dot_tile<R, 8>(len, x + static_cast<size_t>(n) * ldx, ldx, w, ldw, y + static_cast<size_t>(n) * ldy, ldy);
  for (; n + 4 <= batch; n += 4)
    dot_tile<R, 4>(len, x + static_cast<size_t>(n) * ldx, ldx, w, ldw, y + static_cast<size_t>(n) * ldy, ldy);
  for (; n < batch; ++n)
    dot_tile<R, 1>(len, x + static_cast<size_t>(n) * ldx, ldx, w, ldw, y + static_cast<size_t>(n) * ldy, ldy);
}

// V vectors (16 V floats of i) times C samples; the loop runs over the reduction index o.
template <int V, int C>
inline void axpy_tile(uint32_t out, const float* dy, uint32_t ldy, const float* w, uint32_t in, float* dx,
                      uint32_t ldx) {
  __m512 acc[C][V];
  for (int c = 0; c < C; ++c)
    for (int v = 0; v < V; ++v) acc[c][v] = _mm512_setzero_ps();
  for (uint32_t o = 0; o < out; ++o) {
    __m512 wv[V];
    const float* wo = w + static_cast<size_t>(o) * in;
    for (int v = 0; v < V; ++v) wv[v] = _mm512_loadu_ps(wo + 16 * v);
    for (int c = 0; c < C; ++c) {
      const __m512 g = _mm512_set1_ps(dy[static_cast<size_t>(c) * ldy + o]);
      for (int v = 0; v < V; ++v) acc[c][v] = _mm512_fmadd_ps(wv[v], g, acc[c][v]);
    }
  }
  for (int c = 0; c < C; ++c)
    for (int v = 0; v < V; ++v) _mm512_storeu_ps(dx + static_cast<size_t>(c) * ldx + 16 * v, acc[c][v]);
}

template <int V>
void axpy_cols(uint32_t batch, uint32_t out, const float* dy, uint32_t ldy, const float* w, uint32_t in, float* dx,
               uint32_t ldx) {
  uint32_t n = 0;
  for (; n + 8 <= batch; n += 8)
    axpy_tile<V, 8>(out, dy + static_cast<size_t>(n) * ldy, ldy, w, in, dx + static_cast<size_t>(n) * ldx, ldx);
  for (; n + 4 <= batch; n += 4)
    axpy_tile<V, 4>(out, dy + static_cast<size_t>(n) * ldy, ldy, w, in, dx + static_cast<size_t>(n) * ldx, ldx);
  for (; n < batch; ++n)
    axpy_tile<V, 1>(out, dy + static_cast<size_t>(n) * ldy, ldy, w, in, dx + static_cast<size_t>(n) * ldx, ldx);
}

}  // namespace detail

inline void linear_forward(uint32_t batch, uint32_t in, uint32_t out, const float* x, uint32_t ldx, const float* w,
                           const float* b, float* y, uint32_t ldy) {
  // Blocking: kRowBlock rows of W (kRowBlock * in floats, 768 KB for fc1) stay in L2 while
  // chunks of kChunk inputs of 8 samples (32 KB) stay in L1; every load of a tile's inner
  // loop but the W rows then hits L1. Partial sums are added to y chunk by chunk, in a fixed
  // order.
  constexpr uint32_t kRowBlock = 48, kChunk = 1024;
  for (uint32_t n = 0; n < batch; ++n)
    for (uint32_t o = 0; o < out; ++o) y[static_cast<size_t>(n) * ldy + o] = b[o];
  for (uint32_t o0 = 0; o0 < out; o0 += kRowBlock) {
    const uint32_t o1 = o0 + kRowBlock < out ? o0 + kRowBlock : out;
    for (uint32_t i0 = 0; i0 < in; i0 += kChunk) {
      const uint32_t len = i0 + kChunk < in ? kChunk : in - i0;
      uint32_t n = 0;
      for (; n < batch; n += 8) {
        const uint32_t cnt = n + 8 <= batch ? 8 : batch - n;
        const float* xn = x + static_cast<size_t>(n) * ldx + i0;
        float* yn = y + static_cast<size_t>(n) * ldy;
        uint32_t o = o0;
        for (; o + 3 <= o1; o += 3) detail::dot_rows<3>(cnt, len, xn, ldx, w + static_cast<size_t>(o) * in + i0, in, yn + o, ldy);
        for (; o < o1; ++o) detail::dot_rows<1>(cnt, len, xn, ldx, w + static_cast<size_t>(o) * in + i0, in, yn + o, ldy);
      }
    }
  }
}

inline void linear_backward_dx(uint32_t batch, uint32_t in, uint32_t out, const float* dy, uint32_t ldy, const float* w,
                        float* dx, uint32_t ldx) {
  uint32_t i = 0;
  for (; i + 48 <= in; i += 48) detail::axpy_cols<3>(batch, out, dy, ldy, w + i, in, dx + i, ldx);
  for (; i < in; i += 16) detail::axpy_cols<1>(batch, out, dy, ldy, w + i, in, dx + i, ldx);
}

}  // namespace avx512
}  // namespace nn
}  // namespace sf

#else
#define SF_NN_LINEAR_AVX512 0
#endif
