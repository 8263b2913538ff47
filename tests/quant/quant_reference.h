// Independent references for the int8 tests: requantisation from its definition in 128-bit
// integers, and convolution / fully connected layers with int64 accumulators over natural
// (not interleaved) layouts, written without any of the kernels' tricks.
#pragma once

#include <cstdint>
#include <vector>

#include "slowfeat/core/rng.h"
#include "slowfeat/quant/kernels.h"

namespace sf {
namespace quant {
namespace testref {

__extension__ typedef __int128 i128;  // exact products of int32 x int32 x 2^30

// arm_nn_requantize from its definition: x' = sat32(acc * 2^max(shift, 0));
// high = floor((x' * M + 2^30) / 2^31); result = high / 2^max(-shift, 0) rounded, ties away from 0.
inline int32_t requantize(int32_t acc, int32_t multiplier, int32_t shift) {
  i128 x = acc;
  if (shift > 0) {
    x *= static_cast<i128>(1) << shift;
    if (x > INT32_MAX) x = INT32_MAX;
    if (x < INT32_MIN) x = INT32_MIN;
  }
  const i128 p = x * multiplier + (static_cast<i128>(1) << 30);
  // floor division by 2^31
  i128 high = p / (static_cast<i128>(1) << 31);
  if (p % (static_cast<i128>(1) << 31) != 0 && p < 0) high -= 1;
  if (shift >= 0) return static_cast<int32_t>(high);
  const i128 div = static_cast<i128>(1) << (-shift);
  const i128 mag = high < 0 ? -high : high;
  i128 q = mag / div;
  const i128 r = mag % div;
  if (2 * r >= div) q += 1;  // ties away from zero
  return static_cast<int32_t>(high < 0 ? -q : q);
}

inline int8_t output(int64_t acc, int32_t m, int32_t s, const S8Params& p) {
  int32_t v = requantize(static_cast<int32_t>(acc), m, s) + p.output_zero_point;
  if (v < p.act_min) v = p.act_min;
  if (v > p.act_max) v = p.act_max;
  return static_cast<int8_t>(v);
}

// Natural layouts: w[o][k] (k = (kh, kw, ci)), input HWC.
inline std::vector<int64_t> conv_acc(const ConvS8Dims& d, const S8Params& p, const std::vector<int8_t>& in,
                                     const std::vector<int8_t>& w, const std::vector<int32_t>& bias) {
  const uint32_t oh = d.out_h(), ow = d.out_w(), k = d.k();
  std::vector<int64_t> acc(static_cast<size_t>(oh) * ow * d.out_c);
  for (uint32_t oy = 0; oy < oh; ++oy)
    for (uint32_t ox = 0; ox < ow; ++ox)
      for (uint32_t o = 0; o < d.out_c; ++o) {
        int64_t s = bias[o];
        for (uint32_t kh = 0; kh < d.kernel; ++kh)
          for (uint32_t kw = 0; kw < d.kernel; ++kw) {
            const int iy = static_cast<int>(oy * d.stride + kh) - static_cast<int>(d.pad);
            const int ix = static_cast<int>(ox * d.stride + kw) - static_cast<int>(d.pad);
            if (iy < 0 || ix < 0 || iy >= static_cast<int>(d.in_h) || ix >= static_cast<int>(d.in_w)) continue;
            for (uint32_t ci = 0; ci < d.in_c; ++ci) {
              const int64_t x = in[(static_cast<size_t>(iy) * d.in_w + ix) * d.in_c + ci] - p.input_zero_point;
              s += x * w[static_cast<size_t>(o) * k + (kh * d.kernel + kw) * d.in_c + ci];
            }
          }
        acc[(static_cast<size_t>(oy) * ow + ox) * d.out_c + o] = s;
      }
  return acc;
}

inline std::vector<int64_t> fc_acc(const FcS8Dims& d, int32_t zp, const std::vector<int8_t>& in,
                                   const std::vector<int8_t>& w, const std::vector<int32_t>& bias) {
  std::vector<int64_t> acc(d.out);
  for (uint32_t o = 0; o < d.out; ++o) {
    int64_t s = bias[o];
    for (uint32_t i = 0; i < d.in; ++i) s += static_cast<int64_t>(in[i] - zp) * w[static_cast<size_t>(o) * d.in + i];
    acc[o] = s;
  }
  return acc;
}

// [rows][cols] -> k4-interleaved, written here from the layout's definition.
inline std::vector<int8_t> interleave(const std::vector<int8_t>& w, uint32_t rows, uint32_t cols) {
  const uint32_t kp = pad4(cols);
  std::vector<int8_t> out(static_cast<size_t>(rows) * kp, 0);
  for (uint32_t g = 0; g < kp / 4; ++g)
    for (uint32_t r = 0; r < rows; ++r)
      for (uint32_t j = 0; j < 4; ++j) {
        const uint32_t k = 4 * g + j;
        out[(static_cast<size_t>(g) * rows + r) * 4 + j] = k < cols ? w[static_cast<size_t>(r) * cols + k] : 0;
      }
  return out;
}

inline std::vector<int8_t> random_i8(Pcg32& rng, size_t n, int lo = -128, int hi = 127) {
  std::vector<int8_t> v(n);
  for (auto& x : v) x = static_cast<int8_t>(lo + static_cast<int>(rng.below(static_cast<uint32_t>(hi - lo + 1))));
  return v;
}

}  // namespace testref
}  // namespace quant
}  // namespace sf
