// MomentsAccumulator: the streaming statistics behind exact PCA and SFA (SPEC section 4).
// It keeps, in double precision, the sample count and mean, the co-moment matrix about the
// mean (Welford / Chan et al. pairwise merge, so no catastrophic cancellation), and the
// uncentred second moment of the time derivative dx[t] = x[t+1] - x[t]. A derivative is
// formed only between two samples of the same trajectory: end_trajectory() marks an episode
// end, and the first sample after it starts a new derivative chain.
//
// Normalisations follow MDP 3.6's SFANode so that delta values are directly comparable:
//   covariance              = M / (n - 1)                   (ddof = 1)
//   derivative 2nd moment   = sum dx dx^T / (n_d - 1)       (not centred; n_d derivatives)
//
// Argument checks: init() validates D and the storage once; afterwards each call checks only
// what it is given (a null sample or block: kInvalidArgument; NaN/Inf: kNumerical; an output
// span too small: kOutOfMemory; a call before init(): kInvalidArgument), O(1) besides the
// finiteness scan the statistics need anyway. A refused call changes nothing.
//
// Memory: the caller provides storage_doubles(D) doubles (two D x D matrices, lower triangle
// used, plus four D-vectors); nothing allocates. add() is the O(D^2) per-sample update for
// the controller; add_block() processes many rows at once through Eigen's symmetric rank-k
// update (GEMM speed on the host; for large D Eigen takes its GEMM workspace from the heap,
// so on the controller use add()).
#pragma once

#include <cstddef>
#include <cstdint>

#include "slowfeat/core/span.h"
#include "slowfeat/core/status.h"

namespace sf {
namespace features {

class MomentsAccumulator {
 public:
  static constexpr size_t storage_doubles(uint32_t dim) {
    return 2u * static_cast<size_t>(dim) * dim + 4u * dim;
  }

  MomentsAccumulator() = default;
  // storage.size() >= storage_doubles(dim) (non-null); zeroes it. A D whose storage would
  // not fit the address space (2 D^2 doubles on a 32-bit controller) is refused. `derivatives = false` skips the
  // derivative moment (PCA needs only the covariance: half the work).
  Status init(Span<double> storage, uint32_t dim, bool derivatives = true);
  void reset();  // forget all data, keep the storage

  // One sample of the current trajectory (dim values). NaN/Inf gives kNumerical and leaves
  // the statistics unchanged.
  Status add(const float* x);
  Status add(const double* x);
  // `rows` consecutive samples of the current trajectory, row-major with `row_stride`
  // elements between rows. Same result as `rows` calls of add() up to rounding.
  Status add_block(const float* x, size_t rows, size_t row_stride);
  Status add_block(const double* x, size_t rows, size_t row_stride);
  // The next sample starts a new trajectory: no derivative links it to the previous one.
  void end_trajectory() { has_last_ = false; }

  // Adds another accumulator's data (e.g. from a second core or file): exact pairwise merge.
  // Trajectories are never joined: `other`'s pending sample is ignored and this one's kept.
  Status merge(const MomentsAccumulator& other);

  uint32_t dim() const { return dim_; }
  double count() const { return n_; }             // samples
  double derivative_count() const { return nd_; }  // derivative pairs
  bool tracks_derivatives() const { return derivatives_; }
  const double* mean() const { return mean_; }
  // Full symmetric matrices (dim x dim, row-major) into `out`.
  Status covariance(Span<double> out) const;
  Status derivative_moment(Span<double> out) const;

 private:
  template <typename T>
  Status add_block_impl(const T* x, size_t rows, size_t row_stride);

  uint32_t dim_ = 0;
  double n_ = 0;
  double nd_ = 0;
  double* mean_ = nullptr;   // [dim]
  double* m2_ = nullptr;     // [dim x dim] co-moment about the mean, lower triangle
  double* dm2_ = nullptr;    // [dim x dim] sum of dx dx^T, lower triangle
  double* last_ = nullptr;   // [dim] previous sample of the current trajectory
  double* scratch_ = nullptr;  // [dim]
  double* scratch2_ = nullptr;  // [dim]
  bool has_last_ = false;
  bool derivatives_ = true;
};

}  // namespace features
}  // namespace sf
