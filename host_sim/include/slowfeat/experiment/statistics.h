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
  double diff = 0.0;          // mean a - mean b
  double ci_low = 0.0, ci_high = 0.0;  // its 95 % confidence interval (Welch)
  bool defined = false;  // false with fewer than 2 values on a side or zero variance on both
};
WelchResult welch_t_test(const std::vector<double>& a, const std::vector<double>& b);

// Two-sided tail probability of Student's t with `df` degrees of freedom: P(|T| >= |t|).
double student_t_two_sided(double t, double df);
// The t with P(|T| >= t) = p for Student's t with `df` degrees of freedom (p in (0, 1]).
double student_t_critical(double p, double df);
// Holm's step-down adjustment of a family of p-values (same order as given): the adjusted
// p-value of the i-th smallest is max over j <= i of min(1, (m - j) p_(j)), so a family-wise
// error rate of alpha holds when the adjusted p < alpha are called significant.
std::vector<double> holm_adjust(const std::vector<double>& p);
// Regularised incomplete beta function I_x(a, b) (continued fraction, Numerical Recipes' form).
double incomplete_beta(double a, double b, double x);

// Pearson's r of two equally long series; NaN when either is constant (r is undefined).
double pearson(const double* x, const double* y, size_t n, size_t stride_x = 1, size_t stride_y = 1);

}  // namespace experiment
}  // namespace sf
