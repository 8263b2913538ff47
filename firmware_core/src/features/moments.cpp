// Streaming moments: Welford updates per sample, Chan et al.'s pairwise merge per block.
#include "slowfeat/features/moments.h"

#include <cmath>
#include <cstring>

#include <Eigen/Core>

namespace sf {
namespace features {

namespace {

template <typename T>
bool all_finite(const T* x, uint32_t n) {
  for (uint32_t i = 0; i < n; ++i)
    if (!std::isfinite(x[i])) return false;
  return true;
}

// M += c * v v^T on the lower triangle of a column-major n x n matrix.
void rank1_lower(double* m, uint32_t n, const double* v, double c) {
  for (uint32_t j = 0; j < n; ++j) {
    const double cj = c * v[j];
    double* col = m + static_cast<size_t>(j) * n;
    for (uint32_t i = j; i < n; ++i) col[i] += cj * v[i];
  }
}

void symmetrise_lower_into(const double* lower, uint32_t n, double scale, double* out) {
  for (uint32_t j = 0; j < n; ++j)
    for (uint32_t i = j; i < n; ++i) {
      const double v = lower[static_cast<size_t>(j) * n + i] * scale;
      out[static_cast<size_t>(i) * n + j] = v;
      out[static_cast<size_t>(j) * n + i] = v;
    }
}

}  // namespace

Status MomentsAccumulator::init(Span<double> storage, uint32_t dim, bool derivatives) {
  if (dim == 0) return Status(StatusCode::kInvalidArgument, "moments: dimension must be positive");
  // storage_doubles() is size_t arithmetic: on a 32-bit target it wraps for D >= 2^15.
  const uint64_t need = 2u * static_cast<uint64_t>(dim) * dim + 4u * static_cast<uint64_t>(dim);
  if (need > static_cast<uint64_t>(static_cast<size_t>(-1) / sizeof(double)))
    return Status(StatusCode::kInvalidArgument, "moments: dimension too large for this address space");
  if (storage.data() == nullptr) return Status(StatusCode::kInvalidArgument, "moments: null storage");
  if (storage.size() < storage_doubles(dim))
    return Status(StatusCode::kOutOfMemory, "moments: storage smaller than storage_doubles(dim)");
  dim_ = dim;
  derivatives_ = derivatives;
  const size_t dd = static_cast<size_t>(dim) * dim;
  m2_ = storage.data();
  dm2_ = m2_ + dd;
  mean_ = dm2_ + dd;
  last_ = mean_ + dim;
  scratch_ = last_ + dim;
  scratch2_ = scratch_ + dim;
  reset();
  return Status::ok();
}

void MomentsAccumulator::reset() {
  if (dim_ == 0) return;
  std::memset(m2_, 0, storage_doubles(dim_) * sizeof(double));
  n_ = 0;
  nd_ = 0;
  has_last_ = false;
}

Status MomentsAccumulator::add(const float* x) {
  if (dim_ == 0) return Status(StatusCode::kInvalidArgument, "moments: not initialised");
  if (x == nullptr) return Status(StatusCode::kInvalidArgument, "moments: null sample");
  if (!all_finite(x, dim_)) return Status(StatusCode::kNumerical, "moments: NaN or Inf in sample");
  for (uint32_t i = 0; i < dim_; ++i) scratch2_[i] = x[i];
  return add(scratch2_);
}

Status MomentsAccumulator::add(const double* x) {
  if (dim_ == 0) return Status(StatusCode::kInvalidArgument, "moments: not initialised");
  if (x == nullptr) return Status(StatusCode::kInvalidArgument, "moments: null sample");
  if (!all_finite(x, dim_)) return Status(StatusCode::kNumerical, "moments: NaN or Inf in sample");
  // Welford: delta against the old mean, M += (n-1)/n delta delta^T.
  n_ += 1.0;
  for (uint32_t i = 0; i < dim_; ++i) {
    scratch_[i] = x[i] - mean_[i];
    mean_[i] += scratch_[i] / n_;
  }
  rank1_lower(m2_, dim_, scratch_, (n_ - 1.0) / n_);
  if (has_last_ && derivatives_) {
    for (uint32_t i = 0; i < dim_; ++i) scratch_[i] = x[i] - last_[i];
    rank1_lower(dm2_, dim_, scratch_, 1.0);
    nd_ += 1.0;
  }
  if (x != last_) std::memcpy(last_, x, dim_ * sizeof(double));
  has_last_ = true;
  return Status::ok();
}

Status MomentsAccumulator::add_block(const float* x, size_t rows, size_t row_stride) {
  return add_block_impl(x, rows, row_stride);
}

Status MomentsAccumulator::add_block(const double* x, size_t rows, size_t row_stride) {
  return add_block_impl(x, rows, row_stride);
}

template <typename T>
Status MomentsAccumulator::add_block_impl(const T* x, size_t rows, size_t row_stride) {
  if (dim_ == 0) return Status(StatusCode::kInvalidArgument, "moments: not initialised");
  if (row_stride < dim_) return Status(StatusCode::kInvalidArgument, "moments: row stride < dim");
  if (rows == 0) return Status::ok();
  if (x == nullptr) return Status(StatusCode::kInvalidArgument, "moments: null block");
  for (size_t r = 0; r < rows; ++r)
    if (!all_finite(x + r * row_stride, dim_)) return Status(StatusCode::kNumerical, "moments: NaN or Inf in block");
  using RowMat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  using MapF = Eigen::Map<const Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>, 0,
                          Eigen::OuterStride<>>;
  Eigen::Map<Eigen::MatrixXd> m2(m2_, dim_, dim_);
  Eigen::Map<Eigen::MatrixXd> dm2(dm2_, dim_, dim_);
  Eigen::Map<Eigen::VectorXd> mean(mean_, dim_);
  Eigen::Map<Eigen::VectorXd> last(last_, dim_);
  // Chunks bound the temporary (chunk x dim doubles) and keep the data in cache.
  constexpr size_t kChunk = 1024;
  RowMat block;
  RowMat diff;
  for (size_t start = 0; start < rows; start += kChunk) {
    const size_t b = rows - start < kChunk ? rows - start : kChunk;
    const MapF xf(x + start * row_stride, static_cast<Eigen::Index>(b), dim_, Eigen::OuterStride<>(row_stride));
    block = xf.template cast<double>();
    // Derivatives: the first row links to the previous sample of the same trajectory.
    const Eigen::Index nd = static_cast<Eigen::Index>(b) - 1 + (has_last_ ? 1 : 0);
    if (nd > 0 && derivatives_) {
      diff.resize(nd, dim_);
      Eigen::Index row = 0;
      if (has_last_) diff.row(row++) = block.row(0) - last.transpose();
      if (b > 1)
        diff.bottomRows(static_cast<Eigen::Index>(b) - 1) =
            block.bottomRows(static_cast<Eigen::Index>(b) - 1) - block.topRows(static_cast<Eigen::Index>(b) - 1);
      dm2.selfadjointView<Eigen::Lower>().rankUpdate(diff.transpose());
      nd_ += static_cast<double>(nd);
    }
    last = block.row(static_cast<Eigen::Index>(b) - 1).transpose();
    has_last_ = true;
    // Chan et al.: centre the block on its own mean, then merge with the running moments.
    const double nb = static_cast<double>(b);
    const Eigen::VectorXd bmean = block.colwise().mean().transpose();
    block.rowwise() -= bmean.transpose();
    m2.selfadjointView<Eigen::Lower>().rankUpdate(block.transpose());
    const Eigen::VectorXd delta = bmean - mean;
    const double n_new = n_ + nb;
    m2.selfadjointView<Eigen::Lower>().rankUpdate(delta, n_ * nb / n_new);
    mean += delta * (nb / n_new);
    n_ = n_new;
  }
  return Status::ok();
}

Status MomentsAccumulator::merge(const MomentsAccumulator& other) {
  if (dim_ == 0 || other.dim_ != dim_ || other.derivatives_ != derivatives_)
    return Status(StatusCode::kShapeMismatch, "moments: merge of accumulators with different dims or modes");
  if (other.n_ == 0) return Status::ok();
  const size_t dd = static_cast<size_t>(dim_) * dim_;
  const double n_new = n_ + other.n_;
  for (uint32_t i = 0; i < dim_; ++i) scratch_[i] = other.mean_[i] - mean_[i];
  for (size_t i = 0; i < dd; ++i) {
    m2_[i] += other.m2_[i];
    dm2_[i] += other.dm2_[i];
  }
  rank1_lower(m2_, dim_, scratch_, n_ * other.n_ / n_new);
  for (uint32_t i = 0; i < dim_; ++i) mean_[i] += scratch_[i] * (other.n_ / n_new);
  n_ = n_new;
  nd_ += other.nd_;
  return Status::ok();
}

Status MomentsAccumulator::covariance(Span<double> out) const {
  if (dim_ == 0) return Status(StatusCode::kInvalidArgument, "moments: not initialised");
  if (out.data() == nullptr || out.size() < static_cast<size_t>(dim_) * dim_)
    return Status(StatusCode::kOutOfMemory, "moments: covariance output too small");
  if (n_ < 2) return Status(StatusCode::kInvalidArgument, "moments: fewer than 2 samples");
  symmetrise_lower_into(m2_, dim_, 1.0 / (n_ - 1.0), out.data());
  return Status::ok();
}

Status MomentsAccumulator::derivative_moment(Span<double> out) const {
  if (dim_ == 0) return Status(StatusCode::kInvalidArgument, "moments: not initialised");
  if (out.data() == nullptr || out.size() < static_cast<size_t>(dim_) * dim_)
    return Status(StatusCode::kOutOfMemory, "moments: derivative output too small");
  if (!derivatives_) return Status(StatusCode::kInvalidArgument, "moments: derivatives not tracked");
  if (nd_ < 2) return Status(StatusCode::kInvalidArgument, "moments: fewer than 2 derivative pairs");
  symmetrise_lower_into(dm2_, dim_, 1.0 / (nd_ - 1.0), out.data());
  return Status::ok();
}

}  // namespace features
}  // namespace sf
