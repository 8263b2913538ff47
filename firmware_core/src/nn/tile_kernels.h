// Private to src/nn: the two AVX-512 register-tile GEMM kernels behind every large product
// of the host build, written once over 32-bit "words" so that the same code runs in FP32
// (a word is one float, the multiply-add is VFMADD) and in BF16 (a word is two bf16 values
// adjacent along the reduction, the multiply-add is VDPBF16PS with FP32 accumulation).
//
//   broadcast form  C[r][c] (+)= sum_s  A(r, s) * B[s][c]   A(r, s) broadcast, B rows of lanes
//   dot form        C[r][c] (+)= sum_w  A[r][w] . B[c][w]   lanes along w, reduced at the end
//
// Neither packs its operands: the layers write them in these layouts in the first place
// (im2col, the bf16 weight copies), which is the point. Tiles are R x V vectors of
// accumulators kept in registers; row and column remainders run the smaller instantiations,
// the last vector of a row is masked, so any shape works. Summation order depends on the
// shapes only (deterministic).
//
// Everything here has internal linkage: a translation unit compiled for BF16 (with a
// target pragma) and one compiled for the base host ISA must never share an instantiation.
#pragma once

#include <immintrin.h>

#include <cstddef>
#include <cstdint>

namespace sf {
namespace nn {
namespace tiles {
namespace {

// FP32: one word is one float.
struct F32 {
  using Word = float;
  static __m512 load(const float* p) { return _mm512_loadu_ps(p); }
  static __m512 load(const float* p, __mmask16 m) { return _mm512_maskz_loadu_ps(m, p); }
  static __m512 bcast(const float* p) { return _mm512_set1_ps(*p); }
  static __m512 madd(__m512 acc, __m512 a, __m512 b) { return _mm512_fmadd_ps(a, b, acc); }
};

#if defined(SF_NN_TILES_BF16)
// BF16: one word is a pair of bf16 values along the reduction (low half first); VDPBF16PS
// adds both products to the FP32 accumulator lane.
struct Bf16 {
  using Word = uint32_t;
  static __m512 load(const uint32_t* p) { return _mm512_castsi512_ps(_mm512_loadu_si512(p)); }
  static __m512 load(const uint32_t* p, __mmask16 m) { return _mm512_castsi512_ps(_mm512_maskz_loadu_epi32(m, p)); }
  static __m512 bcast(const uint32_t* p) { return _mm512_castsi512_ps(_mm512_set1_epi32(static_cast<int>(*p))); }
  static __m512 madd(__m512 acc, __m512 a, __m512 b) {
    return _mm512_dpbf16_ps(acc, reinterpret_cast<__m512bh>(a), reinterpret_cast<__m512bh>(b));
  }
};
#endif

inline __mmask16 lane_mask(uint32_t n) { return static_cast<__mmask16>(n >= 16 ? 0xffffu : (1u << n) - 1u); }

// What happens to a broadcast-form tile after its reduction: out = acc (+ row_bias[r])
// (max 0 with relu) (+ C when accumulating); with sq, the squares of the stored values are
// added to *sq (for the gradient norm, summed tile by tile in a fixed order).
struct Epilogue {
  const float* row_bias = nullptr;
  bool relu = false;
  bool accumulate = false;
  double* sq = nullptr;
};

template <class Op>
struct BcastArgs {
  uint32_t rows, cols, steps;
  const typename Op::Word* a;  // A(r, s) = a[r * a_row + s * a_step]
  size_t a_row, a_step;
  const typename Op::Word* b;  // B[s][c] = b[s * ldb + c]
  size_t ldb;
  float* c;                    // C[r][c] = c[r * ldc + c]
  size_t ldc;
};

template <class Op, int R, int V>
void bcast_tile(const BcastArgs<Op>& g, const Epilogue& e, uint32_t r0, uint32_t c0, __mmask16 last) {
  __m512 acc[R][V];
#pragma GCC unroll 8
  for (int r = 0; r < R; ++r)
#pragma GCC unroll 8
    for (int v = 0; v < V; ++v) acc[r][v] = _mm512_setzero_ps();
  const typename Op::Word* a = g.a + r0 * g.a_row;
  const typename Op::Word* b = g.b + c0;
  const size_t a_row = g.a_row, a_step = g.a_step, ldb = g.ldb;
  const uint32_t steps = g.steps;
  for (uint32_t s = 0; s < steps; ++s) {
    __m512 bv[V];
#pragma GCC unroll 8
    for (int v = 0; v < V; ++v) {
      bv[v] = v + 1 < V ? Op::load(b + 16 * v) : Op::load(b + 16 * v, last);
      // Load each B vector once: otherwise GCC folds the load into each of the R
      // multiply-adds, and the loop becomes bound by the load ports instead of the FMAs.
      __asm__("" : "+v"(bv[v]));
    }
#pragma GCC unroll 8
    for (int r = 0; r < R; ++r) {
      const __m512 av = Op::bcast(a + r * a_row);
#pragma GCC unroll 8
      for (int v = 0; v < V; ++v) acc[r][v] = Op::madd(acc[r][v], av, bv[v]);
    }
    a += a_step;
    b += ldb;
  }
  const bool relu = e.relu, accumulate = e.accumulate, want_sq = e.sq != nullptr;
  __m512 sq = _mm512_setzero_ps();
#pragma GCC unroll 8
  for (int r = 0; r < R; ++r) {
    float* c = g.c + static_cast<size_t>(r0 + r) * g.ldc + c0;
    const __m512 bias = e.row_bias ? _mm512_set1_ps(e.row_bias[r0 + r]) : _mm512_setzero_ps();
#pragma GCC unroll 8
    for (int v = 0; v < V; ++v) {
      const __mmask16 m = v + 1 < V ? static_cast<__mmask16>(0xffffu) : last;
      __m512 x = _mm512_add_ps(acc[r][v], bias);
      if (relu) x = _mm512_max_ps(x, _mm512_setzero_ps());
      if (accumulate) x = _mm512_add_ps(x, _mm512_maskz_loadu_ps(m, c + 16 * v));
      // (A masked store only where needed: they are slow on some CPUs, Zen among them.)
      if (m == 0xffff)
        _mm512_storeu_ps(c + 16 * v, x);
      else
        _mm512_mask_storeu_ps(c + 16 * v, m, x);
      if (want_sq) sq = _mm512_fmadd_ps(_mm512_maskz_mov_ps(m, x), _mm512_maskz_mov_ps(m, x), sq);
    }
  }
  if (want_sq) *e.sq += static_cast<double>(_mm512_reduce_add_ps(sq));
}

// Runtime (rows, vectors) of a remainder tile -> the instantiation.
template <class Op, int R, int V>
void bcast_dispatch(int r, int v, const BcastArgs<Op>& g, const Epilogue& e, uint32_t r0, uint32_t c0, __mmask16 last) {
  if constexpr (R > 1) {
    if (r < R) return bcast_dispatch<Op, R - 1, V>(r, v, g, e, r0, c0, last);
  }
  if constexpr (V > 1) {
    if (v < V) return bcast_dispatch<Op, R, V - 1>(r, v, g, e, r0, c0, last);
  }
  bcast_tile<Op, R, V>(g, e, r0, c0, last);
}

// The whole product. Column tile by column tile (the B panel of steps x 16V words stays in
// cache while every row tile passes over it), or with `rows_outer` row tile by row tile (C
// is written in address order; for a short reduction over a large C, such as fc1's dW).
template <class Op, int R, int V>
void gemm_bcast(const BcastArgs<Op>& g, const Epilogue& e, bool rows_outer = false) {
  auto tile = [&](uint32_t r0, uint32_t c0) {
    const uint32_t left = g.cols - c0;
    const int nv = left >= 16u * V ? V : static_cast<int>((left + 15) / 16);
    const __mmask16 last = lane_mask(left - 16u * (nv - 1));
    const int nr = g.rows - r0 >= static_cast<uint32_t>(R) ? R : static_cast<int>(g.rows - r0);
    bcast_dispatch<Op, R, V>(nr, nv, g, e, r0, c0, last);
  };
  if (rows_outer) {
    for (uint32_t r0 = 0; r0 < g.rows; r0 += R)
      for (uint32_t c0 = 0; c0 < g.cols; c0 += 16 * V) tile(r0, c0);
  } else {
    for (uint32_t c0 = 0; c0 < g.cols; c0 += 16 * V)
      for (uint32_t r0 = 0; r0 < g.rows; r0 += R) tile(r0, c0);
  }
}

template <class Op>
struct DotArgs {
  uint32_t rows, cols, words;
  const typename Op::Word* a;  // A[r][w] = a[r * lda + w]
  size_t lda;
  const typename Op::Word* b;  // B[c][w] = b[c * ldb + w]
  size_t ldb;
  float* c;                    // C[r][c] += ...: c[r * ldc + c]
  size_t ldc;
};

// C[r][c] += sum_w A[r][w] . B[c][w] over one R x C tile (always adds: callers initialise C).
template <class Op, int R, int C>
void dot_tile(const DotArgs<Op>& g, uint32_t r0, uint32_t c0) {
  __m512 acc[R][C];
#pragma GCC unroll 8
  for (int r = 0; r < R; ++r)
#pragma GCC unroll 8
    for (int c = 0; c < C; ++c) acc[r][c] = _mm512_setzero_ps();
  const typename Op::Word* a = g.a + r0 * g.lda;
  const typename Op::Word* b = g.b + c0 * g.ldb;
  const size_t lda = g.lda, ldb = g.ldb;
  const uint32_t words = g.words;
  uint32_t w = 0;
  for (; w + 16 <= words; w += 16) {
    __m512 av[R];
#pragma GCC unroll 8
    for (int r = 0; r < R; ++r) av[r] = Op::load(a + r * lda + w);
#pragma GCC unroll 8
    for (int c = 0; c < C; ++c) {
      __m512 bv = Op::load(b + c * ldb + w);
      // Keep bv in a register: otherwise GCC folds the load into each of the R
      // multiply-adds, which makes the loop load-port bound.
      __asm__("" : "+v"(bv));
#pragma GCC unroll 8
      for (int r = 0; r < R; ++r) acc[r][c] = Op::madd(acc[r][c], av[r], bv);
    }
  }
  if (w < words) {
    const __mmask16 m = lane_mask(words - w);
    __m512 av[R];
#pragma GCC unroll 8
    for (int r = 0; r < R; ++r) av[r] = Op::load(a + r * lda + w, m);
#pragma GCC unroll 8
    for (int c = 0; c < C; ++c) {
      const __m512 bv = Op::load(b + c * ldb + w, m);
#pragma GCC unroll 8
      for (int r = 0; r < R; ++r) acc[r][c] = Op::madd(acc[r][c], av[r], bv);
    }
  }
#pragma GCC unroll 8
  for (int r = 0; r < R; ++r)
#pragma GCC unroll 8
    for (int c = 0; c < C; ++c) g.c[static_cast<size_t>(r0 + r) * g.ldc + c0 + c] += _mm512_reduce_add_ps(acc[r][c]);
}

template <class Op, int R, int C>
void dot_dispatch(int r, int c, const DotArgs<Op>& g, uint32_t r0, uint32_t c0) {
  if constexpr (R > 1) {
    if (r < R) return dot_dispatch<Op, R - 1, C>(r, c, g, r0, c0);
  }
  if constexpr (C > 1) {
    if (c < C) return dot_dispatch<Op, R, C - 1>(r, c, g, r0, c0);
  }
  dot_tile<Op, R, C>(g, r0, c0);
}

// C += A B^T in the dot form, the reduction cut into chunks of `chunk` words (a multiple of
// 16) so that a tile's rows stay in L1, and the columns into blocks of `col_block` B rows
// that stay in L2 while every row tile passes over them. Chunk partial sums are added to C
// in a fixed order.
template <class Op, int R, int C>
void gemm_dot(const DotArgs<Op>& g, uint32_t chunk, uint32_t col_block) {
  for (uint32_t cb = 0; cb < g.cols; cb += col_block) {
    const uint32_t cb_end = cb + col_block < g.cols ? cb + col_block : g.cols;
    for (uint32_t w0 = 0; w0 < g.words; w0 += chunk) {
      DotArgs<Op> part = g;
      part.words = w0 + chunk < g.words ? chunk : g.words - w0;
      part.a = g.a + w0;
      part.b = g.b + w0;
      for (uint32_t r0 = 0; r0 < g.rows; r0 += R) {
        const int nr = g.rows - r0 >= static_cast<uint32_t>(R) ? R : static_cast<int>(g.rows - r0);
        uint32_t c0 = cb;
        for (; c0 + C <= cb_end; c0 += C) dot_dispatch<Op, R, C>(nr, C, part, r0, c0);
        if (c0 < cb_end) dot_dispatch<Op, R, C>(nr, static_cast<int>(cb_end - c0), part, r0, c0);
      }
    }
  }
}

}  // namespace
}  // namespace tiles
}  // namespace nn
}  // namespace sf
