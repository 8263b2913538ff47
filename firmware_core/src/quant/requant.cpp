#include "slowfeat/quant/requant.h"

#include <cmath>

namespace sf {
namespace quant {

Multiplier quantize_multiplier(double m) {
  Multiplier r;
  if (!(m > 0.0) || !std::isfinite(m)) return r;  // 0, negative or NaN: output = zero point
  int exponent = 0;
  const double fraction = std::frexp(m, &exponent);  // m = fraction * 2^exponent, fraction in [0.5, 1)
  int64_t q = static_cast<int64_t>(std::llround(fraction * 2147483648.0));
  if (q == (static_cast<int64_t>(1) << 31)) {  // rounding reached 1.0
    q /= 2;
    ++exponent;
  }
  if (exponent < -31) return r;  // below 2^-32: every int32 accumulator maps to 0
  if (exponent > 30) {
    r.multiplier = INT32_MAX;
    r.shift = 30;
    return r;
  }
  r.multiplier = static_cast<int32_t>(q);
  r.shift = exponent;
  return r;
}

int8_t quantize_value(float real, const ActQuant& q) {
  const double v = std::round(static_cast<double>(real) / static_cast<double>(q.scale)) + q.zero_point;
  if (!(v >= kInt8Min)) return static_cast<int8_t>(kInt8Min);  // also NaN
  if (v > kInt8Max) return static_cast<int8_t>(kInt8Max);
  return static_cast<int8_t>(static_cast<int32_t>(v));
}

ActQuant choose_act_quant(float lo, float hi) {
  double a = lo < 0.0f ? lo : 0.0;
  double b = hi > 0.0f ? hi : 0.0;
  if (!std::isfinite(a)) a = -3.0e38;
  if (!std::isfinite(b)) b = 3.0e38;
  ActQuant q;
  if (b - a <= 0.0) {  // only zeros seen
    q.scale = 1.0f;
    q.zero_point = kInt8Min;
    return q;
  }
  // Scales stay far above the float denormals (flush-to-zero would turn them into 0): a range
  // narrower than 255e-30 is widened to that.
  const double scale = (b - a) / 255.0 > kMinScale ? (b - a) / 255.0 : kMinScale;
  q.scale = static_cast<float>(scale);
  // The zero point that maps real 0 exactly; nudged into the int8 range (TFLite does the same).
  const double zp = std::round(kInt8Min - a / static_cast<double>(q.scale));
  q.zero_point = zp < kInt8Min ? kInt8Min : (zp > kInt8Max ? kInt8Max : static_cast<int32_t>(zp));
  return q;
}

}  // namespace quant
}  // namespace sf
