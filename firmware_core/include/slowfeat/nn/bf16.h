// bf16 operands of the learner's products (precision bf16, see precision.h): the rounding,
// the two packed layouts the AVX512-BF16 kernels read, the kernels themselves, and the
// layers built on them. Host only (SF_NN_BF16); call only after precision_supported().
//
// A bf16 value is the upper half of a float32 (8 exponent bits, 7 mantissa bits). The
// kernels read 32-bit words holding two bf16 values adjacent along the reduction (the
// lower half first), and VDPBF16PS adds both products to a float32 lane:
//   row words    a row of n floats -> ceil(n/2) words (x[2j], x[2j+1]); the pairs run
//                along the row (for reductions over the row)
//   pair words   two rows r0, r1 of n floats -> n words (r0[j], r1[j]); the pairs run
//                across rows (for reductions down the columns)
// An odd count is padded with a zero (which adds nothing).
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>

#include "slowfeat/nn/layers.h"
#include "slowfeat/nn/precision.h"

namespace sf {
namespace nn {

// float -> bf16 as VCVTNE2PS2BF16 does it: round to nearest even, denormal inputs to
// (signed) zero, NaN stays a quiet NaN. The reference for tests and scalar code.
inline uint16_t bf16_from_float(float f) {
  uint32_t u;
  std::memcpy(&u, &f, sizeof(u));
  if ((u & 0x7fffffffu) > 0x7f800000u) return static_cast<uint16_t>((u >> 16) | 0x0040u);  // quiet NaN
  if ((u & 0x7f800000u) == 0u) return static_cast<uint16_t>((u >> 16) & 0x8000u);         // zero, denormal
  u += 0x7fffu + ((u >> 16) & 1u);
  return static_cast<uint16_t>(u >> 16);
}
inline float bf16_to_float(uint16_t h) {
  const uint32_t u = static_cast<uint32_t>(h) << 16;
  float f;
  std::memcpy(&f, &u, sizeof(f));
  return f;
}
// The float nearest to f that bf16 represents (what a bf16 product sees of f).
inline float bf16_round(float f) { return bf16_to_float(bf16_from_float(f)); }

constexpr uint32_t bf16_words(uint32_t n) { return (n + 1u) / 2u; }

// bf16 scratch of the layers below, in words. `rows` is conv_block_samples(d) * OH * OW.
constexpr size_t conv_bf16_block_rows(const Conv2dDims& d) {
  return static_cast<size_t>(conv_block_samples(d)) * d.out_h() * d.out_w();
}
constexpr size_t conv_bf16_scratch_words(const Conv2dDims& d, bool backward) {
  const size_t rows = conv_bf16_block_rows(d), k = d.col_rows(), o = d.out_c;
  const size_t fwd = bf16_words(static_cast<uint32_t>(k)) * rows;  // im2col, pairs along K
  if (!backward) return fwd;
  const size_t rw = bf16_words(static_cast<uint32_t>(rows));
  const size_t col = k * rw;                            // im2col, pairs along the pixels
  const size_t dout = o * rw + bf16_words(d.out_c) * rows;  // dout, both ways
  const size_t bwd = col + dout;
  return fwd > bwd ? fwd : bwd;
}

// bf16 scratch (words) of the linear layer below: the packed x and dy.
constexpr size_t linear_bf16_scratch_words(const LinearDims& d, bool backward) {
  const size_t fwd = static_cast<size_t>(d.batch) * bf16_words(d.in);
  if (!backward) return fwd;
  return static_cast<size_t>(bf16_words(d.batch)) * d.in + static_cast<size_t>(bf16_words(d.batch)) * d.out +
         static_cast<size_t>(d.batch) * bf16_words(d.out);
}

#if SF_NN_BF16

// Row words: `rows` rows of n floats (row stride ld) -> rows x bf16_words(n) words (row
// stride ld_out words).
void bf16_pack_rows(const float* x, size_t ld, uint32_t rows, uint32_t n, uint32_t* out, size_t ld_out);
// Pair words: rows (2j, 2j+1) of x -> row j of out (n words, row stride ld_out); an odd
// last row pairs with zeros. Produces bf16_words(rows) rows.
void bf16_pack_row_pairs(const float* x, size_t ld, uint32_t rows, uint32_t n, uint32_t* out, size_t ld_out);

// The kernels over words (see src/nn/tile_kernels.h); C is float32 and row-major.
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

// Convolution with bf16 products; `w_rows` is W as row words ([O][bf16_words(K)]),
// `w_pairs` as pair words ([bf16_words(O)][K]); b, dw, db float32. Block by block of
// samples as conv2d_f32_*: `block` (conv_block_floats(d) floats) holds each im2col block in
// float32, `scratch` (conv_bf16_scratch_words) its bf16 forms. Forward: out = W col + b,
// then ReLU with `relu`. Backward: dw (+)= dout col^T and db (+)= sum dout (added to with
// `accumulate`, squared norm of the result added to *grad_sq when given); din = col2im(W^T
// dout) when din != nullptr; `dw_scratch` (K x O floats) holds the layer's dW while
// accumulating. The layer's im2col is recomputed from `in` in backward, never stored.
void conv2d_bf16_forward(const Conv2dDims& d, const float* in, const uint32_t* w_rows, const float* b, float* block,
                         uint32_t* scratch, float* out, bool relu);
void conv2d_bf16_backward(const Conv2dDims& d, const float* in, const uint32_t* w_pairs, const float* dout, float* dw,
                          float* db, float* block, uint32_t* scratch, float* din, bool accumulate, double* grad_sq,
                          float* dw_scratch);

// Linear layer with bf16 products; W as row words ([out][bf16_words(in)]) for the forward
// and pair words ([bf16_words(out)][in]) for dx; scratch of linear_bf16_scratch_words.
void linear_bf16_forward(const LinearDims& d, const float* x, const uint32_t* w_rows, const float* b, float* y,
                         uint32_t* scratch);
void linear_bf16_backward(const LinearDims& d, const float* x, const uint32_t* w_pairs, const float* dy, float* dw,
                          float* db, float* dx, uint32_t* scratch, bool accumulate, double* grad_sq);

#endif  // SF_NN_BF16

}  // namespace nn
}  // namespace sf
