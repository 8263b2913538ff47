#include "slowfeat/experiment/numeric_faults.h"

#include <cmath>
#include <cstdlib>
#include <stdexcept>


namespace sf {
namespace experiment {

std::string NonFinite::describe() const {
  const std::string at = index == kScalar ? "" : "[" + std::to_string(index) + "]";
  return "the " + tensor + at + " is " + (nan ? "NaN" : "infinite");
}

std::optional<NonFinite> first_non_finite(const char* tensor, const float* v, size_t n) {
  // x * 0 is 0 for every finite x and NaN for NaN and +-infinity, so the sum is NaN exactly
  // when an element is not finite (it cannot overflow): one branch-free pass, and the search
  // for the element only when it fails.
  float sum = 0.0f;
  for (size_t i = 0; i < n; ++i) sum += v[i] * 0.0f;
  if (std::isfinite(sum)) return std::nullopt;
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
