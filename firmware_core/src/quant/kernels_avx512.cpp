// The host fast path of the int8 kernels: AVX-512 VNNI (VPDPBUSD: four u8 x s8 products summed
// into each int32 lane). Compiled for SLOWFEAT_NN_ARCH like the float kernels; without VNNI in
// those flags this file only reports that the path is absent.
//
// VPDPBUSD multiplies unsigned by signed bytes, so activations enter as u = x + 128 (x XOR 0x80)
// and the accumulator is corrected by the weight sums:
//   sum (x - zp) w = sum u w - (zp + 128) sum w,
// exact in wrapping int32 arithmetic (the true value fits, see kernels.h). Activations after a
// ReLU and the input frame have zp = -128, where the correction vanishes.
// Lanes run over output channels: the k4-interleaved weights put 16 channels x 4 inputs in one
// 64-byte vector, and one broadcast of four input bytes feeds all of them. conv2d_s8 takes
// kConvVnniColumns pixels at a time (a partial im2col in uint8), 64 channels per pass; any
// channel count works (the last vector is masked). Requantisation is vectorised with 64-bit
// products and gives requantize()'s results bit for bit.
#include "kernels_impl.h"

#if defined(__AVX512VNNI__) && defined(__AVX512BW__) && defined(__AVX512VL__) && defined(__AVX512F__)
#define SF_QUANT_VNNI 1
#include <immintrin.h>
#endif

#include <cstring>

namespace sf {
namespace quant {
namespace detail {

#if SF_QUANT_VNNI

bool avx512_vnni_compiled() { return true; }

namespace {

inline __mmask16 lane_mask(uint32_t lanes) { return lanes >= 16 ? 0xFFFF : static_cast<__mmask16>((1u << lanes) - 1u); }

// requantize() on 16 lanes: 64-bit products (even and odd halves), the rounding shift with
// ties away from zero, then zero point and clamp.
struct RequantLanes {
  __m512i mult, left, right, zp, lo, hi;
  bool any_left;
};

inline RequantLanes load_requant(const PerChannel& q, uint32_t c0, __mmask16 m, const S8Params& p) {
  RequantLanes r;
  r.mult = _mm512_maskz_loadu_epi32(m, q.multiplier + c0);
  const __m512i shift = _mm512_maskz_loadu_epi32(m, q.shift + c0);
  const __m512i zero = _mm512_setzero_si512();
  r.left = _mm512_max_epi32(shift, zero);
  r.right = _mm512_max_epi32(_mm512_sub_epi32(zero, shift), zero);
  r.any_left = _mm512_mask_cmpgt_epi32_mask(m, r.left, zero) != 0;
  r.zp = _mm512_set1_epi32(p.output_zero_point);
  r.lo = _mm512_set1_epi32(p.act_min);
  r.hi = _mm512_set1_epi32(p.act_max);
  return r;
}

// High half of x * m * 2 with rounding (x fits int32, m >= 0) for 8 lanes held as int64.
inline __m512i doubling_high_q(__m512i x64, __m512i m64) {
  const __m512i prod = _mm512_add_epi64(_mm512_mul_epi32(x64, m64), _mm512_set1_epi64(1LL << 30));
  return _mm512_srai_epi64(prod, 31);
}

inline __m512i requant16(__m512i acc, const RequantLanes& r) {
  __m512i lo = _mm512_cvtepi32_epi64(_mm512_castsi512_si256(acc));
  __m512i hi = _mm512_cvtepi32_epi64(_mm512_extracti64x4_epi64(acc, 1));
  const __m512i mlo = _mm512_cvtepu32_epi64(_mm512_castsi512_si256(r.mult));
  const __m512i mhi = _mm512_cvtepu32_epi64(_mm512_extracti64x4_epi64(r.mult, 1));
  if (r.any_left) {  // saturating left shift (requant.h)
    const __m512i llo = _mm512_cvtepu32_epi64(_mm512_castsi512_si256(r.left));
    const __m512i lhi = _mm512_cvtepu32_epi64(_mm512_extracti64x4_epi64(r.left, 1));
    const __m512i smax = _mm512_set1_epi64(INT32_MAX), smin = _mm512_set1_epi64(INT32_MIN);
    lo = _mm512_min_epi64(_mm512_max_epi64(_mm512_sllv_epi64(lo, llo), smin), smax);
    hi = _mm512_min_epi64(_mm512_max_epi64(_mm512_sllv_epi64(hi, lhi), smin), smax);
  }
  const __m256i hlo = _mm512_cvtepi64_epi32(doubling_high_q(lo, mlo));
  const __m256i hhi = _mm512_cvtepi64_epi32(doubling_high_q(hi, mhi));
  const __m512i high = _mm512_inserti64x4(_mm512_castsi256_si512(hlo), hhi, 1);
  // Rounding right shift, ties away from zero.
  const __m512i one = _mm512_set1_epi32(1);
  const __m512i mask = _mm512_sub_epi32(_mm512_sllv_epi32(one, r.right), one);
  const __m512i remainder = _mm512_and_si512(high, mask);
  __m512i result = _mm512_srav_epi32(high, r.right);
  // threshold = mask >> 1, plus one when the result is negative (srai 31 gives -1: subtract it).
  const __m512i threshold = _mm512_sub_epi32(_mm512_srli_epi32(mask, 1), _mm512_srai_epi32(result, 31));
  const __mmask16 up = _mm512_cmpgt_epi32_mask(remainder, threshold);
  result = _mm512_mask_add_epi32(result, up, result, one);
  result = _mm512_add_epi32(result, r.zp);
  return _mm512_min_epi32(_mm512_max_epi32(result, r.lo), r.hi);
}

inline void store_s8(int8_t* out, __mmask16 m, __m512i v) { _mm_mask_storeu_epi8(out, m, _mm512_cvtepi32_epi8(v)); }

// bias[c] - (zp + 128) * sum_k w[c][k] for channels [0, oc): the VNNI correction.
void corrected_bias(const int8_t* weights, const int32_t* bias, uint32_t oc, uint32_t kp, int32_t zp, int32_t* out) {
  const uint32_t factor = static_cast<uint32_t>(zp + 128);
  if (factor == 0) {
    std::memcpy(out, bias, static_cast<size_t>(oc) * sizeof(int32_t));
    return;
  }
  const __m512i ones = _mm512_set1_epi8(1);
  for (uint32_t c0 = 0; c0 < oc; c0 += 16) {
    const __mmask16 m = lane_mask(oc - c0);
    __m512i sum = _mm512_setzero_si512();
    for (uint32_t g = 0; g < kp; g += 4)
      sum = _mm512_dpbusd_epi32(sum, ones, _mm512_maskz_loadu_epi32(m, weights + (static_cast<size_t>(g) * oc + 4 * c0)));
    const __m512i b = _mm512_maskz_loadu_epi32(m, bias + c0);
    const __m512i corr = _mm512_mullo_epi32(sum, _mm512_set1_epi32(static_cast<int32_t>(factor)));
    _mm512_mask_storeu_epi32(out + c0, m, _mm512_sub_epi32(b, corr));
  }
}

// P pixels x up to 4 vectors of 16 channels, starting at channel c0.
template <int P>
void conv_block(const uint8_t* cols, uint32_t kp, const int8_t* weights, uint32_t oc, uint32_t c0,
                const int32_t* bias, const PerChannel& q, const S8Params& p, int8_t* const* out) {
  const uint32_t lanes = oc - c0 < 64 ? oc - c0 : 64;
  const int nv = static_cast<int>((lanes + 15) / 16);
  __mmask16 m[4];
  __m512i acc[P][4];
  for (int v = 0; v < 4; ++v) {
    const uint32_t done = 16u * static_cast<uint32_t>(v);
    m[v] = v < nv ? lane_mask(lanes - done) : 0;
    const __m512i b = _mm512_maskz_loadu_epi32(m[v], bias + c0 + done);
    for (int i = 0; i < P; ++i) acc[i][v] = b;
  }
  const int8_t* w = weights + 4 * static_cast<size_t>(c0);
  const size_t w_stride = static_cast<size_t>(oc) * 4;
  for (uint32_t g = 0; g < kp; g += 4, w += w_stride) {
    __m512i x[P];
    for (int i = 0; i < P; ++i) {
      int32_t v;
      std::memcpy(&v, cols + static_cast<size_t>(i) * kp + g, 4);
      x[i] = _mm512_set1_epi32(v);
    }
    for (int v = 0; v < 4; ++v) {
      if (v >= nv) break;
      const __m512i wv = _mm512_maskz_loadu_epi32(m[v], w + 64 * v);
      for (int i = 0; i < P; ++i) acc[i][v] = _mm512_dpbusd_epi32(acc[i][v], x[i], wv);
    }
  }
  for (int v = 0; v < nv; ++v) {
    const uint32_t c = c0 + 16u * static_cast<uint32_t>(v);
    const RequantLanes r = load_requant(q, c, m[v], p);
    for (int i = 0; i < P; ++i) store_s8(out[i] + c, m[v], requant16(acc[i][v], r));
  }
}

// uint8 im2col column (x + 128; padding = zp + 128) of pixel (oy, ox).
void build_column_u8(const ConvS8Dims& d, const int8_t* input, uint32_t oy, uint32_t ox, uint8_t pad_value,
                     uint8_t* col) {
  const uint32_t ic = d.in_c;
  const int32_t iy0 = static_cast<int32_t>(oy * d.stride) - static_cast<int32_t>(d.pad);
  const int32_t ix0 = static_cast<int32_t>(ox * d.stride) - static_cast<int32_t>(d.pad);
  uint8_t* c = col;
  for (uint32_t kh = 0; kh < d.kernel; ++kh) {
    const int32_t iy = iy0 + static_cast<int32_t>(kh);
    const bool row_in = iy >= 0 && iy < static_cast<int32_t>(d.in_h);
    const int8_t* row = input + static_cast<size_t>(row_in ? iy : 0) * d.in_w * ic;
    const bool whole = row_in && ix0 >= 0 && ix0 + static_cast<int32_t>(d.kernel) <= static_cast<int32_t>(d.in_w);
    if (whole) {  // one contiguous kh row of kernel * ic bytes
      const uint32_t n = d.kernel * ic;
      const int8_t* src = row + static_cast<size_t>(ix0) * ic;
      uint32_t i = 0;
      for (; i + 64 <= n; i += 64)
        _mm512_storeu_si512(c + i, _mm512_xor_si512(_mm512_loadu_si512(src + i), _mm512_set1_epi8(-128)));
      const __mmask64 tail = n - i >= 64 ? ~0ULL : ((1ULL << (n - i)) - 1ULL);
      _mm512_mask_storeu_epi8(c + i, tail, _mm512_xor_si512(_mm512_maskz_loadu_epi8(tail, src + i), _mm512_set1_epi8(-128)));
      c += n;
      continue;
    }
    for (uint32_t kw = 0; kw < d.kernel; ++kw) {
      const int32_t ix = ix0 + static_cast<int32_t>(kw);
      if (!row_in || ix < 0 || ix >= static_cast<int32_t>(d.in_w)) {
        std::memset(c, pad_value, ic);
      } else {
        const int8_t* src = row + static_cast<size_t>(ix) * ic;
        for (uint32_t ci = 0; ci < ic; ++ci) c[ci] = static_cast<uint8_t>(src[ci] ^ 0x80);
      }
      c += ic;
    }
  }
  for (uint32_t k = d.k(); k < d.k_padded(); ++k) col[k] = 0;
}

}  // namespace

void conv2d_s8_avx512(const ConvS8Dims& d, const S8Params& p, const PerChannel& q, const int8_t* input,
                      const int8_t* weights, const int32_t* bias, int8_t* output, void* scratch, RowOrder order) {
  const uint32_t oh = d.out_h(), ow = d.out_w(), oc = d.out_c, kp = d.k_padded();
  uint8_t* cols = static_cast<uint8_t*>(scratch);
  int32_t* bias2 = reinterpret_cast<int32_t*>(cols + static_cast<size_t>(kConvVnniColumns) * kp);
  corrected_bias(weights, bias, oc, kp, p.input_zero_point, bias2);
  const uint8_t pad_value = static_cast<uint8_t>(p.input_zero_point + 128);
  for (uint32_t i = 0; i < oh; ++i) {
    const uint32_t oy = row_at(order, oh, i);
    int8_t* out_row = output + static_cast<size_t>(oy) * ow * oc;
    for (uint32_t ox = 0; ox < ow; ox += kConvVnniColumns) {
      const uint32_t n = ow - ox < kConvVnniColumns ? ow - ox : kConvVnniColumns;
      int8_t* out[kConvVnniColumns];
      for (uint32_t j = 0; j < n; ++j) {
        build_column_u8(d, input, oy, ox + j, pad_value, cols + static_cast<size_t>(j) * kp);
        out[j] = out_row + static_cast<size_t>(ox + j) * oc;
      }
      for (uint32_t c0 = 0; c0 < oc; c0 += 64) {
        uint32_t j = 0;
        for (; j + 4 <= n; j += 4) conv_block<4>(cols + static_cast<size_t>(j) * kp, kp, weights, oc, c0, bias2, q, p, out + j);
        for (; j < n; ++j) conv_block<1>(cols + static_cast<size_t>(j) * kp, kp, weights, oc, c0, bias2, q, p, out + j);
      }
    }
  }
}

void fully_connected_s8_avx512(const FcS8Dims& d, const S8Params& p, const PerChannel& q, const int8_t* input,
                               const int8_t* weights, const int32_t* bias, int8_t* output, int32_t* acc_out,
                               void* scratch) {
  const uint32_t n_out = d.out, kp = d.in_padded();
  uint8_t* x = static_cast<uint8_t*>(scratch);
  int32_t* bias2 = reinterpret_cast<int32_t*>(x + kp);
  uint32_t i = 0;
  for (; i + 64 <= d.in; i += 64)
    _mm512_storeu_si512(x + i, _mm512_xor_si512(_mm512_loadu_si512(input + i), _mm512_set1_epi8(-128)));
  for (; i < d.in; ++i) x[i] = static_cast<uint8_t>(input[i] ^ 0x80);
  for (; i < kp; ++i) x[i] = 0;  // padded inputs (their weights are 0)
  corrected_bias(weights, bias, n_out, kp, p.input_zero_point, bias2);
  const size_t w_stride = static_cast<size_t>(n_out) * 4;
  // Blocks of 8 x 16 outputs: each input group is broadcast once per block.
  for (uint32_t o0 = 0; o0 < n_out; o0 += 128) {
    const uint32_t lanes = n_out - o0 < 128 ? n_out - o0 : 128;
    const int nv = static_cast<int>((lanes + 15) / 16);
    __mmask16 m[8];
    __m512i acc[8];
    for (int v = 0; v < 8; ++v) {
      m[v] = v < nv ? lane_mask(lanes - 16u * static_cast<uint32_t>(v)) : 0;
      acc[v] = _mm512_maskz_loadu_epi32(m[v], bias2 + o0 + 16 * v);
    }
    const int8_t* w = weights + 4 * static_cast<size_t>(o0);
    if (nv == 8) {
      for (uint32_t g = 0; g < kp; g += 4, w += w_stride) {
        int32_t v4;
        std::memcpy(&v4, x + g, 4);
        const __m512i xv = _mm512_set1_epi32(v4);
        for (int v = 0; v < 8; ++v) acc[v] = _mm512_dpbusd_epi32(acc[v], xv, _mm512_loadu_si512(w + 64 * v));
      }
    } else {
      for (uint32_t g = 0; g < kp; g += 4, w += w_stride) {
        int32_t v4;
        std::memcpy(&v4, x + g, 4);
        const __m512i xv = _mm512_set1_epi32(v4);
        for (int v = 0; v < nv; ++v)
          acc[v] = _mm512_dpbusd_epi32(acc[v], xv, _mm512_maskz_loadu_epi32(m[v], w + 64 * v));
      }
    }
    for (int v = 0; v < nv; ++v) {
      const uint32_t o = o0 + 16u * static_cast<uint32_t>(v);
      if (acc_out) {
        _mm512_mask_storeu_epi32(acc_out + o, m[v], acc[v]);
      } else {
        const RequantLanes r = load_requant(q, o, m[v], p);
        store_s8(output + o, m[v], requant16(acc[v], r));
      }
    }
  }
}

#else  // no VNNI in this build's flags

bool avx512_vnni_compiled() { return false; }

void conv2d_s8_avx512(const ConvS8Dims& d, const S8Params& p, const PerChannel& q, const int8_t* input,
                      const int8_t* weights, const int32_t* bias, int8_t* output, void* scratch, RowOrder order) {
  conv2d_s8_portable(d, p, q, input, weights, bias, output, scratch, order);  // unreachable: the path is unavailable
}

void fully_connected_s8_avx512(const FcS8Dims& d, const S8Params& p, const PerChannel& q, const int8_t* input,
                               const int8_t* weights, const int32_t* bias, int8_t* output, int32_t* acc_out,
                               void* scratch) {
  fully_connected_s8_portable(d, p, q, input, weights, bias, output, acc_out, scratch);
}

#endif

}  // namespace detail
}  // namespace quant
}  // namespace sf
