#include "slowfeat/experiment/hidden_moments.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace sf {
namespace experiment {

HiddenMoments hidden_moments(const float* hidden, size_t rows, size_t units) {
  HiddenMoments m;
  m.sum.assign(units, 0.0);
  m.sum_sq.assign(units, 0.0);
  for (size_t r = 0; r < rows; ++r) {
    const float* row = hidden + r * units;
    for (size_t u = 0; u < units; ++u) {
      const double x = row[u];
      m.sum[u] += x;
      m.sum_sq[u] += x * x;
      m.max_abs = std::max(m.max_abs, std::fabs(x));
    }
  }
  return m;
}

nlohmann::json to_json(const HiddenMoments& m) {
  return {{"max_abs", m.max_abs}, {"sum", m.sum}, {"sum_sq", m.sum_sq}};
}

HiddenMoments hidden_moments_from_json(const nlohmann::json& j, const std::string& what) {
  if (!j.is_object() || !j.contains("max_abs") || !j.contains("sum") || !j.contains("sum_sq") ||
      !j["max_abs"].is_number() || !j["sum"].is_array() || !j["sum_sq"].is_array() || j["sum"].size() != j["sum_sq"].size())
    throw std::runtime_error(what + ": hidden_moments is not an object of max_abs and per-unit sum and sum_sq arrays of one length");
  HiddenMoments m;
  try {
    m.max_abs = j["max_abs"].get<double>();
    m.sum = j["sum"].get<std::vector<double>>();
    m.sum_sq = j["sum_sq"].get<std::vector<double>>();
  } catch (const nlohmann::json::exception&) {
    throw std::runtime_error(what + ": hidden_moments holds a value that is not a number");
  }
  return m;
}

std::string beyond_rounding(const HiddenMoments& recorded, const HiddenMoments& got, size_t rows) {
  char why[256];
  if (recorded.sum.size() != got.sum.size()) {
    std::snprintf(why, sizeof(why), "%zu units, the record %zu", got.sum.size(), recorded.sum.size());
    return why;
  }
  // Every element moved by at most eps: a sum by rows * eps, a sum of squares by
  // rows * (2 * largest * eps + eps^2), the largest magnitude by eps.
  const double largest = std::max(recorded.max_abs, got.max_abs);
  const double eps = kRoundingBound * largest;
  const double n = static_cast<double>(rows);
  if (!(std::fabs(got.max_abs - recorded.max_abs) <= eps)) {
    std::snprintf(why, sizeof(why), "the largest magnitude is %.9g, the record %.9g (bound %.3g)", got.max_abs,
                  recorded.max_abs, eps);
    return why;
  }
  const double sum_bound = n * eps, sq_bound = n * (2.0 * largest * eps + eps * eps);
  for (size_t u = 0; u < got.sum.size(); ++u) {
    const double ds = std::fabs(got.sum[u] - recorded.sum[u]), dq = std::fabs(got.sum_sq[u] - recorded.sum_sq[u]);
    if (!(ds <= sum_bound) || !(dq <= sq_bound)) {
      std::snprintf(why, sizeof(why), "unit %zu's sum differs by %.3g (bound %.3g), its sum of squares by %.3g (bound %.3g)", u,
                    ds, sum_bound, dq, sq_bound);
      return why;
    }
  }
  return {};
}

}  // namespace experiment
}  // namespace sf
