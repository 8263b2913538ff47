// Convolution and linear layers with bf16 products (precision bf16): the packed operands of
// bf16.h multiplied by the kernels of gemm_bf16.h, everything else float32 as in layers.h.
// The scratch sizes are constexpr on every target; the layers run on bf16 builds (SF_NN_BF16)
// and do nothing elsewhere: call them only after precision_supported().
//
// Argument checks: those of their float32 twins (layers.h; the same code, src/nn/layer_checks.h):
// nothing is written for dims conv2d_f32_* refuses, a null buffer (w_rows / w_pairs, b,
// block, scratch, the outputs; dw_scratch when accumulating), or a row stride below the row
// length. din / dx may be null (no input gradient).
#pragma once

#include <cstddef>
#include <cstdint>

#include "slowfeat/nn/bf16.h"
#include "slowfeat/nn/layers.h"

namespace sf {
namespace nn {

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

}  // namespace nn
}  // namespace sf
