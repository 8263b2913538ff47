// Projection: the affine map y = W (x - mean) that PCA, SFA and IncSFA produce (k outputs
// from D inputs), with the per-component values that describe it (PCA: variance along the
// component; SFA/IncSFA: slowness delta = mean squared time derivative of the unit-variance
// output). A Projection is a view over caller memory (allocate() carves it from an Arena),
// saved and loaded through the blob format (kind "projection"), applied in float, or
// quantised to Q15 for the controller (QuantizedProjection).
#pragma once

#include <cstddef>
#include <cstdint>

#include "slowfeat/core/arena.h"
#include "slowfeat/core/blob.h"
#include "slowfeat/core/span.h"
#include "slowfeat/core/status.h"

namespace sf {
namespace features {

enum class ProjectionMethod : uint32_t { kPca = 1, kSfa = 2, kIncSfa = 3 };
const char* projection_method_name(ProjectionMethod m);  // "pca", "sfa", "incsfa"

constexpr const char* kProjectionBlobKind = "projection";

struct Projection {
  ProjectionMethod method = ProjectionMethod::kPca;
  uint32_t input_dim = 0;    // D
  uint32_t output_dim = 0;   // k
  Span<float> mean;          // [D]
  Span<float> matrix;        // [k x D] row-major
  Span<double> values;       // [k] variance (PCA) or delta (SFA, IncSFA), in output order

  // Refuses k = 0, D = 0, k > D (kInvalidArgument) and an arena too small (kOutOfMemory).
  static Result<Projection> allocate(Arena& arena, uint32_t input_dim, uint32_t output_dim);
  // Bytes allocate() may take from an arena (worst case, alignment included).
  static size_t arena_bytes(uint32_t input_dim, uint32_t output_dim);

  // True when the spans hold D, k x D and k elements (what allocate() and load_projection()
  // give). O(1): the per-call functions below check it, the rest was checked when the
  // projection was allocated or loaded.
  bool valid() const {
    return input_dim != 0 && output_dim != 0 && mean.data() && matrix.data() && values.data() &&
           mean.size() >= input_dim && matrix.size() >= static_cast<size_t>(output_dim) * input_dim &&
           values.size() >= output_dim;
  }

  // y[k] = W (x - mean). No heap, O(k D). Does nothing (y untouched) for a null x or y or a
  // projection that is not valid(): the hot path returns no Status, so check valid() once.
  void apply(const float* x, float* y) const;
  // `rows` rows of x (D each) to rows of y (k each); the same refusals as apply().
  void apply_rows(const float* x, size_t rows, float* y) const;
};

// Blob: records "meta" (u32[4]: method, D, k, 0), "mean" f32[D], "matrix" f32[k, D],
// "values" f64[k].
size_t projection_blob_bytes(uint32_t input_dim, uint32_t output_dim);
// kInvalidArgument for a projection whose spans disagree with D and k; kOutOfMemory when `out`
// is smaller than projection_blob_bytes().
Result<size_t> save_projection(const Projection& p, Span<uint8_t> out);
// Reads D and k from a blob (to size the storage before load_projection()); null outputs are
// refused (kInvalidArgument).
Status peek_projection(const BlobReader& reader, uint32_t* input_dim, uint32_t* output_dim,
                       ProjectionMethod* method);
// `p` must be allocated with the blob's D and k (kShapeMismatch otherwise, kOutOfMemory for
// spans smaller than D and k say). A refused load leaves `p` untouched: a blob with NaN/Inf
// weights or values is refused (kCorrupt) before anything is copied into `p`.
Status load_projection(const BlobReader& reader, Projection& p);

// Fixed-point apply for the controller: weights in Q15 with one float scale per output row,
// the centred input quantised per call to Q15 with a dynamic scale (max |x - mean|), int64
// accumulation (no overflow for any D < 2^33). Error per output r is bounded by
//   |y_q - y_f| <= s_x/2 * |W_r|_1 + s_w[r]/2 * |x - mean|_1 + D * s_w[r] * s_x / 4
// (plus float rounding), which error_bound() returns for a given input.
class QuantizedProjection {
 public:
  static size_t arena_bytes(uint32_t input_dim, uint32_t output_dim);
  // Quantises `p` into memory from `arena` (the float projection stays valid and is used
  // for the mean). Scratch for apply() is allocated here too. Refuses a projection that is
  // not valid() (kInvalidArgument), NaN/Inf weights or mean (kNumerical) and an arena too
  // small (kOutOfMemory), leaving this object as it was.
  Status init(const Projection& p, Arena& arena);
  // y[k] from x[D]; no heap. Does nothing (y untouched) before a successful init() or for a
  // null x or y: the dimensions were checked once by init().
  void apply(const float* x, float* y) const;
  // The analytic bound above for input x, per output (k values into bound); the same refusals.
  void error_bound(const float* x, float* bound) const;
  uint32_t input_dim() const { return d_; }
  uint32_t output_dim() const { return k_; }

 private:
  uint32_t d_ = 0;
  uint32_t k_ = 0;
  const float* mean_ = nullptr;
  int16_t* wq_ = nullptr;     // [k x D]
  float* wscale_ = nullptr;   // [k]
  float* wl1_ = nullptr;      // [k] |W_r|_1 of the float weights
  float* centred_ = nullptr;  // [D] scratch
  int16_t* xq_ = nullptr;     // [D] scratch
};

}  // namespace features
}  // namespace sf
