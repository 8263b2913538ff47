// Host instantiation of the exact solvers: dynamic Eigen matrices, allocated at solve time.
#include "slowfeat/features/batch.h"

#include <algorithm>

namespace sf {
namespace features {

Status fit_pca(const MomentsAccumulator& m, const FitOptions& opt, Projection& out, FitReport* report) {
  SF_RETURN_IF_ERROR(detail::check_common(m, opt, out));
  const Eigen::Index d = m.dim();
  Eigen::MatrixXd c(d, d);
  SF_RETURN_IF_ERROR(m.covariance(Span<double>(c.data(), static_cast<size_t>(d * d))));
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(d);
  return detail::pca_solve<Eigen::MatrixXd, Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>, Eigen::MatrixXd>(
      m, opt, c, es, out, report);
}

Status fit_sfa(const MomentsAccumulator& m, const FitOptions& opt, Projection& out, FitReport* report) {
  SF_RETURN_IF_ERROR(detail::check_common(m, opt, out));
  const Eigen::Index d = m.dim();
  Eigen::MatrixXd c(d, d), cd(d, d), s, white;
  SF_RETURN_IF_ERROR(m.covariance(Span<double>(c.data(), static_cast<size_t>(d * d))));
  SF_RETURN_IF_ERROR(m.derivative_moment(Span<double>(cd.data(), static_cast<size_t>(d * d))));
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(d), es2(d);
  return detail::sfa_solve<Eigen::MatrixXd, Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>, Eigen::MatrixXd,
                           Eigen::MatrixXd>(m, opt, c, cd, es, es2, s, white, out, report);
}

void project_rows_gemm(const Projection& p, const float* x, size_t rows, float* y) {
  if (x == nullptr || y == nullptr || !p.valid()) return;
  using RowMatF = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  const Eigen::Index d = p.input_dim, k = p.output_dim;
  const Eigen::Map<const RowMatF> w(p.matrix.data(), k, d);
  const Eigen::Map<const Eigen::RowVectorXf> mean(p.mean.data(), d);
  // Row chunks: the centred copy stays in cache and no T x D temporary is made.
  constexpr Eigen::Index kChunk = 256;
  RowMatF centred(kChunk, d);
  const RowMatF wt = w.transpose();
  for (Eigen::Index start = 0; start < static_cast<Eigen::Index>(rows); start += kChunk) {
    const Eigen::Index n = std::min<Eigen::Index>(kChunk, static_cast<Eigen::Index>(rows) - start);
    const Eigen::Map<const RowMatF> xm(x + start * d, n, d);
    centred.topRows(n) = xm.rowwise() - mean;
    Eigen::Map<RowMatF> ym(y + start * k, n, k);
    ym.noalias() = centred.topRows(n) * wt;
  }
}

}  // namespace features
}  // namespace sf
