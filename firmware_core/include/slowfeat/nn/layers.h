// Float32 layers of the Q-network as *_forward / *_backward pairs over flat arrays.
//
// Tensor layouts (documented in docs/network.md):
//   conv activations  [C][N][H][W]  ("CNHW": channel-major, then batch). With the batch inside
//                     the channel, im2col of a whole batch is one [C*K*K] x [N*OH*OW] matrix
//                     and a conv layer is ONE GEMM over the batch. For N = 1 it equals NCHW.
//   conv weights      [O][I][KH][KW] (OIHW, as PyTorch); bias [O]
//   linear input      [N][in] row-major; weights [out][in] (as PyTorch); output [N][out]
// Backward functions overwrite (not accumulate) the gradients they produce.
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

void im2col_f32(const Conv2dDims& d, const float* in, float* col);
// Scatter-adds the im2col matrix back onto the input (the adjoint of im2col); overwrites din.
void col2im_f32(const Conv2dDims& d, const float* col, float* din);

// out = W * im2col(in) + b (no activation). `col` receives im2col(in), kept for backward.
void conv2d_f32_forward(const Conv2dDims& d, const float* in, const float* w, const float* b, float* col, float* out,
                        GemmScratch& s);
// From dout and the forward's col: dw, db; and, when din != nullptr, din (via dcol scratch of
// col_floats()).
void conv2d_f32_backward(const Conv2dDims& d, const float* col, const float* w, const float* dout, float* dw,
                         float* db, float* dcol, float* din, GemmScratch& s);

struct LinearDims {
  uint32_t batch, in, out;
  uint32_t ldx = 0;  // row stride of x and dx (0 = in)
  uint32_t ldy = 0;  // row stride of y and dy (0 = out)
  constexpr uint32_t x_stride() const { return ldx ? ldx : in; }
  constexpr uint32_t y_stride() const { return ldy ? ldy : out; }
};

// y = x W^T + b
void linear_f32_forward(const LinearDims& d, const float* x, const float* w, const float* b, float* y, GemmScratch& s);
// dw = dy^T x, db = sum_n dy, and dx = dy W when dx != nullptr.
void linear_f32_backward(const LinearDims& d, const float* x, const float* w, const float* dy, float* dw, float* db,
                         float* dx, GemmScratch& s);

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
