// The Cortex-M4/M7 DSP-extension path of the int8 kernels (compiled only when the compiler
// defines __ARM_FEATURE_DSP, e.g. -mcpu=cortex-m7). The multiply-accumulates are SMLAD: two
// signed 16 x 16-bit products added to a 32-bit accumulator in one instruction.
//
// Operands reach SMLAD as pairs of int16 lanes. SXTB16 sign-extends bytes 0 and 2 of a word,
// SXTB16 ROR 8 bytes 1 and 3, so a word of four int8 weights (w0 w1 w2 w3) becomes the pairs
// (w0, w2) and (w1, w3). The activations are widened once into the same lane order:
// SXTAB16(-zp, x) = (x0 - zp, x2 - zp), SXTAB16(-zp, x ROR 8) = (x1 - zp, x3 - zp), so neither
// side needs the halfword re-packing (PKHBT) that a natural-order column would cost.
//  - conv2d_s8: a partial im2col of two output pixels at a time (kConvDspColumns int16 columns),
//    then a 2 x 2 block (two output channels of two pixels): per group of four inputs one LDRD
//    brings the weights of both channels (k4-interleaved layout), four SXTB16 widen them and
//    eight SMLAD use each widened pair twice.
//  - fully_connected_s8: the input is widened once into int16 scratch; blocks of four outputs
//    (two LDRDs of adjacent weights per input group), eight SXTB16 and eight SMLAD per group.
// The accumulators are exact, then requantize() (requant.h) rounds as on every other path.
#include "kernels_impl.h"

#if defined(__ARM_FEATURE_DSP)

#include <arm_acle.h>

#include <cstring>

extern "C" {
// kernels_arm_dsp_loops.S
void sf_dsp_fc_mac4(const int8_t* w, const uint32_t* x, uint32_t groups, uint32_t w_stride, int32_t acc[4]);
void sf_dsp_conv_mac2x2_s32(const int8_t* w, const uint32_t* cols, uint32_t groups, int32_t acc[4]);
void sf_dsp_conv_mac2x2_s64(const int8_t* w, const uint32_t* cols, uint32_t groups, int32_t acc[4]);
void sf_dsp_conv_mac2x2_s128(const int8_t* w, const uint32_t* cols, uint32_t groups, int32_t acc[4]);
void sf_dsp_conv_mac2x2_s256(const int8_t* w, const uint32_t* cols, uint32_t groups, int32_t acc[4]);
void sf_dsp_conv_mac2x2(const int8_t* w, const uint32_t* cols, uint32_t groups, int32_t acc[4], uint32_t w_stride);
}

namespace sf {
namespace quant {
namespace detail {

namespace {

inline uint32_t sxtb16(uint32_t v) { return __sxtb16(v); }
inline uint32_t sxtb16_ror8(uint32_t v) {
  uint32_t r;
  __asm__("sxtb16 %0, %1, ror #8" : "=r"(r) : "r"(v));
  return r;
}
inline uint32_t sxtab16_ror8(uint32_t acc, uint32_t v) {
  uint32_t r;
  __asm__("sxtab16 %0, %1, %2, ror #8" : "=r"(r) : "r"(acc), "r"(v));
  return r;
}
inline int32_t smlad(uint32_t a, uint32_t b, int32_t acc) { return __smlad(a, b, acc); }

inline uint32_t load_u32(const void* p) {
  uint32_t v;
  std::memcpy(&v, p, 4);  // unaligned loads are fine on the M4/M7 (LDR)
  return v;
}

// The two int16 lane words of four int8 values minus the zero point (packed in `offset`).
inline void widen4(uint32_t x, uint32_t offset, uint32_t* out) {
  out[0] = __sxtab16(offset, x);
  out[1] = sxtab16_ror8(offset, x);
}

// One im2col column of output pixel (oy, ox) in SMLAD lane order: for every group of four
// inputs, the words (x0, x2) and (x1, x3), input zero point subtracted; padding is 0. Group g
// goes to col[4 g], col[4 g + 1]: the two columns of a pair interleave (the other at col + 2).
// `gather` (k_padded bytes) stages inputs whose channel count splits groups across taps.
void build_column(const ConvS8Dims& d, const int8_t* input, uint32_t oy, uint32_t ox, uint32_t offset,
                  int8_t zp, uint32_t* col, int8_t* gather) {
  const uint32_t ic = d.in_c, k = d.k(), kp = d.k_padded();
  const int32_t iy0 = static_cast<int32_t>(oy * d.stride) - static_cast<int32_t>(d.pad);
  const int32_t ix0 = static_cast<int32_t>(ox * d.stride) - static_cast<int32_t>(d.pad);
  if ((ic & 3u) == 0) {
    // Every tap is a whole number of groups: widen straight from the input.
    uint32_t* c = col;
    for (uint32_t kh = 0; kh < d.kernel; ++kh) {
      const int32_t iy = iy0 + static_cast<int32_t>(kh);
      const bool row_in = iy >= 0 && iy < static_cast<int32_t>(d.in_h);
      for (uint32_t kw = 0; kw < d.kernel; ++kw) {
        const int32_t ix = ix0 + static_cast<int32_t>(kw);
        if (!row_in || ix < 0 || ix >= static_cast<int32_t>(d.in_w)) {
          for (uint32_t ci = 0; ci < ic; ci += 4, c += 4) c[0] = c[1] = 0;
        } else {
          const int8_t* src = input + (static_cast<size_t>(iy) * d.in_w + static_cast<uint32_t>(ix)) * ic;
          for (uint32_t ci = 0; ci < ic; ci += 4, c += 4) widen4(load_u32(src + ci), offset, c);
        }
      }
    }
    return;
  }
  // Channel counts that split groups across taps (the RGB input: 3): gather the int8 values
  // in (kh, kw, ci) order first (a whole kh row is one copy inside the image), then widen.
  int8_t* g = gather;
  for (uint32_t kh = 0; kh < d.kernel; ++kh) {
    const int32_t iy = iy0 + static_cast<int32_t>(kh);
    const bool row_in = iy >= 0 && iy < static_cast<int32_t>(d.in_h);
    const int8_t* row = input + static_cast<size_t>(row_in ? iy : 0) * d.in_w * ic;
    if (row_in && ix0 >= 0 && ix0 + static_cast<int32_t>(d.kernel) <= static_cast<int32_t>(d.in_w)) {
      const int8_t* src = row + static_cast<size_t>(ix0) * ic;
      const uint32_t n = d.kernel * ic;
      if (n == 9) {  // 3x3 over RGB: two unaligned words and a byte instead of a memcpy call
        const uint32_t w0 = load_u32(src), w1 = load_u32(src + 4);
        std::memcpy(g, &w0, 4);
        std::memcpy(g + 4, &w1, 4);
        g[8] = src[8];
      } else {
        std::memcpy(g, src, n);  // one kh row
      }
      g += n;
      continue;
    }
    for (uint32_t kw = 0; kw < d.kernel; ++kw) {
      const int32_t ix = ix0 + static_cast<int32_t>(kw);
      if (!row_in || ix < 0 || ix >= static_cast<int32_t>(d.in_w)) {
        for (uint32_t ci = 0; ci < ic; ++ci) g[ci] = zp;
      } else {
        const int8_t* src = row + static_cast<size_t>(ix) * ic;
        for (uint32_t ci = 0; ci < ic; ++ci) g[ci] = src[ci];
      }
      g += ic;
    }
  }
  for (uint32_t i = k; i < kp; ++i) gather[i] = zp;  // padded inputs (their weights are 0)
  for (uint32_t i = 0; i < kp; i += 4) widen4(load_u32(gather + i), offset, col + i);
}

// Requantisation specialised for the common layer: every shift in [-24, -1] (a right shift of
// 1 to 24 bits after the high multiply), where the rounding right shift with ties away from zero is
// (high + 2^(e-1) - [high < 0]) >> e without overflow, because kernels.h bounds |acc| below
// 2^31 - 2^23 (kMaxAccTerms, kMaxBiasMagnitude). The result equals requantize() exactly; layers
// with larger or left shifts use requantize() itself.
struct Requant {
  bool fast = false;   // every channel has a shift in [-24, -1]
  bool relu = false;   // output zero point -128, clamp [-128, 127]: USAT #8 then - 128
};

inline Requant plan_requant(const PerChannel& q, uint32_t n, const S8Params& p) {
  Requant r;
  r.fast = true;
  for (uint32_t c = 0; c < n; ++c) r.fast = r.fast && q.shift[c] <= -1 && q.shift[c] >= -24;
  r.relu = p.output_zero_point == -128 && p.act_min == -128 && p.act_max == 127;
  return r;
}

inline int32_t requantize_fast(int32_t acc, int32_t multiplier, int32_t shift) {
  const int64_t prod = static_cast<int64_t>(acc) * multiplier + (static_cast<int64_t>(1) << 30);
  const int32_t high = static_cast<int32_t>(static_cast<uint64_t>(prod) >> 31);  // SMLAL, then the high word << 1
  const uint32_t e = static_cast<uint32_t>(-shift);
  const int32_t half = static_cast<int32_t>((1u << e) >> 1);
  return (high + half - static_cast<int32_t>(static_cast<uint32_t>(high) >> 31)) >> e;
}

inline int8_t requantize_dsp(int32_t acc, int32_t multiplier, int32_t shift, const S8Params& p, const Requant& r) {
  if (!r.fast) return requantize_output(acc, multiplier, shift, p);
  const int32_t v = requantize_fast(acc, multiplier, shift);
  if (r.relu) return static_cast<int8_t>(static_cast<int32_t>(__usat(v, 8)) - 128);
  return static_cast<int8_t>(clamp_i32(v + p.output_zero_point, p.act_min, p.act_max));
}

inline uint32_t pack_offset(int32_t zp) {
  const uint32_t o = static_cast<uint16_t>(static_cast<int16_t>(-zp));
  return o | (o << 16);
}

// Two output channels (o, o + 1) of two pixels (interleaved columns): the assembly loops.
inline void mac_2x2(const int8_t* w, uint32_t w_stride, const uint32_t* cols, uint32_t groups, int32_t acc[4]) {
  switch (w_stride) {
    case 32: sf_dsp_conv_mac2x2_s32(w, cols, groups, acc); return;
    case 64: sf_dsp_conv_mac2x2_s64(w, cols, groups, acc); return;
    case 128: sf_dsp_conv_mac2x2_s128(w, cols, groups, acc); return;
    case 256: sf_dsp_conv_mac2x2_s256(w, cols, groups, acc); return;
    default: sf_dsp_conv_mac2x2(w, cols, groups, acc, w_stride); return;
  }
}

// One output channel of the pixels in an interleaved column pair (pixel 1 only if a1).
inline void mac_1xn(const int8_t* w, uint32_t w_stride, const uint32_t* cols, uint32_t col_step, uint32_t groups,
                    int32_t* a0, int32_t* a1) {
  int32_t s0 = *a0, s1 = a1 ? *a1 : 0;
  for (uint32_t g = 0; g < groups; ++g, w += w_stride, cols += col_step) {
    const uint32_t wa = load_u32(w);
    const uint32_t lo = sxtb16(wa), hi = sxtb16_ror8(wa);
    s0 = smlad(lo, cols[0], s0);
    s0 = smlad(hi, cols[1], s0);
    if (a1) {
      s1 = smlad(lo, cols[2], s1);
      s1 = smlad(hi, cols[3], s1);
    }
  }
  *a0 = s0;
  if (a1) *a1 = s1;
}

}  // namespace

void conv2d_s8_arm_dsp(const ConvS8Dims& d, const S8Params& p, const PerChannel& q, const int8_t* input,
                       const int8_t* weights, const int32_t* bias, int8_t* output, void* scratch, RowOrder order) {
  const uint32_t oh = d.out_h(), ow = d.out_w(), oc = d.out_c, kp = d.k_padded(), groups = kp / 4;
  const uint32_t w_stride = oc * 4;
  uint32_t* cols = static_cast<uint32_t*>(scratch);  // two interleaved columns: 4 words per group
  int8_t* gather = reinterpret_cast<int8_t*>(cols + static_cast<size_t>(kp));
  const uint32_t offset = pack_offset(p.input_zero_point);
  const int8_t zp = static_cast<int8_t>(p.input_zero_point);
  const Requant rq = plan_requant(q, oc, p);
  for (uint32_t i = 0; i < oh; ++i) {
    const uint32_t oy = row_at(order, oh, i);
    int8_t* out_row = output + static_cast<size_t>(oy) * ow * oc;
    for (uint32_t ox = 0; ox < ow; ox += 2) {
      const bool two = ox + 1 < ow;
      build_column(d, input, oy, ox, offset, zp, cols, gather);
      if (two) build_column(d, input, oy, ox + 1, offset, zp, cols + 2, gather);
      int8_t* out0 = out_row + static_cast<size_t>(ox) * oc;
      int8_t* out1 = out0 + oc;
      uint32_t o = 0;
      if (two) {
        for (; o + 1 < oc; o += 2) {
          int32_t acc[4] = {bias[o], bias[o], bias[o + 1], bias[o + 1]};
          mac_2x2(weights + 4 * o, w_stride, cols, groups, acc);
          const int32_t m0 = q.multiplier[o], s0 = q.shift[o], m1 = q.multiplier[o + 1], s1 = q.shift[o + 1];
          out0[o] = requantize_dsp(acc[0], m0, s0, p, rq);
          out1[o] = requantize_dsp(acc[1], m0, s0, p, rq);
          out0[o + 1] = requantize_dsp(acc[2], m1, s1, p, rq);
          out1[o + 1] = requantize_dsp(acc[3], m1, s1, p, rq);
        }
      }
      for (; o < oc; ++o) {
        int32_t a0 = bias[o], a1 = bias[o];
        mac_1xn(weights + 4 * o, w_stride, cols, 4, groups, &a0, two ? &a1 : nullptr);
        out0[o] = requantize_dsp(a0, q.multiplier[o], q.shift[o], p, rq);
        if (two) out1[o] = requantize_dsp(a1, q.multiplier[o], q.shift[o], p, rq);
      }
    }
  }
}

void fully_connected_s8_arm_dsp(const FcS8Dims& d, const S8Params& p, const PerChannel& q, const int8_t* input,
                                const int8_t* weights, const int32_t* bias, int8_t* output, int32_t* acc_out,
                                void* scratch) {
  const uint32_t n_out = d.out, kp = d.in_padded(), groups = kp / 4, w_stride = n_out * 4;
  uint32_t* x = static_cast<uint32_t*>(scratch);
  const uint32_t offset = pack_offset(p.input_zero_point);
  const Requant rq = acc_out ? Requant{} : plan_requant(q, n_out, p);
  const uint32_t whole = d.in / 4;
  for (uint32_t g = 0; g < whole; ++g) widen4(load_u32(input + 4 * g), offset, x + 2 * g);
  if (whole < groups) {  // the last, partial group: missing inputs are 0 (their weights are 0 too)
    int8_t tail[4];
    for (uint32_t j = 0; j < 4; ++j) tail[j] = 4 * whole + j < d.in ? input[4 * whole + j] : static_cast<int8_t>(p.input_zero_point);
    widen4(load_u32(tail), offset, x + 2 * whole);
  }
  uint32_t o = 0;
  for (; o + 3 < n_out; o += 4) {
    int32_t a[4] = {bias[o], bias[o + 1], bias[o + 2], bias[o + 3]};
    sf_dsp_fc_mac4(weights + 4 * o, x, groups, w_stride, a);
    for (uint32_t j = 0; j < 4; ++j) {
      if (acc_out)
        acc_out[o + j] = a[j];
      else
        output[o + j] = requantize_dsp(a[j], q.multiplier[o + j], q.shift[o + j], p, rq);
    }
  }
  for (; o < n_out; ++o) {
    int32_t a = bias[o];
    mac_1xn(weights + 4 * o, w_stride, x, 2, groups, &a, nullptr);
    if (acc_out)
      acc_out[o] = a;
    else
      output[o] = requantize_dsp(a, q.multiplier[o], q.shift[o], p, rq);
  }
}

}  // namespace detail
}  // namespace quant
}  // namespace sf

#endif  // __ARM_FEATURE_DSP
