// The host side of the feature methods: a Projection that owns its memory, the fits that
// `slowfeat features fit` runs (exact PCA / SFA of trajectories, IncSFA over them) and the
// projection file. The `slowfeat` program and the Python module both call these, so the two
// give the same bits for the same data. Errors are std::runtime_error naming `what` (or the
// file) and the firmware_core status (std::invalid_argument when the status says the
// arguments were bad, e.g. k above the rank); a bad argument throws before any work is done.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "slowfeat/core/status.h"
#include "slowfeat/features/batch.h"
#include "slowfeat/features/incsfa.h"
#include "slowfeat/features/projection.h"

namespace sf {
namespace host {

// Throws "<what>: <message> (<code>)" unless `s` is ok: std::invalid_argument for
// kInvalidArgument and kShapeMismatch, std::runtime_error for the rest.
void check_status(const Status& s, const std::string& what);

// A D x k projection and the memory it lives in. Movable (the memory moves with it), not
// copyable (a copy's views would point into the original's memory).
struct OwnedProjection {
  OwnedProjection(uint32_t input_dim, uint32_t output_dim);
  OwnedProjection(OwnedProjection&&) = default;
  OwnedProjection& operator=(OwnedProjection&&) = default;
  OwnedProjection(const OwnedProjection&) = delete;
  OwnedProjection& operator=(const OwnedProjection&) = delete;

  std::vector<uint8_t> memory;
  features::Projection proj;
};

// Trajectory lengths must each be >= 1 and sum to `rows` (std::invalid_argument naming `what`).
void check_trajectory_lengths(const std::vector<size_t>& lengths, size_t rows, const std::string& what);
// Every value finite (std::invalid_argument naming `what`, the row and the column).
void check_finite(const float* x, size_t rows, size_t cols, const std::string& what);

// Exact PCA (kPca) or SFA (kSfa) of trajectories: x holds sum(lengths) rows of `dim` floats,
// fed to the moments accumulator one trajectory (one add_block) at a time, so that no time
// derivative crosses a trajectory end, then solved with `options`. Errors start with `what`.
OwnedProjection fit_exact(features::ProjectionMethod method, const float* x, uint32_t dim,
                          const std::vector<size_t>& lengths, const features::FitOptions& options,
                          features::FitReport* report, const std::string& what);

// IncSFA with its memory; the initial vectors come from Pcg32(seed). Bad parameters throw
// naming `what` (the caller's names for them).
class IncSfaLearner {
 public:
  IncSfaLearner(const features::IncSfaParams& params, uint64_t seed, const std::string& what);
  IncSfaLearner(IncSfaLearner&&) = default;
  IncSfaLearner(const IncSfaLearner&) = delete;
  IncSfaLearner& operator=(const IncSfaLearner&) = delete;

  // `rows` samples continuing the current trajectory. All rows are checked (finite) before
  // the first update, so a bad batch changes nothing.
  void update_rows(const float* x, size_t rows);
  // Whole trajectories (lengths as in fit_exact), each ended after its last sample.
  void update_trajectories(const float* x, const std::vector<size_t>& lengths);
  void end_trajectory() { inc_.end_trajectory(); }
  // The current linear map (mean, matrix, delta estimates).
  OwnedProjection projection() const;
  const features::IncSfa& state() const { return inc_; }

 private:
  std::vector<uint8_t> memory_;
  features::IncSfa inc_;
};

// The projection file (blob kind "projection", what `features fit` writes as projection.sfb).
std::vector<uint8_t> projection_blob(const features::Projection& p);
OwnedProjection projection_from_blob(const uint8_t* data, size_t size, const std::string& what);
void write_projection_file(const std::string& path, const features::Projection& p);
OwnedProjection read_projection_file(const std::string& path);

}  // namespace host
}  // namespace sf
