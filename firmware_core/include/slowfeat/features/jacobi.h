// Cyclic Jacobi eigen-solver for small symmetric matrices (Golub & Van Loan, Alg. 8.5.3):
// no heap, no recursion, accurate to a few ulps of the largest eigenvalue. The controller's
// PCA/SFA solver (batch_fixed.h) uses it; O(n^3) per sweep, fine for n <= ~32.
#pragma once

#include <cstdint>

#include "slowfeat/core/status.h"

namespace sf {
namespace features {

// a: n x n symmetric (row-major, destroyed); vectors: n x n, column j = eigenvector j;
// values: n, ascending. kNumerical if it has not converged after max_sweeps or `a` holds
// NaN/Inf (then values and vectors are untouched); kInvalidArgument for n = 0, n > 65535 (the
// n x n indices are 32-bit) or a null pointer.
Status jacobi_eigen_symmetric(double* a, uint32_t n, double* values, double* vectors, uint32_t max_sweeps = 60);

}  // namespace features
}  // namespace sf
