// Statistics of the analysis stage: Welch's unequal-variance t-test (Welch 1947, the paper's
// test between transfer modes), Pearson correlation, means and sample deviations.
#pragma once

#include <cstddef>
#include <vector>

namespace sf {
namespace experiment {

double mean_of(const std::vector<double>& x);
double sample_std(const std::vector<double>& x);  // ddof = 1; 0 for fewer than 2 values

struct WelchResult {
  double t = 0.0;    // (mean a - mean b) / sqrt(va/na + vb/nb)
  double df = 0.0;   // Welch-Satterthwaite degrees of freedom
  double p = 1.0;    // two-sided
  bool defined = false;  // false with fewer than 2 values on a side or zero variance on both
};
WelchResult welch_t_test(const std::vector<double>& a, const std::vector<double>& b);

// Two-sided tail probability of Student's t with `df` degrees of freedom: P(|T| >= |t|).
double student_t_two_sided(double t, double df);
// Regularised incomplete beta function I_x(a, b) (continued fraction, Numerical Recipes' form).
double incomplete_beta(double a, double b, double x);

// Pearson's r of two equally long series; NaN when either is constant (r is undefined).
double pearson(const double* x, const double* y, size_t n, size_t stride_x = 1, size_t stride_y = 1);

}  // namespace experiment
}  // namespace sf
