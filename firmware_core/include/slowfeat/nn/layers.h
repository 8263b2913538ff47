// Float32 layers of the Q-network as *_forward / *_backward pairs over flat arrays.
//
// Tensor layouts (documented in docs/network.md):
//   conv activations  [C][N][H][W]  ("CNHW": channel-major, then batch). With the batch inside
//                     the channel, im2col of a whole batch is one [C*K*K] x [N*OH*OW] matrix
//                     and a conv layer is ONE GEMM over the batch. For N = 1 it equals NCHW.
//   conv weights      [O][I][KH][KW] (OIHW, as PyTorch); bias [O]
//   linear input      [N][in] row-major; weights [out][in] (as PyTorch); output [N][out]
// Backward functions overwrite (not accumulate) the gradients they produce.
//
// Argument checks: these kernels run many times per step on raw pointers that carry no size,
// so they cannot check buffer lengths; cnn_forward/cnn_backward check the workspace once
// per call (cnn.h) and CnnWorkspace::init sized every buffer. Each kernel still refuses, in
// O(1) and leaving its outputs untouched, what it can see: a null buffer, a stride or kernel
// of 0 (a division by zero in out_h()), a kernel larger than the padded input, a row stride
// below the row length, a block of samples past the batch. huber_f32_forward returns NaN for
// null inputs or delta <= 0 (so a caller's finiteness check sees it).
#pragma once

#include <cstddef>
#include <cstdint>

#include "slowfeat/nn/gemm.h"

namespace sf {
namespace nn {

struct Conv2dDims {
  uint32_t batch, in_c, out_c, in_h, in_w, kernel, stride, pad;
  constexpr uint32_t out_h() const { return (in_h + 2 * pad - kernel) / stride + 1; }
  constexpr uint32_t out_w() const { return (in_w + 2 * pad - kernel) / stride + 1; }
  // im2col matrix: col_rows() x col_cols(), row-major (row = (ci, kh, kw), column = (n, oh, ow)).
  constexpr uint32_t col_rows() const { return in_c * kernel * kernel; }
  constexpr size_t col_cols() const { return static_cast<size_t>(batch) * out_h() * out_w(); }
  constexpr size_t col_floats() const { return col_cols() * col_rows(); }
  constexpr size_t in_floats() const { return static_cast<size_t>(batch) * in_c * in_h * in_w; }
  constexpr size_t out_floats() const { return col_cols() * out_c; }
};

// Floats of im2col kept at a time: a block of samples whose im2col stays in L2 between
// im2col and the GEMM that reads it (and in backward between the GEMMs and col2im), so the
// full batch's im2col matrix (millions of floats) is never written to memory.
constexpr size_t kColBlockFloats = 128u * 1024u;
constexpr uint32_t conv_block_samples(const Conv2dDims& d) {
  const size_t per = static_cast<size_t>(d.out_h()) * d.out_w() * d.col_rows();
  const size_t n = per ? kColBlockFloats / per : 1;
  return n < 1 ? 1u : (n > d.batch ? d.batch : static_cast<uint32_t>(n));
}
// Scratch floats conv2d_f32_forward/backward need for `col`.
constexpr size_t conv_block_floats(const Conv2dDims& d) {
  return static_cast<size_t>(conv_block_samples(d)) * d.out_h() * d.out_w() * d.col_rows();
}

// im2col of samples [n0, n0 + count) of the batch: a col_rows() x (count*OH*OW) block,
// row-major with row stride `ld` (>= count*OH*OW; the full matrix has ld = col_cols()).
void im2col_f32(const Conv2dDims& d, const float* in, uint32_t n0, uint32_t count, float* col, size_t ld);
// Scatter-adds such a block (row stride count*OH*OW) back onto those samples of din (the
// adjoint of im2col); the block's samples of din are overwritten.
void col2im_f32(const Conv2dDims& d, const float* col, uint32_t n0, uint32_t count, float* din);

// out = W * im2col(in) + b (then max(., 0) with `relu`), computed block by block of samples
// so that each im2col block is in cache for its GEMM. `col_full` (col_floats(), or nullptr)
// keeps the whole im2col for backward; otherwise `block` (conv_block_floats()) is the scratch.
void conv2d_f32_forward(const Conv2dDims& d, const float* in, const float* w, const float* b, float* col_full,
                        float* block, float* out, GemmScratch& s, bool relu = false);
// dw, db and, when din != nullptr, din from dout. Uses the forward's `col_full` when given,
// else recomputes im2col from `in` block by block. `block` (conv_block_floats()) holds each
// block of dout W^T before col2im (and the recomputed im2col).
// With `accumulate`, dw and db are added to instead of overwritten (din is always overwritten).
// With `grad_sq`, the squared L2 norm of the resulting dw and db is added to *grad_sq.
void conv2d_f32_backward(const Conv2dDims& d, const float* in, const float* col_full, const float* w,
                         const float* dout, float* dw, float* db, float* block, float* din, GemmScratch& s,
                         bool accumulate = false, double* grad_sq = nullptr);

struct LinearDims {
  uint32_t batch, in, out;
  uint32_t ldx = 0;  // row stride of x and dx (0 = in)
  uint32_t ldy = 0;  // row stride of y and dy (0 = out)
  constexpr uint32_t x_stride() const { return ldx ? ldx : in; }
  constexpr uint32_t y_stride() const { return ldy ? ldy : out; }
};

// y = x W^T + b
void linear_f32_forward(const LinearDims& d, const float* x, const float* w, const float* b, float* y, GemmScratch& s);
// dw = dy^T x, db = sum_n dy (added to with `accumulate`), and dx = dy W when dx != nullptr.
// With `grad_sq`, the squared L2 norm of the resulting dw and db is added to *grad_sq.
void linear_f32_backward(const LinearDims& d, const float* x, const float* w, const float* dy, float* dw, float* db,
                         float* dx, GemmScratch& s, bool accumulate = false, double* grad_sq = nullptr);
// The same without the weight gradient (db, its squared norm, and dx when dx != nullptr),
// for a caller that forms dW inside its optimizer step (linear_adam.h).
void linear_f32_backward_input(const LinearDims& d, const float* w, const float* dy, float* db, float* dx,
                               GemmScratch& s, bool accumulate = false, double* grad_sq = nullptr);

// In place: x = max(x, 0).
void relu_f32_forward(float* x, size_t n);
// dy *= (y > 0), with y the forward's output.
void relu_f32_backward(const float* y, float* dy, size_t n);

// Huber loss (PyTorch smooth_l1_loss with beta = delta = 1 by default, mean over `n`):
// L = mean_i h(pred_i - target_i), h(e) = e^2/(2 delta) if |e| < delta else |e| - delta/2.
// (PyTorch's smooth_l1 divides the square by beta, so at delta = 1 both agree with Huber.)
float huber_f32_forward(const float* pred, const float* target, uint32_t n, float delta);
// dpred_i = h'(pred_i - target_i) / n.
void huber_f32_backward(const float* pred, const float* target, uint32_t n, float delta, float* dpred);

}  // namespace nn
}  // namespace sf
