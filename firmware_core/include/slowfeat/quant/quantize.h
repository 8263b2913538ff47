// Post-training quantisation of a trained float policy (one CNN, or the transfer path) into a
// QuantPolicy (model.h), and the activation-range calibration it needs.
//
// Calibration: run the float network on recorded frames and show every activation tensor to a
// RangeObserver. kMinMax keeps the extreme values (one pass). kPercentile clips the range to
// the given percentiles of all values seen (lo at 100 - p, hi at p), from a histogram over the
// min/max range of a first pass, so outliers do not stretch the int8 grid (two passes).
//
// Weights: per output channel symmetric, scale = max |w| / 127, values rounded half away from
// zero. Corner cases: an all-zero channel gets the scale that represents its bias with 2^20
// steps (or 1 with a zero bias); a channel whose bias would exceed kMaxBiasMagnitude steps
// gets the coarser scale that fits (its weights lose precision, the bias does not saturate).
// Layout conversions: conv OIHW -> (kh, kw, ci) input order; fc1's inputs from the float CHW
// flatten to the int8 HWC flatten; then k4-interleaved (kernels.h).
#pragma once

#include <cstddef>
#include <cstdint>

#include "slowfeat/core/arena.h"
#include "slowfeat/core/status.h"
#include "slowfeat/features/projection.h"
#include "slowfeat/nn/cnn_shape.h"
#include "slowfeat/quant/model.h"

namespace sf {
namespace quant {

struct TensorRange {
  float lo = 0.0f;
  float hi = 0.0f;
};

enum class CalibrationMethod : uint8_t { kMinMax = 0, kPercentile = 1 };

// Range of one tensor from the values shown to it. No heap: the histogram is a fixed array.
class RangeObserver {
 public:
  static constexpr uint32_t kBins = 4096;

  // Pass 0 records min and max; begin_histogram() then starts pass 1 over the same values.
  void observe(const float* x, size_t n, size_t stride = 1);
  void begin_histogram();
  bool in_histogram() const { return histogram_; }
  // kMinMax: [min, max]. kPercentile: [q(100 - p), q(p)] (p clamped to [50, 100], NaN taken
  // as 100); needs pass 1. [0, 0] before any value.
  TensorRange range(CalibrationMethod m, double percentile) const;
  uint64_t count() const { return count_; }

 private:
  double quantile(double q) const;

  float min_ = 0.0f;
  float max_ = 0.0f;
  uint64_t count_ = 0;
  uint64_t hist_count_ = 0;
  bool histogram_ = false;
  uint32_t bins_[kBins] = {};
};

// The tensors calibration needs, as TensorRanges.
struct CnnRanges {
  TensorRange act[3];   // conv outputs (after ReLU)
  TensorRange hidden;   // fc1 output (after ReLU)
};
struct PolicyRanges {
  CnnRanges net;
  TensorRange features;  // transfer / extra features (the projection's output)
  CnnRanges source;      // transfer only
};

// A float policy: one network, or source + projection + new network (net.extra == k).
struct FloatPolicy {
  nn::CnnShape net_shape{};
  const float* net_params = nullptr;   // parameter block of cnn_shape.h
  bool transfer = false;
  nn::CnnShape source_shape{};
  const float* source_params = nullptr;
  const features::Projection* projection = nullptr;  // [k x source hidden]
};

// Owned int8 arrays of a quantised policy, carved from an Arena, and the view over them.
class QuantPolicyStorage {
 public:
  static size_t arena_bytes(const FloatPolicy& f);
  // Quantises `f` with activation ranges `r` (checks the shapes: each one check_cnn_shape()
  // accepts, source hidden = projection input, k = net extra). The view stays valid while the
  // arena memory does; on a refusal policy() is left as it was.
  Status quantize(const FloatPolicy& f, const PolicyRanges& r, Arena& arena);
  const QuantPolicy& policy() const { return policy_; }

 private:
  QuantPolicy policy_{};
};

// Helpers exposed for tests.
// Symmetric per-channel quantisation of rows x cols float weights (row-major) and their bias
// for an input scale; writes int8 rows (same layout), int32 bias and the weight scales.
// b may be null (zero bias); does nothing for a null w, wq, bq or scale.
void quantize_channels(const float* w, const float* b, uint32_t rows, uint32_t cols, float input_scale, int8_t* wq,
                       int32_t* bq, float* scale);
// [rows][cols] -> k4-interleaved [pad4(cols) / 4][rows][4] with zero padding; nothing for null pointers.
void interleave_k4(const int8_t* rows_major, uint32_t rows, uint32_t cols, int8_t* out);

}  // namespace quant
}  // namespace sf
