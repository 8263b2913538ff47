#include "slowfeat/nn/layers.h"

#include <cmath>
#include <cstring>

namespace sf {
namespace nn {

namespace {

// Output columns ow whose input column iw = ow*stride - pad + kw lies inside [0, in_w).
void valid_range(uint32_t out_w, uint32_t in_w, uint32_t stride, uint32_t pad, uint32_t kw, uint32_t& lo,
                 uint32_t& hi) {
  lo = 0;
  while (lo < out_w && static_cast<int64_t>(lo) * stride + kw < pad) ++lo;
  hi = out_w;
  while (hi > lo && static_cast<int64_t>(hi - 1) * stride + kw - pad >= in_w) --hi;
}

}  // namespace

void im2col_f32(const Conv2dDims& d, const float* in, float* col) {
  const uint32_t oh_n = d.out_h(), ow_n = d.out_w(), k = d.kernel;
  const size_t cols = d.col_cols(), plane = static_cast<size_t>(d.in_h) * d.in_w;
  for (uint32_t ci = 0; ci < d.in_c; ++ci) {
    for (uint32_t kh = 0; kh < k; ++kh) {
      for (uint32_t kw = 0; kw < k; ++kw) {
        float* row = col + ((static_cast<size_t>(ci) * k + kh) * k + kw) * cols;
        uint32_t lo, hi;
        valid_range(ow_n, d.in_w, d.stride, d.pad, kw, lo, hi);
        for (uint32_t n = 0; n < d.batch; ++n) {
          const float* src_plane = in + (static_cast<size_t>(ci) * d.batch + n) * plane;
          for (uint32_t oh = 0; oh < oh_n; ++oh) {
            float* dst = row + (static_cast<size_t>(n) * oh_n + oh) * ow_n;
            const int64_t ih = static_cast<int64_t>(oh) * d.stride + kh - d.pad;
            if (ih < 0 || ih >= static_cast<int64_t>(d.in_h)) {
              std::memset(dst, 0, sizeof(float) * ow_n);
              continue;
            }
            // Index of input column iw = ow*stride + kw - pad in this row, >= 0 for ow >= lo.
            const int64_t base = ih * d.in_w + static_cast<int64_t>(kw) - d.pad;
            for (uint32_t ow = 0; ow < lo; ++ow) dst[ow] = 0.0f;
            const float* src = src_plane + (base + static_cast<int64_t>(lo) * d.stride);
            const uint32_t count = hi - lo;
            float* out = dst + lo;
            if (d.stride == 2) {
              for (uint32_t j = 0; j < count; ++j) out[j] = src[2 * j];
            } else {
              for (uint32_t j = 0; j < count; ++j) out[j] = src[static_cast<size_t>(j) * d.stride];
            }
            for (uint32_t ow = hi; ow < ow_n; ++ow) dst[ow] = 0.0f;
          }
        }
      }
    }
  }
}

namespace {

// col2im for samples [n0, n0 + count) from a column block whose rows have stride `ld` and
// start at that block's first column; zeroes and fills only those samples' planes of din.
void col2im_block(const Conv2dDims& d, const float* col, size_t ld, uint32_t n0, uint32_t count, float* din) {
  const uint32_t oh_n = d.out_h(), ow_n = d.out_w(), k = d.kernel;
  const size_t plane = static_cast<size_t>(d.in_h) * d.in_w;
  for (uint32_t ci = 0; ci < d.in_c; ++ci)
    std::memset(din + (static_cast<size_t>(ci) * d.batch + n0) * plane, 0, sizeof(float) * plane * count);
  for (uint32_t ci = 0; ci < d.in_c; ++ci) {
    for (uint32_t kh = 0; kh < k; ++kh) {
      for (uint32_t kw = 0; kw < k; ++kw) {
        const float* row = col + ((static_cast<size_t>(ci) * k + kh) * k + kw) * ld;
        uint32_t lo, hi;
        valid_range(ow_n, d.in_w, d.stride, d.pad, kw, lo, hi);
        for (uint32_t j = 0; j < count; ++j) {
          float* dst_plane = din + (static_cast<size_t>(ci) * d.batch + n0 + j) * plane;
          for (uint32_t oh = 0; oh < oh_n; ++oh) {
            const int64_t ih = static_cast<int64_t>(oh) * d.stride + kh - d.pad;
            if (ih < 0 || ih >= static_cast<int64_t>(d.in_h)) continue;
            const float* src = row + (static_cast<size_t>(j) * oh_n + oh) * ow_n;
            const int64_t base = ih * d.in_w + static_cast<int64_t>(kw) - d.pad;
            float* dst = dst_plane + (base + static_cast<int64_t>(lo) * d.stride);
            const float* from = src + lo;
            const uint32_t cnt = hi - lo;
            if (d.stride == 2) {
              for (uint32_t q = 0; q < cnt; ++q) dst[2 * q] += from[q];
            } else {
              for (uint32_t q = 0; q < cnt; ++q) dst[static_cast<size_t>(q) * d.stride] += from[q];
            }
          }
        }
      }
    }
  }
}

// Floats of one dcol block in conv2d_f32_backward: small enough to stay in L2 between the
// GEMM that writes it and the col2im that reads it.
constexpr size_t kDcolBlockFloats = 64u * 1024u;

}  // namespace

void col2im_f32(const Conv2dDims& d, const float* col, float* din) { col2im_block(d, col, d.col_cols(), 0, d.batch, din); }

void conv2d_f32_forward(const Conv2dDims& d, const float* in, const float* w, const float* b, float* col, float* out,
                        GemmScratch& s) {
  im2col_f32(d, in, col);
  const size_t m = d.col_cols();
  for (uint32_t co = 0; co < d.out_c; ++co) {
    float* row = out + co * m;
    const float bias = b[co];
    for (size_t i = 0; i < m; ++i) row[i] = bias;
  }
  // Column-major view: out (M x O) += col (M x K) * W (K x O), with W OIHW = (K x O) col-major.
  gemm_f32(Op::kN, Op::kN, static_cast<uint32_t>(m), d.out_c, d.col_rows(), col, static_cast<uint32_t>(m), w,
           d.col_rows(), out, static_cast<uint32_t>(m), true, s);
}

void conv2d_f32_backward(const Conv2dDims& d, const float* col, const float* w, const float* dout, float* dw,
                         float* db, float* dcol, float* din, GemmScratch& s) {
  const uint32_t m = static_cast<uint32_t>(d.col_cols()), kk = d.col_rows();
  if (s.result != nullptr && s.result_floats >= static_cast<size_t>(kk) * d.out_c) {
    // dW^T (O x K) = dout^T (O x M) * col (M x K), then transposed into dW: packing the
    // small dout^T transposed and col as a plain column-major operand is cheaper than
    // packing the big col^T transposed.
    gemm_f32(Op::kT, Op::kN, d.out_c, kk, m, dout, m, col, m, s.result, d.out_c, false, s);
    for (uint32_t co = 0; co < d.out_c; ++co)
      for (uint32_t r = 0; r < kk; ++r) dw[static_cast<size_t>(co) * kk + r] = s.result[static_cast<size_t>(r) * d.out_c + co];
  } else {
    // dW (K x O) = col^T (K x M) * dout (M x O)
    gemm_f32(Op::kT, Op::kN, kk, d.out_c, m, col, m, dout, m, dw, kk, false, s);
  }
  for (uint32_t co = 0; co < d.out_c; ++co) {
    const float* row = dout + static_cast<size_t>(co) * m;
    float acc[16] = {};
    size_t i = 0;
    for (; i + 16 <= m; i += 16)
      for (int j = 0; j < 16; ++j) acc[j] += row[i + j];
    float sum = 0.0f;
    for (; i < m; ++i) sum += row[i];
    for (int j = 0; j < 16; ++j) sum += acc[j];
    db[co] = sum;
  }
  if (din == nullptr) return;
  // dcol (M x K) = dout (M x O) * W^T (O x K), a block of samples at a time so that each
  // block of dcol is still in cache when col2im scatters it into din.
  const uint32_t per = d.out_h() * d.out_w();
  uint32_t chunk = static_cast<uint32_t>(kDcolBlockFloats / (static_cast<size_t>(per) * kk));
  if (chunk < 1) chunk = 1;
  for (uint32_t n0 = 0; n0 < d.batch; n0 += chunk) {
    const uint32_t count = n0 + chunk <= d.batch ? chunk : d.batch - n0;
    const uint32_t rows = count * per;
    gemm_f32(Op::kN, Op::kT, rows, kk, d.out_c, dout + static_cast<size_t>(n0) * per, m, w, kk, dcol, rows, false, s);
    col2im_block(d, dcol, rows, n0, count, din);
  }
}

void linear_f32_forward(const LinearDims& d, const float* x, const float* w, const float* b, float* y,
                        GemmScratch& s) {
  const uint32_t ldy = d.y_stride();
  if (d.batch > 1 && s.result != nullptr && s.result_floats >= static_cast<size_t>(d.batch) * d.out) {
    // y^T (N x out) = x^T (N x in) * W^T... as column-major: t (N x out) = op(x) * Wc with
    // Wc = W viewed as (in x out) column-major. The big W is then packed as a plain
    // column-major operand (4 streams) instead of transposed (48 streams).
    gemm_f32(Op::kT, Op::kN, d.batch, d.out, d.in, x, d.x_stride(), w, d.in, s.result, d.batch, false, s);
    for (uint32_t n = 0; n < d.batch; ++n) {
      float* row = y + static_cast<size_t>(n) * ldy;
      for (uint32_t o = 0; o < d.out; ++o) row[o] = s.result[static_cast<size_t>(o) * d.batch + n] + b[o];
    }
    return;
  }
  for (uint32_t n = 0; n < d.batch; ++n) std::memcpy(y + static_cast<size_t>(n) * ldy, b, sizeof(float) * d.out);
  // y (out x N) += W^T (out x in) * x (in x N); W [out][in] row-major = (in x out) col-major.
  gemm_f32(Op::kT, Op::kN, d.out, d.batch, d.in, w, d.in, x, d.x_stride(), y, ldy, true, s);
}

void linear_f32_backward(const LinearDims& d, const float* x, const float* w, const float* dy, float* dw, float* db,
                         float* dx, GemmScratch& s) {
  const uint32_t ldx = d.x_stride(), ldy = d.y_stride();
  // dW (in x out) = x (in x N) * dy^T (N x out)
  gemm_f32(Op::kN, Op::kT, d.in, d.out, d.batch, x, ldx, dy, ldy, dw, d.in, false, s);
  for (uint32_t o = 0; o < d.out; ++o) db[o] = 0.0f;
  for (uint32_t n = 0; n < d.batch; ++n) {
    const float* row = dy + static_cast<size_t>(n) * ldy;
    for (uint32_t o = 0; o < d.out; ++o) db[o] += row[o];
  }
  if (dx == nullptr) return;
  // dx (in x N) = W (in x out) * dy (out x N)
  gemm_f32(Op::kN, Op::kN, d.in, d.batch, d.out, w, d.in, dy, ldy, dx, ldx, false, s);
}

void relu_f32_forward(float* x, size_t n) {
  for (size_t i = 0; i < n; ++i) x[i] = x[i] > 0.0f ? x[i] : 0.0f;
}

void relu_f32_backward(const float* y, float* dy, size_t n) {
  for (size_t i = 0; i < n; ++i) dy[i] = y[i] > 0.0f ? dy[i] : 0.0f;
}

float huber_f32_forward(const float* pred, const float* target, uint32_t n, float delta) {
  double sum = 0.0;
  for (uint32_t i = 0; i < n; ++i) {
    const float e = pred[i] - target[i];
    const float a = std::fabs(e);
    sum += a < delta ? 0.5 * static_cast<double>(e) * e / delta : static_cast<double>(a) - 0.5 * delta;
  }
  return n ? static_cast<float>(sum / n) : 0.0f;
}

void huber_f32_backward(const float* pred, const float* target, uint32_t n, float delta, float* dpred) {
  const float inv_n = n ? 1.0f / static_cast<float>(n) : 0.0f;
  for (uint32_t i = 0; i < n; ++i) {
    const float e = pred[i] - target[i];
    const float g = std::fabs(e) < delta ? e / delta : (e > 0.0f ? 1.0f : -1.0f);
    dpred[i] = g * inv_n;
  }
}

}  // namespace nn
}  // namespace sf
