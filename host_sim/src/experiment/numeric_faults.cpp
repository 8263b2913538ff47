#include "slowfeat/experiment/numeric_faults.h"

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <stdexcept>


namespace sf {
namespace experiment {

std::string NonFinite::describe() const {
  const std::string at = index == kScalar ? "" : "[" + std::to_string(index) + "]";
  return "the " + tensor + at + " is " + (nan ? "NaN" : "infinite");
}

std::optional<NonFinite> first_non_finite(const char* tensor, const float* v, size_t n) {
  // NaN and +-infinity are the floats whose exponent bits are all ones: one branch-free pass
  // over the bits (integer operations, vectorised by the compiler), then the search for the
  // element only when it fails.
  uint32_t bad = 0;
  for (size_t i = 0; i < n; ++i) {
    uint32_t bits;
    std::memcpy(&bits, v + i, sizeof(bits));
    bad |= static_cast<uint32_t>((bits & 0x7f800000u) == 0x7f800000u);
  }
  if (!bad) return std::nullopt;
  for (size_t i = 0; i < n; ++i)
    if (!std::isfinite(v[i])) return NonFinite{tensor, i, std::isnan(v[i])};
  return std::nullopt;
}

std::optional<NonFinite> first_non_finite_param(const char* network, const nn::CnnShape& shape, const float* params) {
  for (int t = 0; t < nn::CnnShape::kTensors; ++t) {
    const std::string name = std::string(network) + " " + nn::cnn_tensor_name(t);
    if (auto f = first_non_finite(name.c_str(), params + shape.tensor_offset(t), shape.tensor_count(t))) return f;
  }
  return std::nullopt;
}

NanInjection NanInjection::from_environment() {
  NanInjection inj;
  const char* v = std::getenv("SLOWFEAT_TEST_INJECT_NAN");
  if (!v || !*v) return inj;
  const std::string s = v;
  const size_t at = s.find('@');
  const std::string ep = s.substr(0, at);
  char* end = nullptr;
  const unsigned long e = std::strtoul(ep.c_str(), &end, 10);
  if (ep.empty() || *end != '\0' || e == 0 || e > 0xffffffffUL)
    throw std::runtime_error("SLOWFEAT_TEST_INJECT_NAN='" + s + "': expected EPISODE[@PATH_PART], EPISODE >= 1");
  inj.episode = static_cast<uint32_t>(e);
  if (at != std::string::npos) inj.path_part = s.substr(at + 1);
  return inj;
}

}  // namespace experiment
}  // namespace sf
