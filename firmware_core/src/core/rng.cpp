#include "slowfeat/core/rng.h"

#include <cmath>

namespace sf {

namespace {
constexpr uint64_t kMultiplier = 6364136223846793005ULL;

// Natural logarithm of x in (0, 1] from IEEE-754 basic operations only (no libm), so that
// normal() gives the same bits with glibc on the host and newlib on the controller: x = m 2^e
// with m in [sqrt(1/2), sqrt(2)), log m = 2 atanh(f), f = (m - 1) / (m + 1), |f| < 0.1716,
// summed to f^19 in double (error below 1e-16 relative: far below the float result's ulp).
double portable_log(double x) {
  int e = 0;
  while (x < 0.70710678118654752440) {
    x *= 2.0;
    --e;
  }
  while (x >= 1.41421356237309504880) {
    x *= 0.5;
    ++e;
  }
  const double f = (x - 1.0) / (x + 1.0);
  const double f2 = f * f;
  double term = f, sum = 0.0;
  for (int k = 1; k <= 19; k += 2) {
    sum += term / k;
    term *= f2;
  }
  return 2.0 * sum + e * 0.69314718055994530942;
}
}  // namespace

Pcg32::Pcg32(uint64_t seed, uint64_t stream) : state_(0), increment_((stream << 1u) | 1u) {
  next_u32();
  state_ += seed;
  next_u32();
}

uint32_t Pcg32::next_u32() {
  const uint64_t old = state_;
  state_ = old * kMultiplier + increment_;
  const uint32_t xorshifted = static_cast<uint32_t>(((old >> 18u) ^ old) >> 27u);
  const uint32_t rot = static_cast<uint32_t>(old >> 59u);
  return (xorshifted >> rot) | (xorshifted << ((32u - rot) & 31u));
}

uint32_t Pcg32::below(uint32_t bound) {
  if (bound == 0) return 0;
  uint64_t m = static_cast<uint64_t>(next_u32()) * bound;
  uint32_t low = static_cast<uint32_t>(m);
  if (low < bound) {
    const uint32_t threshold = static_cast<uint32_t>(-bound) % bound;
    while (low < threshold) {
      m = static_cast<uint64_t>(next_u32()) * bound;
      low = static_cast<uint32_t>(m);
    }
  }
  return static_cast<uint32_t>(m >> 32u);
}

float Pcg32::uniform() { return static_cast<float>(next_u32() >> 8u) * (1.0f / 16777216.0f); }

double Pcg32::uniform_double() {
  const uint64_t hi = next_u32() >> 5u;  // 27 bits
  const uint64_t lo = next_u32() >> 6u;  // 26 bits
  return static_cast<double>((hi << 26u) | lo) * (1.0 / 9007199254740992.0);
}

float Pcg32::normal() {
  if (has_spare_normal_) {
    has_spare_normal_ = false;
    return spare_normal_;
  }
  float u, v, s;
  do {
    u = 2.0f * uniform() - 1.0f;
    v = 2.0f * uniform() - 1.0f;
    s = u * u + v * v;
  } while (s >= 1.0f || s == 0.0f);
  const float factor = std::sqrt(static_cast<float>(-2.0 * portable_log(s) / s));
  spare_normal_ = v * factor;
  has_spare_normal_ = true;
  return u * factor;
}

Pcg32State Pcg32::state() const {
  Pcg32State s;
  s.state = state_;
  s.increment = increment_;
  s.spare_normal = spare_normal_;
  s.has_spare_normal = has_spare_normal_ ? 1u : 0u;
  return s;
}

void Pcg32::set_state(const Pcg32State& s) {
  state_ = s.state;
  increment_ = s.increment | 1u;
  spare_normal_ = s.spare_normal;
  has_spare_normal_ = s.has_spare_normal != 0;
}

}  // namespace sf
