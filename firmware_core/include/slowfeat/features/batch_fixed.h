// Exact PCA and SFA for the controller: the steps of batch.h (same thresholds, ordering,
// sign convention and normalisation) on fixed-size arrays for a compile-time D, solved with
// the Jacobi eigen-solver. No heap; keep the FixedWorkspace static (4 D^2 doubles + 2 D).
#pragma once

#include <cmath>
#include <cstdint>

#include "slowfeat/core/span.h"
#include "slowfeat/core/status.h"
#include "slowfeat/features/batch.h"
#include "slowfeat/features/jacobi.h"
#include "slowfeat/features/moments.h"
#include "slowfeat/features/projection.h"

namespace sf {
namespace features {

template <uint32_t D>
struct FixedWorkspace {
  double c[D * D];
  double cd[D * D];
  double vec[D * D];
  double s[D * D];
  double val[D];
  double tmp[D];
};

namespace detail {

inline void store_row_raw(const double* v, uint32_t stride, uint32_t n, Projection& out, uint32_t row) {
  uint32_t imax = 0;
  for (uint32_t i = 1; i < n; ++i)
    if (std::fabs(v[i * stride]) > std::fabs(v[imax * stride])) imax = i;
  const double sign = v[imax * stride] < 0 ? -1.0 : 1.0;
  float* dst = out.matrix.data() + static_cast<size_t>(row) * out.input_dim;
  for (uint32_t i = 0; i < n; ++i) dst[i] = static_cast<float>(sign * v[i * stride]);
}

// The first steps of both fits: validate, eigen-decompose the covariance (ascending
// eigenvalues in ws.val, vectors in the columns of ws.vec), and return its trace.
template <uint32_t D>
Status covariance_eigen(const MomentsAccumulator& m, const FitOptions& opt, FixedWorkspace<D>& ws,
                        Projection& out, double& trace) {
  SF_RETURN_IF_ERROR(check_common(m, opt, out));
  if (m.dim() != D) return Status(StatusCode::kShapeMismatch, "fit: accumulator dim differs from D");
  SF_RETURN_IF_ERROR(m.covariance(Span<double>(ws.c, D * D)));
  trace = 0;
  for (uint32_t i = 0; i < D; ++i) trace += ws.c[i * D + i];
  SF_RETURN_IF_ERROR(jacobi_eigen_symmetric(ws.c, D, ws.val, ws.vec));
  if (!(ws.val[D - 1] > 0)) return Status(StatusCode::kNumerical, "fit: data has zero variance");
  return Status::ok();
}

}  // namespace detail

template <uint32_t D>
Status fit_pca_fixed(const MomentsAccumulator& m, const FitOptions& opt, FixedWorkspace<D>& ws, Projection& out,
                     FitReport* report) {
  double trace = 0;
  SF_RETURN_IF_ERROR(detail::covariance_eigen(m, opt, ws, out, trace));
  const double lmax = ws.val[D - 1];
  uint32_t rank = 0;
  for (uint32_t i = 0; i < D; ++i)
    if (ws.val[i] > opt.rank_threshold * lmax) ++rank;
  if (opt.k > rank) return Status(StatusCode::kInvalidArgument, "pca: k exceeds the rank of the covariance");
  double kept = 0;
  for (uint32_t r = 0; r < opt.k; ++r) {
    const uint32_t col = D - 1 - r;
    detail::store_row_raw(ws.vec + col, D, D, out, r);
    out.values[r] = ws.val[col];
    kept += ws.val[col];
  }
  for (uint32_t i = 0; i < D; ++i) out.mean[i] = static_cast<float>(m.mean()[i]);
  out.method = ProjectionMethod::kPca;
  if (report) {
    report->rank = rank;
    report->total_variance = trace;
    report->kept_variance = kept;
  }
  return Status::ok();
}

template <uint32_t D>
Status fit_sfa_fixed(const MomentsAccumulator& m, const FitOptions& opt, FixedWorkspace<D>& ws, Projection& out,
                     FitReport* report) {
  double trace = 0;
  SF_RETURN_IF_ERROR(detail::covariance_eigen(m, opt, ws, out, trace));
  SF_RETURN_IF_ERROR(m.derivative_moment(Span<double>(ws.cd, D * D)));
  const double lmax = ws.val[D - 1];
  uint32_t off = 0;
  while (off < D && !(ws.val[off] > opt.rank_threshold * lmax)) ++off;
  const uint32_t rank = D - off;
  if (opt.k > rank) return Status(StatusCode::kInvalidArgument, "sfa: k exceeds the rank of the covariance");
  // S (D x rank, row-major in ws.s with stride D) = kept eigenvectors / sqrt(lambda).
  double kept = 0;
  for (uint32_t j = 0; j < rank; ++j) {
    const double scale = 1.0 / std::sqrt(ws.val[off + j]);
    kept += ws.val[off + j];
    for (uint32_t i = 0; i < D; ++i) ws.s[i * D + j] = ws.vec[i * D + off + j] * scale;
  }
  // white = S^T Cd S (rank x rank, row-major with stride rank, stored in ws.c).
  for (uint32_t a = 0; a < rank; ++a) {
    for (uint32_t i = 0; i < D; ++i) {
      double acc = 0;
      for (uint32_t l = 0; l < D; ++l) acc += ws.cd[i * D + l] * ws.s[l * D + a];
      ws.tmp[i] = acc;  // (Cd S)[:, a]
    }
    for (uint32_t b = 0; b < rank; ++b) {
      double acc = 0;
      for (uint32_t i = 0; i < D; ++i) acc += ws.s[i * D + b] * ws.tmp[i];
      ws.c[b * rank + a] = acc;
    }
  }
  SF_RETURN_IF_ERROR(jacobi_eigen_symmetric(ws.c, rank, ws.val, ws.vec));  // vec: rank x rank
  for (uint32_t r = 0; r < opt.k; ++r) {
    // Output r = S q_r (D values), slowest first.
    for (uint32_t i = 0; i < D; ++i) {
      double acc = 0;
      for (uint32_t j = 0; j < rank; ++j) acc += ws.s[i * D + j] * ws.vec[j * rank + r];
      ws.tmp[i] = acc;
    }
    detail::store_row_raw(ws.tmp, 1, D, out, r);
    out.values[r] = ws.val[r];
  }
  for (uint32_t i = 0; i < D; ++i) out.mean[i] = static_cast<float>(m.mean()[i]);
  out.method = ProjectionMethod::kSfa;
  if (report) {
    report->rank = rank;
    report->total_variance = trace;
    report->kept_variance = kept;
  }
  return Status::ok();
}

}  // namespace features
}  // namespace sf
