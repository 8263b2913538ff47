// The int8 quantisation scheme (TensorFlow Lite / CMSIS-NN compatible) and its fixed-point
// requantisation, shared by every kernel path so that all of them round the same way.
//
//   activations   real = scale * (q - zero_point), q in [-128, 127] (asymmetric, per tensor)
//   weights       real = scale[c] * q, q in [-127, 127] (symmetric, per output channel)
//   biases        int32, in units of input_scale * weight_scale[c] (zero point 0)
//   accumulator   acc = bias[c] + sum (x - x_zero_point) * w, exact in int32
//   output        y = clamp(requantize(acc, M[c], shift[c]) + y_zero_point, act_min, act_max)
//
// with the real multiplier input_scale * weight_scale[c] / output_scale = M * 2^(shift - 31),
// M in [2^30, 2^31). requantize() rounds exactly as CMSIS-NN's arm_nn_requantize (its default
// double rounding): a doubling high multiply rounding half up, then a rounding right shift
// with ties away from zero. (TFLite's reference kernel rounds negative ties of the high
// multiply away from zero instead; the two differ only when acc * M is an odd multiple of 2^30.)
// A fused ReLU is the clamp with act_min = the output zero point.
#pragma once

#include <cstdint>

namespace sf {
namespace quant {

constexpr int32_t kInt8Min = -128;
constexpr int32_t kInt8Max = 127;
constexpr int32_t kWeightMax = 127;  // symmetric weights use [-127, 127]
constexpr double kMinScale = 1e-30;  // smallest scale chosen (far above float denormals)

// Asymmetric quantisation of one activation tensor.
struct ActQuant {
  float scale = 1.0f;
  int32_t zero_point = 0;
};

// Fixed-point form of a positive real multiplier m: m ~= multiplier * 2^(shift - 31).
struct Multiplier {
  int32_t multiplier = 0;  // in [2^30, 2^31), or 0 when m == 0
  int32_t shift = 0;       // > 0: left shift before the multiply; < 0: right shift after it
};

// Multiplier for m >= 0 (TFLite's QuantizeMultiplier). Multipliers below 2^-31 become 0 (the
// output is the zero point); exponents above 30 are clamped (the output saturates anyway).
// Cannot fail: 0, a negative, NaN or infinite m gives multiplier 0 (the zero point).
Multiplier quantize_multiplier(double m);

// (acc * multiplier) / 2^(31 - shift), rounded as arm_nn_requantize. A left shift that would
// leave the int32 range saturates (CMSIS-NN would wrap); shift must be in [-31, 30].
inline int32_t requantize(int32_t acc, int32_t multiplier, int32_t shift) {
  int64_t x = acc;
  if (shift > 0) {
    x *= static_cast<int64_t>(1) << shift;
    if (x > INT32_MAX) x = INT32_MAX;
    if (x < INT32_MIN) x = INT32_MIN;
  }
  // Doubling high multiply, rounding half up (SMLAL with 2^30 preloaded on the M7).
  const int64_t prod = x * multiplier + (static_cast<int64_t>(1) << 30);
  const int32_t high = static_cast<int32_t>(prod >> 31);
  if (shift >= 0) return high;
  // Rounding right shift, ties away from zero.
  const int32_t exponent = -shift;
  const int32_t mask = static_cast<int32_t>((static_cast<int64_t>(1) << exponent) - 1);
  const int32_t remainder = high & mask;
  int32_t result = high >> exponent;
  const int32_t threshold = (mask >> 1) + (result < 0 ? 1 : 0);
  return result + (remainder > threshold ? 1 : 0);
}

inline int32_t clamp_i32(int32_t v, int32_t lo, int32_t hi) { return v < lo ? lo : (v > hi ? hi : v); }

// Quantises a real value with an activation quantisation (round half away from zero, clamp).
// Cannot fail: NaN gives kInt8Min, an infinite value (or a scale of 0) saturates.
int8_t quantize_value(float real, const ActQuant& q);
inline float dequantize_value(int8_t v, const ActQuant& q) {
  return q.scale * static_cast<float>(static_cast<int32_t>(v) - q.zero_point);
}

// Asymmetric int8 quantisation of the range [lo, hi] (widened to contain 0, so that real 0 is
// exact: padding and ReLU need it). A degenerate range (hi == lo == 0) gets scale 1; a tiny one
// is widened to scale kMinScale. Cannot fail: a NaN bound counts as 0, an infinite one as
// +-3e38 (a finite scale and a zero point in the int8 range whatever the input).
ActQuant choose_act_quant(float lo, float hi);

}  // namespace quant
}  // namespace sf
