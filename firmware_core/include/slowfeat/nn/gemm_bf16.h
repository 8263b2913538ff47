// The AVX512-BF16 GEMM kernels over packed bf16 words (bf16.h for the layouts; the tiles
// live in src/nn/tile_kernels.h). They run on bf16 builds (SF_NN_BF16) and do nothing
// elsewhere: call them only after precision_supported().
#pragma once

#include <cstddef>
#include <cstdint>

#include "slowfeat/nn/bf16.h"

namespace sf {
namespace nn {

// The kernels over words (see src/nn/tile_kernels.h); C is float32 and row-major. As gemm_f32
// (gemm.h) they do nothing (C untouched) for a null A, B or C, or a row stride (ldb, lda, ldc)
// below its row length in a matrix of more than one row; row_bias may be null.
// Broadcast form: C[r][c] = (accumulate ? C[r][c] : 0) + sum_s A(r, s) . B[s][c] with
// A(r, s) = a[r * a_row + s * a_step] (one word broadcast) and B[s][c] = b[s * ldb + c],
// plus row_bias[r] (nullptr: none) and then max(., 0) with relu.
struct Bf16Bcast {
  uint32_t rows, cols, steps;
  const uint32_t* a;
  size_t a_row, a_step;
  const uint32_t* b;
  size_t ldb;
  float* c;
  size_t ldc;
  const float* row_bias = nullptr;
  bool relu = false;
  bool accumulate = false;
};
void gemm_bf16_bcast(const Bf16Bcast& g);
// Dot form: C[r][c] += sum_w A[r][w] . B[c][w] (A, B row words; always adds).
void gemm_bf16_dot(uint32_t rows, uint32_t cols, uint32_t words, const uint32_t* a, size_t lda, const uint32_t* b,
                   size_t ldb, float* c, size_t ldc);

}  // namespace nn
}  // namespace sf
