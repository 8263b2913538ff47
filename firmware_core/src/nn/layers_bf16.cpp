// Convolution and linear layers with bf16 products (slowfeat/nn/layers_bf16.h). Compiled for
// AVX512-BF16 by a target pragma whatever -march the build uses (callers check
// precision_supported() first); every header is included before the pragma so that nothing
// outside this file is compiled for that instruction set.
#include "slowfeat/nn/layers_bf16.h"

#include <cstring>

#include "layer_checks.h"
#include "slowfeat/nn/gemm_bf16.h"

#if SF_NN_BF16
#include <immintrin.h>

#pragma GCC push_options
#pragma GCC target("avx512f,avx512bw,avx512vl,avx512dq,avx512bf16,fma")
#define SF_NN_TILES_BF16 1
#include "bf16_lanes.h"
#include "fixed_order_sum.h"
#include "tile_kernels.h"

namespace sf {
namespace nn {

namespace {

using tiles::Bf16;

inline __mmask16 mask_of(uint32_t n) { return bf16_lane_mask(n); }

}  // namespace

namespace {

// The fp32 path's fixed order (fixed_order_sum.h): a gradient's norm does not depend on the
// precision of the products that made it.
void add_squares(const float* x, size_t n, double* sq) {
  if (sq != nullptr) *sq += detail::fixed_order_sum_squares(x, n);
}

// db[o] (+)= sum of row o of dout (rows of m floats, stride m).
void bias_grad(const float* dout, uint32_t out_c, size_t m, float* db, bool accumulate) {
  for (uint32_t co = 0; co < out_c; ++co) {
    const float* row = dout + co * m;
    __m512 acc = _mm512_setzero_ps();
    size_t i = 0;
    for (; i + 16 <= m; i += 16) acc = _mm512_add_ps(acc, _mm512_loadu_ps(row + i));
    if (i < m) acc = _mm512_add_ps(acc, _mm512_maskz_loadu_ps(mask_of(static_cast<uint32_t>(m - i)), row + i));
    const float sum = _mm512_reduce_add_ps(acc);
    db[co] = accumulate ? db[co] + sum : sum;
  }
}

}  // namespace

void conv2d_bf16_forward(const Conv2dDims& d, const float* in, const uint32_t* w_rows, const float* b, float* block,
                         uint32_t* scratch, float* out, bool relu) {
  // What conv2d_f32_forward refuses (layers.h): outputs untouched.
  if (!detail::conv_dims_ok(d) || in == nullptr || w_rows == nullptr || b == nullptr || block == nullptr ||
      scratch == nullptr || out == nullptr)
    return;
  const size_t m = d.col_cols();
  const uint32_t kk = d.col_rows(), kw = bf16_words(kk), per = d.out_h() * d.out_w();
  const uint32_t bs = conv_block_samples(d);
  for (uint32_t n0 = 0; n0 < d.batch; n0 += bs) {
    const uint32_t count = n0 + bs <= d.batch ? bs : d.batch - n0;
    const uint32_t rows = count * per;
    // im2col in float32 (in L2), then pairs along K: B[kp][pixel] = (col[2kp], col[2kp+1]).
    im2col_f32(d, in, n0, count, block, rows);
    bf16_pack_row_pairs(block, rows, kk, rows, scratch, rows);
    tiles::gemm_bcast<Bf16, 4, 6>(
        tiles::BcastArgs<Bf16>{d.out_c, rows, kw, w_rows, kw, 1, scratch, rows, out + static_cast<size_t>(n0) * per, m},
        tiles::Epilogue{b, relu, false, nullptr});
  }
}

void conv2d_bf16_backward(const Conv2dDims& d, const float* in, const uint32_t* w_pairs, const float* dout, float* dw,
                          float* db, float* block, uint32_t* scratch, float* din, bool accumulate, double* grad_sq,
                          float* dw_scratch) {
  // What conv2d_f32_backward refuses (layers.h), and the scratch this one needs: outputs untouched.
  if (!detail::conv_dims_ok(d) || in == nullptr || w_pairs == nullptr || dout == nullptr || dw == nullptr ||
      db == nullptr || block == nullptr || scratch == nullptr || (accumulate && dw_scratch == nullptr))
    return;
  const size_t m = d.col_cols();
  const uint32_t kk = d.col_rows(), per = d.out_h() * d.out_w(), ow = bf16_words(d.out_c);
  bias_grad(dout, d.out_c, m, db, accumulate);
  // dW is summed over the blocks in dw_sum (dw itself unless accumulating onto a filled
  // block, which then gets one add: the rounding of adding two finished gradients).
  const size_t dw_floats = static_cast<size_t>(kk) * d.out_c;
  float* dw_sum = accumulate ? dw_scratch : dw;
  std::memset(dw_sum, 0, sizeof(float) * dw_floats);
  const uint32_t bs = conv_block_samples(d);
  for (uint32_t n0 = 0; n0 < d.batch; n0 += bs) {
    const uint32_t count = n0 + bs <= d.batch ? bs : d.batch - n0;
    const uint32_t rows = count * per, rw = bf16_words(rows);
    const float* dout0 = dout + static_cast<size_t>(n0) * per;
    uint32_t* col_w = scratch;                                    // [K][rw]: pairs of pixels
    uint32_t* dout_w = col_w + static_cast<size_t>(kk) * rw;      // [O][rw]
    uint32_t* dout_p = dout_w + static_cast<size_t>(d.out_c) * rw;  // [ceil(O/2)][rows]: pairs of channels
    im2col_f32(d, in, n0, count, block, rows);
    bf16_pack_rows(block, rows, kk, rows, col_w, rw);
    bf16_pack_rows(dout0, m, d.out_c, rows, dout_w, rw);
    // dW[o][k] += dout[o][.] . col[k][.] over this block's pixels.
    tiles::gemm_dot<Bf16, 4, 6>(tiles::DotArgs<Bf16>{d.out_c, kk, rw, dout_w, rw, col_w, rw, dw_sum, kk}, 512, kk);
    if (din == nullptr) continue;
    // dcol[k][pixel] = sum_o W[o][k] dout[o][pixel]: A(k, j) = w_pairs[j][k], B = dout pairs.
    bf16_pack_row_pairs(dout0, m, d.out_c, rows, dout_p, rows);
    tiles::gemm_bcast<Bf16, 4, 6>(tiles::BcastArgs<Bf16>{kk, rows, ow, w_pairs, 1, kk, dout_p, rows, block, rows},
                                  tiles::Epilogue{});
    col2im_f32(d, block, n0, count, din);
  }
  if (accumulate)
    for (size_t i = 0; i < dw_floats; ++i) dw[i] += dw_sum[i];
  add_squares(dw, dw_floats, grad_sq);
  add_squares(db, d.out_c, grad_sq);
}

void linear_bf16_forward(const LinearDims& d, const float* x, const uint32_t* w_rows, const float* b, float* y,
                         uint32_t* scratch) {
  // What linear_f32_forward refuses (layers.h): y untouched.
  if (x == nullptr || w_rows == nullptr || b == nullptr || y == nullptr || scratch == nullptr ||
      !detail::linear_strides_ok(d))
    return;
  const uint32_t ldy = d.y_stride(), iw = bf16_words(d.in);
  bf16_pack_rows(x, d.x_stride(), d.batch, d.in, scratch, iw);
  for (uint32_t n = 0; n < d.batch; ++n) std::memcpy(y + static_cast<size_t>(n) * ldy, b, sizeof(float) * d.out);
  // y[n][o] += x[n] . W[o]: blocks of 48 rows of W stay in L2 while chunks of 1024 words of
  // 8 samples stay in L1 (as linear_f32_forward).
  tiles::gemm_dot<Bf16, 8, 3>(tiles::DotArgs<Bf16>{d.batch, d.out, iw, scratch, iw, w_rows, iw, y, ldy}, 1024, 48);
}

void linear_bf16_backward(const LinearDims& d, const float* x, const uint32_t* w_pairs, const float* dy, float* dw,
                          float* db, float* dx, uint32_t* scratch, bool accumulate, double* grad_sq) {
  // What linear_f32_backward refuses (layers.h): dw, db and dx untouched.
  if (x == nullptr || w_pairs == nullptr || dy == nullptr || dw == nullptr || db == nullptr || scratch == nullptr ||
      !detail::linear_strides_ok(d))
    return;
  const uint32_t ldx = d.x_stride(), ldy = d.y_stride(), nw = bf16_words(d.batch), ow = bf16_words(d.out);
  if (!accumulate)
    for (uint32_t o = 0; o < d.out; ++o) db[o] = 0.0f;
  for (uint32_t n = 0; n < d.batch; ++n) {
    const float* row = dy + static_cast<size_t>(n) * ldy;
    for (uint32_t o = 0; o < d.out; ++o) db[o] += row[o];
  }
  uint32_t* x_p = scratch;                                  // [nw][in]: pairs of samples
  uint32_t* dy_p = x_p + static_cast<size_t>(nw) * d.in;    // [nw][out]
  uint32_t* dy_w = dy_p + static_cast<size_t>(nw) * d.out;  // [N][ow]: pairs of outputs
  bf16_pack_row_pairs(x, ldx, d.batch, d.in, x_p, d.in);
  bf16_pack_row_pairs(dy, ldy, d.batch, d.out, dy_p, d.out);
  // dW[o][i] (+)= sum_n dy[n][o] x[n][i]: A(o, j) = dy_p[j][o]; C written once, row by row,
  // its squared norm taken on the way.
  double sq = 0.0;
  tiles::gemm_bcast<Bf16, 4, 6>(tiles::BcastArgs<Bf16>{d.out, d.in, nw, dy_p, 1, d.out, x_p, d.in, dw, d.in},
                                tiles::Epilogue{nullptr, false, accumulate, grad_sq ? &sq : nullptr}, true);
  if (grad_sq) *grad_sq += sq;
  add_squares(db, d.out, grad_sq);
  if (dx == nullptr) return;
  // dx[n][i] = sum_o dy[n][o] W[o][i]: A(n, j) = dy_w[n][j], B = W's pair words.
  bf16_pack_rows(dy, ldy, d.batch, d.out, dy_w, ow);
  tiles::gemm_bcast<Bf16, 8, 3>(tiles::BcastArgs<Bf16>{d.batch, d.in, ow, dy_w, ow, 1, w_pairs, d.in, dx, ldx},
                                tiles::Epilogue{});
}

}  // namespace nn
}  // namespace sf

#pragma GCC pop_options

#else  // no bf16 on this build: precision_supported(kBf16) is false, so nothing calls these.

namespace sf {
namespace nn {

void conv2d_bf16_forward(const Conv2dDims&, const float*, const uint32_t*, const float*, float*, uint32_t*, float*, bool) {}
void conv2d_bf16_backward(const Conv2dDims&, const float*, const uint32_t*, const float*, float*, float*, float*, uint32_t*,
                          float*, bool, double*, float*) {}
void linear_bf16_forward(const LinearDims&, const float*, const uint32_t*, const float*, float*, uint32_t*) {}
void linear_bf16_backward(const LinearDims&, const float*, const uint32_t*, const float*, float*, float*, float*, uint32_t*,
                          bool, double*) {}

}  // namespace nn
}  // namespace sf

#endif  // SF_NN_BF16
