// The host fast path of the int8 kernels for hosts with AVX2 and no AVX-512 VNNI (VPMADDWD:
// pairs of 16-bit products summed into each int32 lane). Compiled for SLOWFEAT_NN_ARCH like the
// float kernels; without AVX2 in those flags this file only reports that the path is absent.
//
// Activations enter as int16 x - zp (in [-255, 255]) and weights are sign-extended to int16, so
// every product and every pair sum is exact (|x - zp| * |w| * 2 <= 64770) and the int32
// accumulator is the portable path's, bit for bit (no saturating VPMADDUBSW, no correction
// term). Lanes run over output channels: the k4-interleaved weights put 8 channels x 4 inputs
// in 32 bytes, widened to two vectors of 4 channels x 4 inputs; one 64-bit broadcast of four
// input values feeds both. Each channel ends with two partial sums (inputs 0+1 and 2+3 of every
// group), added pairwise at the end. conv2d_s8 takes kConvAvx2Columns pixels at a time (a partial
// im2col in int16) per 8 channels; channel counts that are not a multiple of 8 finish their last
// channels with the portable arithmetic on the same columns. Requantisation is vectorised with
// 64-bit products and gives requantize()'s results bit for bit (channels with a left shift,
// rare, go through requantize() itself).
#include "kernels_impl.h"

#if defined(__AVX2__)
#define SF_QUANT_AVX2 1
#include <immintrin.h>
#endif

#include <cstring>

namespace sf {
namespace quant {
namespace detail {

#if SF_QUANT_AVX2

bool avx2_compiled() { return true; }

namespace {

// Two accumulators of 4 channels x 2 partial sums -> the 8 channels' sums, in channel order.
inline __m256i reduce_pairs(__m256i lo4, __m256i hi4) {
  // hadd within 128-bit halves: [c0 c1 c4 c5 | c2 c3 c6 c7]; 64-bit elements 0, 2, 1, 3.
  return _mm256_permute4x64_epi64(_mm256_hadd_epi32(lo4, hi4), 0xD8);
}

// Eight int32 -> int8 (the values are already clamped to the int8 range).
inline void store8_s8(int8_t* out, __m256i v) {
  const __m128i w16 = _mm_packs_epi32(_mm256_castsi256_si128(v), _mm256_extracti128_si256(v, 1));
  _mm_storel_epi64(reinterpret_cast<__m128i*>(out), _mm_packs_epi16(w16, w16));
}

// requantize_output() on the 8 channels starting at c: doubling high multiply (64-bit
// products of the even and odd lanes), the rounding right shift with ties away from zero, zero
// point and clamp. The high half is bits 31..62 of the product, which a logical 64-bit shift
// gives as exactly as an arithmetic one (the result fits int32).
inline void requant8_store(__m256i acc, const PerChannel& q, uint32_t c, const S8Params& p, int8_t* out) {
  const __m256i shift = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(q.shift + c));
  const __m256i zero = _mm256_setzero_si256();
  if (_mm256_movemask_epi8(_mm256_cmpgt_epi32(shift, zero)) != 0) {  // a saturating left shift
    alignas(32) int32_t a[8];
    _mm256_store_si256(reinterpret_cast<__m256i*>(a), acc);
    for (int i = 0; i < 8; ++i) out[i] = requantize_output(a[i], q.multiplier[c + i], q.shift[c + i], p);
    return;
  }
  const __m256i mult = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(q.multiplier + c));
  const __m256i round = _mm256_set1_epi64x(1LL << 30);
  const __m256i even = _mm256_srli_epi64(_mm256_add_epi64(_mm256_mul_epi32(acc, mult), round), 31);
  const __m256i odd = _mm256_srli_epi64(
      _mm256_add_epi64(_mm256_mul_epi32(_mm256_srli_epi64(acc, 32), _mm256_srli_epi64(mult, 32)), round), 31);
  const __m256i high = _mm256_blend_epi32(even, _mm256_slli_epi64(odd, 32), 0xAA);
  const __m256i right = _mm256_sub_epi32(zero, shift);
  const __m256i one = _mm256_set1_epi32(1);
  const __m256i mask = _mm256_sub_epi32(_mm256_sllv_epi32(one, right), one);
  const __m256i remainder = _mm256_and_si256(high, mask);
  __m256i result = _mm256_srav_epi32(high, right);
  // threshold = mask >> 1, plus one when the result is negative (srai 31 gives -1: subtract it).
  const __m256i threshold = _mm256_sub_epi32(_mm256_srli_epi32(mask, 1), _mm256_srai_epi32(result, 31));
  result = _mm256_sub_epi32(result, _mm256_cmpgt_epi32(remainder, threshold));  // true = -1
  result = _mm256_add_epi32(result, _mm256_set1_epi32(p.output_zero_point));
  result = _mm256_min_epi32(_mm256_max_epi32(result, _mm256_set1_epi32(p.act_min)), _mm256_set1_epi32(p.act_max));
  store8_s8(out, result);
}

// The 32 weight bytes of 8 channels x 4 inputs, widened: channels 0-3 and 4-7.
inline void load_weights8(const int8_t* w, __m256i* lo, __m256i* hi) {
  *lo = _mm256_cvtepi8_epi16(_mm_loadu_si128(reinterpret_cast<const __m128i*>(w)));
  *hi = _mm256_cvtepi8_epi16(_mm_loadu_si128(reinterpret_cast<const __m128i*>(w + 16)));
}

inline __m256i broadcast4(const int16_t* x) {
  int64_t v;
  std::memcpy(&v, x, 8);
  return _mm256_set1_epi64x(v);
}

// P pixels (int16 columns of kp values, one after another) x the 8 channels starting at c0.
template <int P>
void conv_block8(const int16_t* cols, uint32_t kp, const int8_t* weights, uint32_t oc, uint32_t c0,
                 const int32_t* bias, const PerChannel& q, const S8Params& p, int8_t* const* out) {
  __m256i lo[P], hi[P];
  for (int i = 0; i < P; ++i) lo[i] = hi[i] = _mm256_setzero_si256();
  const int8_t* w = weights + 4 * static_cast<size_t>(c0);
  const size_t w_stride = static_cast<size_t>(oc) * 4;
  for (uint32_t g = 0; g < kp; g += 4, w += w_stride) {
    __m256i wl, wh;
    load_weights8(w, &wl, &wh);
    for (int i = 0; i < P; ++i) {
      const __m256i x = broadcast4(cols + static_cast<size_t>(i) * kp + g);
      lo[i] = _mm256_add_epi32(lo[i], _mm256_madd_epi16(wl, x));
      hi[i] = _mm256_add_epi32(hi[i], _mm256_madd_epi16(wh, x));
    }
  }
  const __m256i b = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(bias + c0));
  for (int i = 0; i < P; ++i) requant8_store(_mm256_add_epi32(b, reduce_pairs(lo[i], hi[i])), q, c0, p, out[i] + c0);
}

// The channels [c0, oc) that do not fill a vector: the portable arithmetic on the same column.
void conv_tail(const int16_t* col, uint32_t kp, const int8_t* weights, uint32_t oc, uint32_t c0, const int32_t* bias,
               const PerChannel& q, const S8Params& p, int8_t* out) {
  for (uint32_t o = c0; o < oc; ++o) {
    int32_t acc = bias[o];
    const int8_t* w = weights + 4 * static_cast<size_t>(o);
    for (uint32_t g = 0; g < kp; g += 4, w += static_cast<size_t>(oc) * 4)
      acc += col[g] * w[0] + col[g + 1] * w[1] + col[g + 2] * w[2] + col[g + 3] * w[3];
    out[o] = requantize_output(acc, q.multiplier[o], q.shift[o], p);
  }
}

// int16 im2col column (x - zp; padding = real 0 = 0) of pixel (oy, ox), padded to kp with 0.
void build_column_s16(const ConvS8Dims& d, const int8_t* input, uint32_t oy, uint32_t ox, int32_t zp, int16_t* col) {
  const uint32_t ic = d.in_c;
  const int32_t iy0 = static_cast<int32_t>(oy * d.stride) - static_cast<int32_t>(d.pad);
  const int32_t ix0 = static_cast<int32_t>(ox * d.stride) - static_cast<int32_t>(d.pad);
  const __m256i zpv = _mm256_set1_epi16(static_cast<int16_t>(zp));
  int16_t* c = col;
  for (uint32_t kh = 0; kh < d.kernel; ++kh) {
    const int32_t iy = iy0 + static_cast<int32_t>(kh);
    const bool row_in = iy >= 0 && iy < static_cast<int32_t>(d.in_h);
    const int8_t* row = input + static_cast<size_t>(row_in ? iy : 0) * d.in_w * ic;
    const bool whole = row_in && ix0 >= 0 && ix0 + static_cast<int32_t>(d.kernel) <= static_cast<int32_t>(d.in_w);
    if (whole) {  // one contiguous kh row of kernel * ic bytes
      const uint32_t n = d.kernel * ic;
      const int8_t* src = row + static_cast<size_t>(ix0) * ic;
      uint32_t i = 0;
      for (; i + 16 <= n; i += 16)
        _mm256_storeu_si256(reinterpret_cast<__m256i*>(c + i),
                            _mm256_sub_epi16(_mm256_cvtepi8_epi16(_mm_loadu_si128(reinterpret_cast<const __m128i*>(src + i))), zpv));
      for (; i < n; ++i) c[i] = static_cast<int16_t>(src[i] - zp);
      c += n;
      continue;
    }
    for (uint32_t kw = 0; kw < d.kernel; ++kw) {
      const int32_t ix = ix0 + static_cast<int32_t>(kw);
      if (!row_in || ix < 0 || ix >= static_cast<int32_t>(d.in_w)) {
        for (uint32_t ci = 0; ci < ic; ++ci) c[ci] = 0;
      } else {
        const int8_t* src = row + static_cast<size_t>(ix) * ic;
        for (uint32_t ci = 0; ci < ic; ++ci) c[ci] = static_cast<int16_t>(src[ci] - zp);
      }
      c += ic;
    }
  }
  for (uint32_t k = d.k(); k < d.k_padded(); ++k) col[k] = 0;
}

}  // namespace

void conv2d_s8_avx2(const ConvS8Dims& d, const S8Params& p, const PerChannel& q, const int8_t* input,
                    const int8_t* weights, const int32_t* bias, int8_t* output, void* scratch, RowOrder order) {
  const uint32_t oh = d.out_h(), ow = d.out_w(), oc = d.out_c, kp = d.k_padded();
  const uint32_t full = oc & ~7u;  // channels in whole vectors
  int16_t* cols = static_cast<int16_t*>(scratch);
  for (uint32_t i = 0; i < oh; ++i) {
    const uint32_t oy = row_at(order, oh, i);
    int8_t* out_row = output + static_cast<size_t>(oy) * ow * oc;
    for (uint32_t ox = 0; ox < ow; ox += kConvAvx2Columns) {
      const uint32_t n = ow - ox < kConvAvx2Columns ? ow - ox : kConvAvx2Columns;
      int8_t* out[kConvAvx2Columns];
      for (uint32_t j = 0; j < n; ++j) {
        build_column_s16(d, input, oy, ox + j, p.input_zero_point, cols + static_cast<size_t>(j) * kp);
        out[j] = out_row + static_cast<size_t>(ox + j) * oc;
      }
      for (uint32_t c0 = 0; c0 < full; c0 += 8) {
        if (n == kConvAvx2Columns) {
          conv_block8<kConvAvx2Columns>(cols, kp, weights, oc, c0, bias, q, p, out);
        } else {
          for (uint32_t j = 0; j < n; ++j) conv_block8<1>(cols + static_cast<size_t>(j) * kp, kp, weights, oc, c0, bias, q, p, out + j);
        }
      }
      if (full < oc)
        for (uint32_t j = 0; j < n; ++j) conv_tail(cols + static_cast<size_t>(j) * kp, kp, weights, oc, full, bias, q, p, out[j]);
    }
  }
}

void fully_connected_s8_avx2(const FcS8Dims& d, const S8Params& p, const PerChannel& q, const int8_t* input,
                             const int8_t* weights, const int32_t* bias, int8_t* output, int32_t* acc_out,
                             void* scratch) {
  const uint32_t n_out = d.out, kp = d.in_padded();
  const int32_t zp = p.input_zero_point;
  int16_t* x = static_cast<int16_t*>(scratch);
  const __m256i zpv = _mm256_set1_epi16(static_cast<int16_t>(zp));
  uint32_t i = 0;
  for (; i + 16 <= d.in; i += 16)
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(x + i),
                        _mm256_sub_epi16(_mm256_cvtepi8_epi16(_mm_loadu_si128(reinterpret_cast<const __m128i*>(input + i))), zpv));
  for (; i < d.in; ++i) x[i] = static_cast<int16_t>(input[i] - zp);
  for (; i < kp; ++i) x[i] = 0;  // padded inputs (their weights are 0)
  const size_t w_stride = static_cast<size_t>(n_out) * 4;
  const uint32_t full = n_out & ~7u;
  // Blocks of 4 x 8 outputs: each input group is broadcast once per block.
  for (uint32_t o0 = 0; o0 < full; o0 += 32) {
    const int nv = static_cast<int>((full - o0 < 32 ? full - o0 : 32) / 8);
    __m256i lo[4], hi[4];
    for (int v = 0; v < 4; ++v) lo[v] = hi[v] = _mm256_setzero_si256();
    const int8_t* w = weights + 4 * static_cast<size_t>(o0);
    for (uint32_t g = 0; g < kp; g += 4, w += w_stride) {
      const __m256i xv = broadcast4(x + g);
      for (int v = 0; v < nv; ++v) {
        __m256i wl, wh;
        load_weights8(w + 32 * v, &wl, &wh);
        lo[v] = _mm256_add_epi32(lo[v], _mm256_madd_epi16(wl, xv));
        hi[v] = _mm256_add_epi32(hi[v], _mm256_madd_epi16(wh, xv));
      }
    }
    for (int v = 0; v < nv; ++v) {
      const uint32_t o = o0 + 8u * static_cast<uint32_t>(v);
      const __m256i acc = _mm256_add_epi32(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(bias + o)),
                                           reduce_pairs(lo[v], hi[v]));
      if (acc_out)
        _mm256_storeu_si256(reinterpret_cast<__m256i*>(acc_out + o), acc);
      else
        requant8_store(acc, q, o, p, output + o);
    }
  }
  for (uint32_t o = full; o < n_out; ++o) {  // the last outputs that do not fill a vector
    int32_t acc = bias[o];
    const int8_t* w = weights + 4 * static_cast<size_t>(o);
    for (uint32_t g = 0; g < kp; g += 4, w += w_stride)
      acc += x[g] * w[0] + x[g + 1] * w[1] + x[g + 2] * w[2] + x[g + 3] * w[3];
    if (acc_out)
      acc_out[o] = acc;
    else
      output[o] = requantize_output(acc, q.multiplier[o], q.shift[o], p);
  }
}

#else  // no AVX2 in this build's flags

bool avx2_compiled() { return false; }

void conv2d_s8_avx2(const ConvS8Dims& d, const S8Params& p, const PerChannel& q, const int8_t* input,
                    const int8_t* weights, const int32_t* bias, int8_t* output, void* scratch, RowOrder order) {
  conv2d_s8_portable(d, p, q, input, weights, bias, output, scratch, order);  // unreachable: the path is unavailable
}

void fully_connected_s8_avx2(const FcS8Dims& d, const S8Params& p, const PerChannel& q, const int8_t* input,
                             const int8_t* weights, const int32_t* bias, int8_t* output, int32_t* acc_out,
                             void* scratch) {
  fully_connected_s8_portable(d, p, q, input, weights, bias, output, acc_out, scratch);
}

#endif

}  // namespace detail
}  // namespace quant
}  // namespace sf
