#include "slowfeat/nn/layers.h"

#include <cmath>
#include <cstring>
#include <limits>

#include "fixed_order_sum.h"
#include "layer_checks.h"
#if defined(__AVX512F__)
#include "tile_kernels.h"
#endif

#if defined(__AVX512F__) || defined(__AVX2__)
#include <immintrin.h>
#endif

namespace sf {
namespace nn {

namespace {

using detail::conv_dims_ok;

// Output columns ow whose input column iw = ow*stride - pad + kw lies inside [0, in_w).
void valid_range(uint32_t out_w, uint32_t in_w, uint32_t stride, uint32_t pad, uint32_t kw, uint32_t& lo,
                 uint32_t& hi) {
  lo = 0;
  while (lo < out_w && static_cast<int64_t>(lo) * stride + kw < pad) ++lo;
  hi = out_w;
  while (hi > lo && static_cast<int64_t>(hi - 1) * stride + kw - pad >= in_w) --hi;
}

// out[j] = src[2 j] for j < count: the stride-2 gather of im2col. With AVX-512, 16 outputs
// per step from two loads and one permute; masked loads never touch src beyond
// src[2 (count - 1)] (a masked-out lane does not access memory). Compilers do not vectorise
// the scalar loop themselves (short, strided).
void gather_stride2(const float* src, float* out, uint32_t count) {
  uint32_t j = 0;
#if defined(__AVX512F__)
  const __m512i even = _mm512_setr_epi32(0, 2, 4, 6, 8, 10, 12, 14, 16, 18, 20, 22, 24, 26, 28, 30);
  for (; j + 16 <= count; j += 16) {
    const __m512 a = _mm512_loadu_ps(src + 2 * j);
    const __m512 b = _mm512_maskz_loadu_ps(static_cast<__mmask16>(0x7fff), src + 2 * j + 16);
    _mm512_storeu_ps(out + j, _mm512_permutex2var_ps(a, even, b));
  }
  if (j < count) {
    const uint32_t r = count - j, need = 2 * r - 1;  // floats read: src[2j .. 2j + need)
    const __mmask16 ma = static_cast<__mmask16>(need >= 16 ? 0xffffu : (1u << need) - 1u);
    const __mmask16 mb = static_cast<__mmask16>(need > 16 ? (1u << (need - 16)) - 1u : 0u);
    const __m512 a = _mm512_maskz_loadu_ps(ma, src + 2 * j);
    const __m512 b = _mm512_maskz_loadu_ps(mb, src + 2 * j + 16);
    _mm512_mask_storeu_ps(out + j, static_cast<__mmask16>((1u << r) - 1u), _mm512_permutex2var_ps(a, even, b));
    return;
  }
#endif
  for (; j < count; ++j) out[j] = src[2 * j];
}

#if defined(__AVX512F__) || defined(__AVX2__)
// The paper network's convolutions (3x3, stride 2, pad 1, in_w = 2 out_w, out_w a multiple
// of 8): the three kw rows of a (ci, kh) patch row all read the same input row ih, at
// 2 ow - 1, 2 ow, 2 ow + 1. One pass splits the input row into its odd and even columns:
// kw = 1 is the even half, kw = 2 the odd half, kw = 0 the odd half shifted right by one
// (its ow = 0 entry is the left padding).
bool im2col_s2k3_applies(const Conv2dDims& d) {
  return d.kernel == 3 && d.stride == 2 && d.pad == 1 && d.in_w == 2 * d.out_w() && d.out_w() % 8 == 0 &&
         d.in_h == 2 * d.out_h();
}
#endif

#if defined(__AVX512F__)

void im2col_s2k3(const Conv2dDims& d, const float* in, uint32_t n0, uint32_t n_count, float* col, size_t ld) {
  const uint32_t oh_n = d.out_h(), ow_n = d.out_w();
  const size_t plane = static_cast<size_t>(d.in_h) * d.in_w;
  const __m512i even = _mm512_setr_epi32(0, 2, 4, 6, 8, 10, 12, 14, 16, 18, 20, 22, 24, 26, 28, 30);
  const __m512i odd = _mm512_setr_epi32(1, 3, 5, 7, 9, 11, 13, 15, 17, 19, 21, 23, 25, 27, 29, 31);
  const __m512 zero = _mm512_setzero_ps();
  // Outputs per step: 16, or 8 for an 8-wide row (the half-width store mask).
  const uint32_t step = ow_n >= 16 ? 16 : 8;
  const __mmask16 store = static_cast<__mmask16>(step == 16 ? 0xffffu : 0x00ffu);
  for (uint32_t ci = 0; ci < d.in_c; ++ci) {
    for (uint32_t kh = 0; kh < 3; ++kh) {
      float* r0 = col + (static_cast<size_t>(ci) * 3 + kh) * 3 * ld;
      float* r1 = r0 + ld;
      float* r2 = r1 + ld;
      for (uint32_t n = 0; n < n_count; ++n) {
        const float* src_plane = in + (static_cast<size_t>(ci) * d.batch + n0 + n) * plane;
        for (uint32_t oh = 0; oh < oh_n; ++oh) {
          const size_t at = (static_cast<size_t>(n) * oh_n + oh) * ow_n;
          const int64_t ih = static_cast<int64_t>(2 * oh + kh) - 1;
          if (ih < 0 || ih >= static_cast<int64_t>(d.in_h)) {
            for (uint32_t j = 0; j < ow_n; j += step) {
              _mm512_mask_storeu_ps(r0 + at + j, store, zero);
              _mm512_mask_storeu_ps(r1 + at + j, store, zero);
              _mm512_mask_storeu_ps(r2 + at + j, store, zero);
            }
            continue;
          }
          const float* src = src_plane + static_cast<size_t>(ih) * d.in_w;
          __m512 prev = zero;  // odd half of the previous step (left padding at first)
          for (uint32_t j = 0; j < ow_n; j += step) {
            const __m512 a = _mm512_loadu_ps(src + 2 * j);
            const __m512 b = step == 16 ? _mm512_loadu_ps(src + 2 * j + 16) : zero;
            const __m512 ev = _mm512_permutex2var_ps(a, even, b);
            const __m512 od = _mm512_permutex2var_ps(a, odd, b);
            // [prev[step-1], od[0 .. step-2]]: src[2 ow - 1].
            const __m512 sh = step == 16 ? _mm512_castsi512_ps(_mm512_alignr_epi32(
                                               _mm512_castps_si512(od), _mm512_castps_si512(prev), 15))
                                         : _mm512_castsi512_ps(_mm512_alignr_epi32(
                                               _mm512_castps_si512(od), _mm512_castps_si512(zero), 15));
            _mm512_mask_storeu_ps(r0 + at + j, store, sh);
            _mm512_mask_storeu_ps(r1 + at + j, store, ev);
            _mm512_mask_storeu_ps(r2 + at + j, store, od);
            prev = od;
          }
        }
      }
    }
  }
}
#elif defined(__AVX2__)
// The same split in 8 lanes (hosts without AVX-512; the generic loop below took a fifth of
// the paper network's train step there): 16 input floats -> 8 even and 8 odd columns.
void im2col_s2k3(const Conv2dDims& d, const float* in, uint32_t n0, uint32_t n_count, float* col, size_t ld) {
  const uint32_t oh_n = d.out_h(), ow_n = d.out_w();
  const size_t plane = static_cast<size_t>(d.in_h) * d.in_w;
  const __m256i rotate = _mm256_setr_epi32(7, 0, 1, 2, 3, 4, 5, 6);  // lane i <- lane i - 1
  const __m256 zero = _mm256_setzero_ps();
  for (uint32_t ci = 0; ci < d.in_c; ++ci) {
    for (uint32_t kh = 0; kh < 3; ++kh) {
      float* r0 = col + (static_cast<size_t>(ci) * 3 + kh) * 3 * ld;
      float* r1 = r0 + ld;
      float* r2 = r1 + ld;
      for (uint32_t n = 0; n < n_count; ++n) {
        const float* src_plane = in + (static_cast<size_t>(ci) * d.batch + n0 + n) * plane;
        for (uint32_t oh = 0; oh < oh_n; ++oh) {
          const size_t at = (static_cast<size_t>(n) * oh_n + oh) * ow_n;
          const int64_t ih = static_cast<int64_t>(2 * oh + kh) - 1;
          if (ih < 0 || ih >= static_cast<int64_t>(d.in_h)) {
            for (uint32_t j = 0; j < ow_n; j += 8) {
              _mm256_storeu_ps(r0 + at + j, zero);
              _mm256_storeu_ps(r1 + at + j, zero);
              _mm256_storeu_ps(r2 + at + j, zero);
            }
            continue;
          }
          const float* src = src_plane + static_cast<size_t>(ih) * d.in_w;
          __m256 prev = zero;  // odd half of the previous step, rotated (left padding at first)
          for (uint32_t j = 0; j < ow_n; j += 8) {
            const __m256 a = _mm256_loadu_ps(src + 2 * j);
            const __m256 b = _mm256_loadu_ps(src + 2 * j + 8);
            // shuffle_ps works within 128-bit halves: [a0 a2 b0 b2 | a4 a6 b4 b6]; the 64-bit
            // permute (0, 2, 1, 3) puts the pairs in order.
            const __m256 ev = _mm256_castpd_ps(
                _mm256_permute4x64_pd(_mm256_castps_pd(_mm256_shuffle_ps(a, b, _MM_SHUFFLE(2, 0, 2, 0))), 0xd8));
            const __m256 od = _mm256_castpd_ps(
                _mm256_permute4x64_pd(_mm256_castps_pd(_mm256_shuffle_ps(a, b, _MM_SHUFFLE(3, 1, 3, 1))), 0xd8));
            // [prev[7], od[0 .. 6]]: src[2 ow - 1].
            const __m256 od_rot = _mm256_permutevar8x32_ps(od, rotate);
            _mm256_storeu_ps(r0 + at + j, _mm256_blend_ps(od_rot, prev, 0x01));
            _mm256_storeu_ps(r1 + at + j, ev);
            _mm256_storeu_ps(r2 + at + j, od);
            prev = od_rot;
          }
        }
      }
    }
  }
}
#endif

}  // namespace

void im2col_f32(const Conv2dDims& d, const float* in, uint32_t n0, uint32_t n_count, float* col, size_t ld) {
  if (!conv_dims_ok(d) || in == nullptr || col == nullptr || n0 > d.batch || n_count > d.batch - n0 ||
      ld < static_cast<size_t>(n_count) * d.out_h() * d.out_w())
    return;
#if defined(__AVX512F__) || defined(__AVX2__)
  if (im2col_s2k3_applies(d)) {
    im2col_s2k3(d, in, n0, n_count, col, ld);
    return;
  }
#endif
  const uint32_t oh_n = d.out_h(), ow_n = d.out_w(), k = d.kernel;
  const size_t cols = ld, plane = static_cast<size_t>(d.in_h) * d.in_w;
  for (uint32_t ci = 0; ci < d.in_c; ++ci) {
    for (uint32_t kh = 0; kh < k; ++kh) {
      for (uint32_t kw = 0; kw < k; ++kw) {
        float* row = col + ((static_cast<size_t>(ci) * k + kh) * k + kw) * cols;
        uint32_t lo, hi;
        valid_range(ow_n, d.in_w, d.stride, d.pad, kw, lo, hi);
        for (uint32_t n = 0; n < n_count; ++n) {
          const float* src_plane = in + (static_cast<size_t>(ci) * d.batch + n0 + n) * plane;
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
            const float* __restrict src = src_plane + (base + static_cast<int64_t>(lo) * d.stride);
            const uint32_t count = hi - lo;
            float* __restrict out = dst + lo;
            if (d.stride == 2) {
              gather_stride2(src, out, count);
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
#if defined(__AVX512F__)
// col2im for im2col_s2k3's case, written row by row of din (no zero-fill, no scatter): input
// row ih receives kh = 1 of output row ih/2 when ih is even, kh = 0 of (ih+1)/2 and kh = 2 of
// (ih-1)/2 when odd; within a row, even column 2 ow gets the kw = 1 entry of ow and odd
// column 2 ow + 1 the kw = 2 entry of ow plus the kw = 0 entry of ow + 1.
void col2im_s2k3(const Conv2dDims& d, const float* col, size_t ld, uint32_t n0, uint32_t count, float* din) {
  const uint32_t oh_n = d.out_h(), ow_n = d.out_w();
  const size_t plane = static_cast<size_t>(d.in_h) * d.in_w;
  const __m512i lo_idx = _mm512_setr_epi32(0, 16, 1, 17, 2, 18, 3, 19, 4, 20, 5, 21, 6, 22, 7, 23);
  const __m512i hi_idx = _mm512_setr_epi32(8, 24, 9, 25, 10, 26, 11, 27, 12, 28, 13, 29, 14, 30, 15, 31);
  const uint32_t step = ow_n >= 16 ? 16 : 8;
  const __mmask16 full = static_cast<__mmask16>(step == 16 ? 0xffffu : 0x00ffu);
  const __mmask16 last = static_cast<__mmask16>(full >> 1);  // r0[ow + 1] beyond the row
  for (uint32_t ci = 0; ci < d.in_c; ++ci) {
    const float* rows = col + static_cast<size_t>(ci) * 9 * ld;  // (kh, kw) row = rows + (3 kh + kw) ld
    for (uint32_t j = 0; j < count; ++j) {
      float* dst_plane = din + (static_cast<size_t>(ci) * d.batch + n0 + j) * plane;
      for (uint32_t ih = 0; ih < d.in_h; ++ih) {
        // Up to two (kh, oh) sources for this row.
        uint32_t kh_a = 1, oh_a = ih / 2, kh_b = 0, oh_b = 0;
        bool has_a = true, has_b = false;
        if (ih % 2 == 1) {
          kh_a = 2, oh_a = (ih - 1) / 2;
          if ((ih + 1) / 2 < oh_n) has_b = true, kh_b = 0, oh_b = (ih + 1) / 2;
        }
        float* dst = dst_plane + static_cast<size_t>(ih) * d.in_w;
        const size_t at_a = (static_cast<size_t>(j) * oh_n + oh_a) * ow_n;
        const size_t at_b = (static_cast<size_t>(j) * oh_n + oh_b) * ow_n;
        for (uint32_t q = 0; q < ow_n; q += step) {
          const __mmask16 shifted = q + step < ow_n ? full : last;
          __m512 ev = _mm512_setzero_ps(), od = _mm512_setzero_ps();
          if (has_a) {
            const float* r = rows + 3 * kh_a * ld + at_a + q;
            ev = _mm512_maskz_loadu_ps(full, r + ld);
            od = _mm512_add_ps(_mm512_maskz_loadu_ps(full, r + 2 * ld), _mm512_maskz_loadu_ps(shifted, r + 1));
          }
          if (has_b) {
            const float* r = rows + 3 * kh_b * ld + at_b + q;
            ev = _mm512_add_ps(ev, _mm512_maskz_loadu_ps(full, r + ld));
            od = _mm512_add_ps(od, _mm512_add_ps(_mm512_maskz_loadu_ps(full, r + 2 * ld),
                                                 _mm512_maskz_loadu_ps(shifted, r + 1)));
          }
          _mm512_storeu_ps(dst + 2 * q, _mm512_permutex2var_ps(ev, lo_idx, od));
          if (step == 16) _mm512_storeu_ps(dst + 2 * q + 16, _mm512_permutex2var_ps(ev, hi_idx, od));
        }
      }
    }
  }
}
#endif

void col2im_block(const Conv2dDims& d, const float* col, size_t ld, uint32_t n0, uint32_t count, float* din) {
#if defined(__AVX512F__)
  if (im2col_s2k3_applies(d)) {
    col2im_s2k3(d, col, ld, n0, count, din);
    return;
  }
#endif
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
            float* __restrict dst = dst_plane + (base + static_cast<int64_t>(lo) * d.stride);
            const float* __restrict from = src + lo;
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

}  // namespace

void col2im_f32(const Conv2dDims& d, const float* col, uint32_t n0, uint32_t count, float* din) {
  if (!conv_dims_ok(d) || col == nullptr || din == nullptr || n0 > d.batch || count > d.batch - n0) return;
  col2im_block(d, col, static_cast<size_t>(count) * d.out_h() * d.out_w(), n0, count, din);
}

void conv2d_f32_forward(const Conv2dDims& d, const float* in, const float* w, const float* b, float* col_full,
                        float* block_buf, float* out, GemmScratch& s, bool relu) {
  if (!conv_dims_ok(d) || in == nullptr || w == nullptr || b == nullptr || out == nullptr ||
      (col_full == nullptr && block_buf == nullptr))
    return;
  const uint32_t m = static_cast<uint32_t>(d.col_cols()), kk = d.col_rows(), per = d.out_h() * d.out_w();
  const uint32_t block = conv_block_samples(d);
  for (uint32_t n0 = 0; n0 < d.batch; n0 += block) {
    const uint32_t count = n0 + block <= d.batch ? block : d.batch - n0;
    const uint32_t rows = count * per;
    float* col = col_full ? col_full + static_cast<size_t>(n0) * per : block_buf;
    const uint32_t ld = col_full ? m : rows;
    im2col_f32(d, in, n0, count, col, ld);
    float* out0 = out + static_cast<size_t>(n0) * per;
#if defined(__AVX512F__)
    // out block (O x rows, row stride M) = W (O x K) col (K x rows) + b, ReLU fused: the
    // im2col block is the kernel's B operand as it stands (no packing).
    (void)s;
    tiles::gemm_bcast<tiles::F32, 4, 6>(tiles::BcastArgs<tiles::F32>{d.out_c, rows, kk, w, kk, 1, col, ld, out0, m},
                                         tiles::Epilogue{b, relu, false, nullptr});
#else
    for (uint32_t co = 0; co < d.out_c; ++co) {
      float* row = out0 + static_cast<size_t>(co) * m;
      for (uint32_t i = 0; i < rows; ++i) row[i] = b[co];
    }
    // Column-major view: out block (rows x O, leading dim M) += col (rows x K) * W (K x O),
    // with W OIHW = (K x O) column-major.
    gemm_f32(Op::kN, Op::kN, rows, d.out_c, kk, col, ld, w, kk, out0, m, true, s);
    if (relu)
      for (uint32_t co = 0; co < d.out_c; ++co) relu_f32_forward(out0 + static_cast<size_t>(co) * m, rows);
#endif
  }
}

namespace {

// Adds the squares of x[0, n) to *sq (nullptr: nothing), in the train step's fixed order.
void add_squares(const float* x, size_t n, double* sq) {
  if (sq != nullptr) *sq += detail::fixed_order_sum_squares(x, n);
}

}  // namespace

void conv2d_f32_backward(const Conv2dDims& d, const float* in, const float* col_full, const float* w,
                         const float* dout, float* dw, float* db, float* block_buf, float* din, GemmScratch& s,
                         bool accumulate, double* grad_sq) {
  if (!conv_dims_ok(d) || (in == nullptr && col_full == nullptr) || w == nullptr || dout == nullptr || dw == nullptr ||
      db == nullptr || block_buf == nullptr)
    return;
  const uint32_t m = static_cast<uint32_t>(d.col_cols()), kk = d.col_rows(), per = d.out_h() * d.out_w();
  for (uint32_t co = 0; co < d.out_c; ++co) {
    const float* row = dout + static_cast<size_t>(co) * m;
    float acc[16] = {};
    size_t i = 0;
    for (; i + 16 <= m; i += 16)
      for (int j = 0; j < 16; ++j) acc[j] += row[i + j];
    float sum = 0.0f;
    for (; i < m; ++i) sum += row[i];
    for (int j = 0; j < 16; ++j) sum += acc[j];
    db[co] = accumulate ? db[co] + sum : sum;
  }
  const uint32_t block = conv_block_samples(d);
#if defined(__AVX512F__)
  // dW (O x K) += dout (O x M) . col (K x M) in the dot form over the pixels, block by block
  // while the block's im2col is in cache; dcol (K x rows) = W^T dout in the broadcast form
  // (A(k, o) = W[o][k]), then col2im. No packing, no transposed copy. When accumulating, the
  // layer's dW is summed in the result scratch first and added to dw once, so that adding
  // onto a filled block rounds like adding two finished gradients.
  const size_t dw_floats = static_cast<size_t>(kk) * d.out_c;
  float* dw_sum = accumulate && s.result != nullptr && s.result_floats >= dw_floats ? s.result : dw;
  if (!accumulate || dw_sum != dw) std::memset(dw_sum, 0, sizeof(float) * dw_floats);
  for (uint32_t n0 = 0; n0 < d.batch; n0 += block) {
    const uint32_t count = n0 + block <= d.batch ? block : d.batch - n0;
    const uint32_t rows = count * per;
    const float* dout0 = dout + static_cast<size_t>(n0) * per;
    const float* col = col_full ? col_full + static_cast<size_t>(n0) * per : block_buf;
    const uint32_t ld = col_full ? m : rows;
    if (!col_full) im2col_f32(d, in, n0, count, block_buf, rows);
    tiles::gemm_dot<tiles::F32, 4, 6>(tiles::DotArgs<tiles::F32>{d.out_c, kk, rows, dout0, m, col, ld, dw_sum, kk},
                                       512, kk);
    if (din == nullptr) continue;
    tiles::gemm_bcast<tiles::F32, 4, 6>(
        tiles::BcastArgs<tiles::F32>{kk, rows, d.out_c, w, 1, kk, dout0, m, block_buf, rows}, tiles::Epilogue{});
    col2im_block(d, block_buf, rows, n0, count, din);
  }
  if (dw_sum != dw)
    for (size_t i = 0; i < dw_floats; ++i) dw[i] += dw_sum[i];
#else
  // With a result buffer (host), dW^T (O x K) = dout^T (O x M) * col (M x K) is accumulated
  // there and transposed at the end: packing the small dout^T transposed and col as a plain
  // column-major operand is cheaper than packing col^T. Without one (controller), directly
  // dW (K x O) = col^T (K x M) * dout (M x O).
  const bool transposed = s.result != nullptr && s.result_floats >= static_cast<size_t>(kk) * d.out_c;
  for (uint32_t n0 = 0; n0 < d.batch; n0 += block) {
    const uint32_t count = n0 + block <= d.batch ? block : d.batch - n0;
    const uint32_t rows = count * per;
    const float* dout0 = dout + static_cast<size_t>(n0) * per;
    const bool acc = n0 > 0 || (accumulate && !transposed);
    const float* col = col_full ? col_full + static_cast<size_t>(n0) * per : block_buf;
    const uint32_t ld = col_full ? m : rows;
    if (!col_full) im2col_f32(d, in, n0, count, block_buf, rows);
    if (transposed)
      gemm_f32(Op::kT, Op::kN, d.out_c, kk, rows, dout0, m, col, ld, s.result, d.out_c, acc, s);
    else
      gemm_f32(Op::kT, Op::kN, kk, d.out_c, rows, col, ld, dout0, m, dw, kk, acc, s);
    if (din == nullptr) continue;
    // dcol block (rows x K) = dout block (rows x O) * W^T (O x K), then scattered into din
    // while it is still in cache.
    gemm_f32(Op::kN, Op::kT, rows, kk, d.out_c, dout0, m, w, kk, block_buf, rows, false, s);
    col2im_block(d, block_buf, rows, n0, count, din);
  }
  if (transposed)
    for (uint32_t co = 0; co < d.out_c; ++co)
      for (uint32_t r = 0; r < kk; ++r) {
        const float g = s.result[static_cast<size_t>(r) * d.out_c + co];
        float& out = dw[static_cast<size_t>(co) * kk + r];
        out = accumulate ? out + g : g;
      }
#endif
  add_squares(dw, static_cast<size_t>(kk) * d.out_c, grad_sq);
  add_squares(db, d.out_c, grad_sq);
}

void linear_f32_forward(const LinearDims& d, const float* x, const float* w, const float* b, float* y,
                        GemmScratch& s) {
  if (x == nullptr || w == nullptr || b == nullptr || y == nullptr || !detail::linear_strides_ok(d)) return;
  const uint32_t ldy = d.y_stride();
#if defined(__AVX512F__)
  // Batched: y[n][o] = x[n] . W[o] in the dot form, W read in place (Eigen would first pack
  // the whole 8 MB of fc1): blocks of 48 rows of W stay in L2 while chunks of 1024 inputs of
  // 8 samples stay in L1.
  if (d.batch > 1) {
    for (uint32_t n = 0; n < d.batch; ++n) std::memcpy(y + static_cast<size_t>(n) * ldy, b, sizeof(float) * d.out);
    tiles::gemm_dot<tiles::F32, 8, 3>(tiles::DotArgs<tiles::F32>{d.batch, d.out, d.in, x, d.x_stride(), w, d.in, y, ldy},
                                       1024, 48);
    return;
  }
#endif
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

namespace {

// db (+)= sum_n dy[n]; its squares go to *grad_sq.
void linear_bias_grad(const LinearDims& d, const float* dy, float* db, bool accumulate, double* grad_sq) {
  const uint32_t ldy = d.y_stride();
  if (!accumulate)
    for (uint32_t o = 0; o < d.out; ++o) db[o] = 0.0f;
  for (uint32_t n = 0; n < d.batch; ++n) {
    const float* row = dy + static_cast<size_t>(n) * ldy;
    for (uint32_t o = 0; o < d.out; ++o) db[o] += row[o];
  }
  add_squares(db, d.out, grad_sq);
}

// dx [N][in] = dy W.
void linear_input_grad(const LinearDims& d, const float* w, const float* dy, float* dx, GemmScratch& s) {
  const uint32_t ldx = d.x_stride(), ldy = d.y_stride();
#if defined(__AVX512F__)
  // sum_o dy[n][o] W[o][.]: W streamed once per column tile, dy broadcast.
  (void)s;
  tiles::gemm_bcast<tiles::F32, 8, 3>(tiles::BcastArgs<tiles::F32>{d.batch, d.in, d.out, dy, ldy, 1, w, d.in, dx, ldx},
                                       tiles::Epilogue{});
#else
  // dx (in x N) = W (in x out) * dy (out x N)
  gemm_f32(Op::kN, Op::kN, d.in, d.batch, d.out, w, d.in, dy, ldy, dx, ldx, false, s);
#endif
}

}  // namespace

void linear_f32_backward(const LinearDims& d, const float* x, const float* w, const float* dy, float* dw, float* db,
                         float* dx, GemmScratch& s, bool accumulate, double* grad_sq) {
  if (x == nullptr || w == nullptr || dy == nullptr || dw == nullptr || db == nullptr || !detail::linear_strides_ok(d))
    return;
  const uint32_t ldx = d.x_stride(), ldy = d.y_stride();
#if defined(__AVX512F__)
  // dW [out][in] (+)= sum_n dy[n][o] x[n][.] in the broadcast form (A(o, n) = dy[n][o]),
  // written once with its squared norm taken on the way (the gradient norm costs no pass).
  // Accumulating into a zeroed block saves a memset of the gradient per step (Adam zeroes
  // gradients as it reads them).
  double sq = 0.0;
  tiles::gemm_bcast<tiles::F32, 4, 6>(tiles::BcastArgs<tiles::F32>{d.out, d.in, d.batch, dy, 1, ldy, x, ldx, dw, d.in},
                                       tiles::Epilogue{nullptr, false, accumulate, grad_sq ? &sq : nullptr}, true);
  if (grad_sq) *grad_sq += sq;
#else
  // dW (in x out) = x (in x N) * dy^T (N x out).
  gemm_f32(Op::kN, Op::kT, d.in, d.out, d.batch, x, ldx, dy, ldy, dw, d.in, accumulate, s);
  add_squares(dw, static_cast<size_t>(d.in) * d.out, grad_sq);
#endif
  linear_bias_grad(d, dy, db, accumulate, grad_sq);
  if (dx != nullptr) linear_input_grad(d, w, dy, dx, s);
}

void linear_f32_backward_input(const LinearDims& d, const float* w, const float* dy, float* db, float* dx,
                               GemmScratch& s, bool accumulate, double* grad_sq) {
  if (w == nullptr || dy == nullptr || db == nullptr || !detail::linear_strides_ok(d)) return;
  linear_bias_grad(d, dy, db, accumulate, grad_sq);
  if (dx != nullptr) linear_input_grad(d, w, dy, dx, s);
}

void relu_f32_forward(float* x, size_t n) {
  if (x == nullptr) return;
  for (size_t i = 0; i < n; ++i) x[i] = x[i] > 0.0f ? x[i] : 0.0f;
}

void relu_f32_backward(const float* y, float* dy, size_t n) {
  if (y == nullptr || dy == nullptr) return;
  for (size_t i = 0; i < n; ++i) dy[i] = y[i] > 0.0f ? dy[i] : 0.0f;
}

float huber_f32_forward(const float* pred, const float* target, uint32_t n, float delta) {
  if ((n && (pred == nullptr || target == nullptr)) || !(delta > 0.0f)) return std::numeric_limits<float>::quiet_NaN();
  double sum = 0.0;
  for (uint32_t i = 0; i < n; ++i) {
    const float e = pred[i] - target[i];
    const float a = std::fabs(e);
    sum += a < delta ? 0.5 * static_cast<double>(e) * e / delta : static_cast<double>(a) - 0.5 * delta;
  }
  return n ? static_cast<float>(sum / n) : 0.0f;
}

void huber_f32_backward(const float* pred, const float* target, uint32_t n, float delta, float* dpred) {
  if (pred == nullptr || target == nullptr || dpred == nullptr || !(delta > 0.0f)) return;
  const float inv_n = n ? 1.0f / static_cast<float>(n) : 0.0f;
  for (uint32_t i = 0; i < n; ++i) {
    const float e = pred[i] - target[i];
    const float g = std::fabs(e) < delta ? e / delta : (e > 0.0f ? 1.0f : -1.0f);
    dpred[i] = g * inv_n;
  }
}

}  // namespace nn
}  // namespace sf
