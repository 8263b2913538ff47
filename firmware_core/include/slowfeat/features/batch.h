// Exact PCA and exact linear SFA (Wiskott & Sejnowski 2002) from a MomentsAccumulator.
//
// PCA: eigenvectors of the covariance with the largest eigenvalues; values = variances.
// SFA: (1) eigen-decompose the covariance C; drop directions whose eigenvalue is at most
//      rank_threshold * (largest eigenvalue) -- dead ReLU units or duplicated units make C
//      singular; (2) whiten with S = E diag(1/sqrt(lambda)); (3) eigen-decompose the whitened
//      derivative moment S^T Cdot S and keep the k smallest eigenvalues (the delta values,
//      slowest first). Outputs are zero-mean, unit-variance (ddof = 1), decorrelated. This is
//      what MDP's SFANode computes with rank_deficit_method='pca'.
// Each output row's sign is fixed so that its largest-magnitude weight is positive.
//
// fit_pca/fit_sfa use dynamic Eigen matrices and Eigen's SelfAdjointEigenSolver, allocated at
// solve time (host). The controller path is batch_fixed.h: the same steps on fixed-size
// arrays with a cyclic Jacobi eigen-solver (Eigen's solver links malloc even for fixed sizes).
#pragma once

#include <cmath>
#include <cstdint>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>

#include "slowfeat/core/span.h"
#include "slowfeat/core/status.h"
#include "slowfeat/features/moments.h"
#include "slowfeat/features/projection.h"

namespace sf {
namespace features {

struct FitOptions {
  uint32_t k = 100;               // output components
  double rank_threshold = 1e-10;  // relative to the largest covariance eigenvalue
};

struct FitReport {
  uint32_t rank = 0;            // covariance directions kept (eigenvalue above threshold)
  double total_variance = 0;    // trace of the covariance
  double kept_variance = 0;     // PCA: sum of the k values; SFA: variance of the whitened space
};

// Both check the accumulator (initialised, >= 2 samples), 0 < k <= D, a finite rank_threshold
// >= 0 and that `out` is storage for D and k (spans large enough: kOutOfMemory) before any
// work; a refusal leaves `out` untouched. `report` may be null.
Status fit_pca(const MomentsAccumulator& m, const FitOptions& opt, Projection& out, FitReport* report);
Status fit_sfa(const MomentsAccumulator& m, const FitOptions& opt, Projection& out, FitReport* report);
// Host fast path for many rows: Y = (X - mean) W^T as one float GEMM (Eigen; allocates a
// rows x D temporary). Projection::apply_rows is the heap-free per-row equivalent. Like it,
// does nothing for a null x or y or a projection whose storage does not match its D and k
// (Projection::valid()).
void project_rows_gemm(const Projection& p, const float* x, size_t rows, float* y);

namespace detail {

template <typename T>
using SqOf = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, T::MaxRowsAtCompileTime, T::MaxRowsAtCompileTime>;

// Writes the vector `expr` (D values) as output row `row` (float), sign-normalised.
template <typename V>
void store_row(const Eigen::MatrixBase<V>& expr, Projection& out, uint32_t row) {
  // Evaluate once: coefficient access to a product expression would recompute it.
  const Eigen::Matrix<double, Eigen::Dynamic, 1, 0, V::MaxRowsAtCompileTime, 1> v = expr;
  Eigen::Index imax = 0;
  v.cwiseAbs().maxCoeff(&imax);
  const double sign = v(imax) < 0 ? -1.0 : 1.0;
  float* dst = out.matrix.data() + static_cast<size_t>(row) * out.input_dim;
  for (Eigen::Index i = 0; i < v.size(); ++i) dst[i] = static_cast<float>(sign * v(i));
}

inline Status check_common(const MomentsAccumulator& m, const FitOptions& opt, const Projection& out) {
  if (m.dim() == 0) return Status(StatusCode::kInvalidArgument, "fit: accumulator not initialised");
  if (m.count() < 2) return Status(StatusCode::kInvalidArgument, "fit: fewer than 2 samples");
  if (opt.k == 0 || opt.k > m.dim()) return Status(StatusCode::kInvalidArgument, "fit: need 0 < k <= D");
  if (out.input_dim != m.dim() || out.output_dim != opt.k)
    return Status(StatusCode::kShapeMismatch, "fit: projection storage has other D or k");
  if (!out.valid()) return Status(StatusCode::kOutOfMemory, "fit: projection spans smaller than D and k say");
  if (!(opt.rank_threshold >= 0) || !std::isfinite(opt.rank_threshold)) return Status(StatusCode::kInvalidArgument, "fit: bad rank threshold");
  return Status::ok();
}

// C, Cd: covariance and derivative moment (full symmetric), already filled. `es` is the
// solver object (reused for both decompositions), `s` and `w` scratch of the right type.
template <typename Mat, typename Solver, typename SqR>
Status pca_solve(const MomentsAccumulator& m, const FitOptions& opt, const Mat& c, Solver& es,
                 Projection& out, FitReport* report) {
  es.compute(c, Eigen::ComputeEigenvectors);
  if (es.info() != Eigen::Success) return Status(StatusCode::kNumerical, "pca: eigen-solver failed");
  const Eigen::Index d = c.rows();
  const double lmax = es.eigenvalues()(d - 1);
  if (!(lmax > 0)) return Status(StatusCode::kNumerical, "pca: data has zero variance");
  uint32_t rank = 0;
  for (Eigen::Index i = 0; i < d; ++i)
    if (es.eigenvalues()(i) > opt.rank_threshold * lmax) ++rank;
  if (opt.k > rank) return Status(StatusCode::kInvalidArgument, "pca: k exceeds the rank of the covariance");
  double kept = 0;
  for (uint32_t r = 0; r < opt.k; ++r) {
    const Eigen::Index col = d - 1 - r;  // eigenvalues ascend: the largest is last
    store_row(es.eigenvectors().col(col), out, r);
    out.values[r] = es.eigenvalues()(col);
    kept += out.values[r];
  }
  for (uint32_t i = 0; i < m.dim(); ++i) out.mean[i] = static_cast<float>(m.mean()[i]);
  out.method = ProjectionMethod::kPca;
  if (report) {
    report->rank = rank;
    report->total_variance = c.trace();
    report->kept_variance = kept;
  }
  return Status::ok();
}

template <typename Mat, typename Solver, typename SqR, typename RectR>
Status sfa_solve(const MomentsAccumulator& m, const FitOptions& opt, const Mat& c, const Mat& cd, Solver& es,
                 Solver& es2, RectR& s, SqR& white, Projection& out, FitReport* report) {
  es.compute(c, Eigen::ComputeEigenvectors);
  if (es.info() != Eigen::Success) return Status(StatusCode::kNumerical, "sfa: eigen-solver failed on C");
  const Eigen::Index d = c.rows();
  const double lmax = es.eigenvalues()(d - 1);
  if (!(lmax > 0)) return Status(StatusCode::kNumerical, "sfa: data has zero variance");
  Eigen::Index off = 0;
  while (off < d && !(es.eigenvalues()(off) > opt.rank_threshold * lmax)) ++off;
  const Eigen::Index rank = d - off;
  if (static_cast<Eigen::Index>(opt.k) > rank)
    return Status(StatusCode::kInvalidArgument, "sfa: k exceeds the rank of the covariance");
  // Whitening S = E_kept diag(1/sqrt(lambda)).
  s = es.eigenvectors().rightCols(rank);
  for (Eigen::Index j = 0; j < rank; ++j) s.col(j) *= 1.0 / std::sqrt(es.eigenvalues()(off + j));
  double kept = 0;
  for (Eigen::Index j = 0; j < rank; ++j) kept += es.eigenvalues()(off + j);
  white.noalias() = s.transpose() * (cd * s);
  es2.compute(white, Eigen::ComputeEigenvectors);
  if (es2.info() != Eigen::Success) return Status(StatusCode::kNumerical, "sfa: eigen-solver failed on Cdot");
  for (uint32_t r = 0; r < opt.k; ++r) {
    // The smallest delta is the slowest: eigenvalues ascend, so output r is column r.
    store_row(s * es2.eigenvectors().col(r), out, r);
    out.values[r] = es2.eigenvalues()(r);
  }
  for (uint32_t i = 0; i < m.dim(); ++i) out.mean[i] = static_cast<float>(m.mean()[i]);
  out.method = ProjectionMethod::kSfa;
  if (report) {
    report->rank = static_cast<uint32_t>(rank);
    report->total_variance = c.trace();
    report->kept_variance = kept;
  }
  return Status::ok();
}

}  // namespace detail

}  // namespace features
}  // namespace sf
