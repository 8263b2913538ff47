// The features stage (`slowfeat features fit|apply`). Fit: PCA, exact SFA or IncSFA fitted to
// trajectories of .npy samples (anyone's, or collect's hidden layer), in a directory of stage
// "fit" (run_dir.h):
//   OUT/run.json        the manifest (method, inputs, k and the method's options)
//   OUT/projection.sfb  the projection blob (kind "projection"; firmware applies it)
//   OUT/mean.npy (D, f32), OUT/matrix.npy (k x D, f32; y = matrix (x - mean)),
//   OUT/values.npy (k, f64: PCA variances or SFA delta values), OUT/features.npy (T x k, f32)
//   OUT/fit.json        method, sizes, rank, variances, seconds
// Apply: a saved projection on new samples, in float32 or in Q15 (the controller's path).
// Everything is computed before anything is written.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace sf {
namespace experiment {

struct FeatureFitSettings {
  std::string method = "sfa";  // pca | sfa | incsfa
  std::string input;           // T x D float32/float64 .npy, concatenated trajectories
  std::string lengths;         // 1-D integer .npy of trajectory lengths (sum = T)
  uint32_t k = 0;
  double rank_threshold = 1e-10;  // pca/sfa
  uint32_t whitening_dim = 0;     // incsfa (0: its default)
  uint32_t epochs = 1;            // incsfa
  uint64_t seed = 1;              // incsfa
  float eta = 0.05f, gamma = 5.0f;  // incsfa
};

struct FeatureFitOutcome {
  uint32_t input_dim = 0, k = 0, rank = 0;
  size_t samples = 0, trajectories = 0;
  double seconds = 0.0;
  std::vector<double> values;  // the first few components' values (variances or delta values)
};

// Throws std::invalid_argument for settings that cannot fit the data (k), std::runtime_error
// naming the file for bad inputs.
FeatureFitOutcome fit_features(const FeatureFitSettings& settings, const std::string& out_dir);

struct FeatureApplyOutcome {
  std::string method;  // of the projection
  uint32_t input_dim = 0, k = 0;
  size_t rows = 0;
  // Q15 only: max |y_q15 - y_f32|, the analytic bound of that error, max |y|.
  double q15_max_error = 0.0, q15_bound = 0.0, max_abs = 0.0;
};

// Writes `out_npy` (rows x k float32): the projection of `input_npy` (N x D float32/float64).
FeatureApplyOutcome apply_features(const std::string& projection, const std::string& input_npy,
                                   const std::string& out_npy, bool fixed_point);

}  // namespace experiment
}  // namespace sf
