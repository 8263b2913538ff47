// Cyclic Jacobi rotations with the stable tangent formula, then an insertion sort.
#include "slowfeat/features/jacobi.h"

#include <cmath>

namespace sf {
namespace features {

Status jacobi_eigen_symmetric(double* a, uint32_t n, double* values, double* vectors, uint32_t max_sweeps) {
  if (n == 0 || n > 65535u) return Status(StatusCode::kInvalidArgument, "jacobi: need 0 < n <= 65535");
  if (a == nullptr || values == nullptr || vectors == nullptr)
    return Status(StatusCode::kInvalidArgument, "jacobi: null matrix, values or vectors");
  // The norm first (it reads only `a`), so that a non-finite matrix leaves the outputs alone.
  double norm = 0;
  for (uint32_t i = 0; i < n * n; ++i) norm += a[i] * a[i];
  if (!std::isfinite(norm)) return Status(StatusCode::kNumerical, "jacobi: non-finite matrix");
  for (uint32_t i = 0; i < n; ++i)
    for (uint32_t j = 0; j < n; ++j) vectors[i * n + j] = i == j ? 1.0 : 0.0;
  bool converged = false;
  for (uint32_t sweep = 0; sweep < max_sweeps && !converged; ++sweep) {
    double off = 0;
    for (uint32_t p = 0; p < n; ++p)
      for (uint32_t q = p + 1; q < n; ++q) off += a[p * n + q] * a[p * n + q];
    // Off-diagonal mass negligible against the whole matrix: done.
    if (off <= 1e-32 * norm || off == 0) {
      converged = true;
      break;
    }
    for (uint32_t p = 0; p < n; ++p)
      for (uint32_t q = p + 1; q < n; ++q) {
        const double apq = a[p * n + q];
        if (apq == 0) continue;
        const double theta = (a[q * n + q] - a[p * n + p]) / (2.0 * apq);
        const double t = (theta >= 0 ? 1.0 : -1.0) / (std::fabs(theta) + std::sqrt(theta * theta + 1.0));
        const double c = 1.0 / std::sqrt(t * t + 1.0), s = t * c;
        for (uint32_t k = 0; k < n; ++k) {  // A <- A J (columns p, q)
          const double akp = a[k * n + p], akq = a[k * n + q];
          a[k * n + p] = c * akp - s * akq;
          a[k * n + q] = s * akp + c * akq;
        }
        for (uint32_t k = 0; k < n; ++k) {  // A <- J^T A (rows p, q)
          const double apk = a[p * n + k], aqk = a[q * n + k];
          a[p * n + k] = c * apk - s * aqk;
          a[q * n + k] = s * apk + c * aqk;
        }
        for (uint32_t k = 0; k < n; ++k) {  // V <- V J
          const double vkp = vectors[k * n + p], vkq = vectors[k * n + q];
          vectors[k * n + p] = c * vkp - s * vkq;
          vectors[k * n + q] = s * vkp + c * vkq;
        }
      }
  }
  if (!converged) return Status(StatusCode::kNumerical, "jacobi: no convergence");
  for (uint32_t i = 0; i < n; ++i) values[i] = a[i * n + i];
  // Ascending order, columns follow their values.
  for (uint32_t i = 1; i < n; ++i)
    for (uint32_t j = i; j > 0 && values[j - 1] > values[j]; --j) {
      const double tv = values[j];
      values[j] = values[j - 1];
      values[j - 1] = tv;
      for (uint32_t k = 0; k < n; ++k) {
        const double tmp = vectors[k * n + j];
        vectors[k * n + j] = vectors[k * n + j - 1];
        vectors[k * n + j - 1] = tmp;
      }
    }
  return Status::ok();
}

}  // namespace features
}  // namespace sf
