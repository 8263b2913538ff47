// Projection apply (float and Q15) and its blob format.
#include "slowfeat/features/projection.h"

#include <cmath>
#include <cstring>
#include <initializer_list>

#include <Eigen/Core>

namespace sf {
namespace features {

const char* projection_method_name(ProjectionMethod m) {
  switch (m) {
    case ProjectionMethod::kPca: return "pca";
    case ProjectionMethod::kSfa: return "sfa";
    case ProjectionMethod::kIncSfa: return "incsfa";
  }
  return "unknown";
}

size_t Projection::arena_bytes(uint32_t input_dim, uint32_t output_dim) {
  const size_t d = input_dim, k = output_dim;
  return Arena::worst_case_bytes(d * sizeof(float)) + Arena::worst_case_bytes(k * d * sizeof(float)) +
         Arena::worst_case_bytes(k * sizeof(double));
}

Result<Projection> Projection::allocate(Arena& arena, uint32_t input_dim, uint32_t output_dim) {
  if (input_dim == 0 || output_dim == 0 || output_dim > input_dim)
    return Status(StatusCode::kInvalidArgument, "projection: need 0 < k <= D");
  if (static_cast<uint64_t>(input_dim) * output_dim > static_cast<uint64_t>(static_cast<size_t>(-1) / sizeof(float)))
    return Status(StatusCode::kOutOfMemory, "projection: k x D does not fit the address space");
  Projection p;
  p.input_dim = input_dim;
  p.output_dim = output_dim;
  p.mean = arena.allocate_array<float>(input_dim);
  p.matrix = arena.allocate_array<float>(static_cast<size_t>(input_dim) * output_dim);
  p.values = arena.allocate_array<double>(output_dim);
  if (p.mean.empty() || p.matrix.empty() || p.values.empty())
    return Status(StatusCode::kOutOfMemory, "projection: arena too small");
  return p;
}

void Projection::apply(const float* x, float* y) const {
  if (x == nullptr || y == nullptr || !valid()) return;
  // Centre first: W(x - mean) keeps the precision of small deviations from a large mean.
  // Eigen's vectorised reduction over fixed views: no temporaries, no heap.
  using CMap = Eigen::Map<const Eigen::ArrayXf>;
  const CMap xa(x, input_dim), ma(mean.data(), input_dim);
  for (uint32_t r = 0; r < output_dim; ++r) {
    const CMap w(matrix.data() + static_cast<size_t>(r) * input_dim, input_dim);
    y[r] = (w * (xa - ma)).sum();
  }
}

void Projection::apply_rows(const float* x, size_t rows, float* y) const {
  if (x == nullptr || y == nullptr || !valid()) return;
  for (size_t i = 0; i < rows; ++i) apply(x + i * input_dim, y + i * output_dim);
}

size_t projection_blob_bytes(uint32_t input_dim, uint32_t output_dim) {
  const size_t d = input_dim, k = output_dim;
  return blob_bytes_for(blob_record_bytes(4 * sizeof(uint32_t)) + blob_record_bytes(d * sizeof(float)) +
                        blob_record_bytes(k * d * sizeof(float)) + blob_record_bytes(k * sizeof(double)));
}

Result<size_t> save_projection(const Projection& p, Span<uint8_t> out) {
  if (!p.valid() || p.mean.size() != p.input_dim ||
      p.matrix.size() != static_cast<size_t>(p.input_dim) * p.output_dim || p.values.size() != p.output_dim)
    return Status(StatusCode::kInvalidArgument, "projection: inconsistent shapes");
  const uint32_t meta[4] = {static_cast<uint32_t>(p.method), p.input_dim, p.output_dim, 0u};
  BlobWriter w(out, kProjectionBlobKind);
  (void)w.add("meta", DType::kU32, Shape(4), meta);
  (void)w.add("mean", DType::kF32, Shape(p.input_dim), p.mean.data());
  (void)w.add("matrix", DType::kF32, Shape(p.output_dim, p.input_dim), p.matrix.data());
  (void)w.add("values", DType::kF64, Shape(p.output_dim), p.values.data());
  return w.finish();
}

Status peek_projection(const BlobReader& reader, uint32_t* input_dim, uint32_t* output_dim,
                       ProjectionMethod* method) {
  if (input_dim == nullptr || output_dim == nullptr || method == nullptr)
    return Status(StatusCode::kInvalidArgument, "projection: null output of peek_projection");
  uint32_t meta[4];
  SF_RETURN_IF_ERROR(reader.read("meta", DType::kU32, Shape(4), meta));
  if (meta[0] < 1 || meta[0] > 3) return Status(StatusCode::kCorrupt, "projection: unknown method");
  if (meta[1] == 0 || meta[2] == 0 || meta[2] > meta[1])
    return Status(StatusCode::kCorrupt, "projection: bad dimensions in meta");
  // Callers size their storage from D and k before load_projection(): the records must back
  // them, or a damaged meta (CRC fixed up) would have them allocate for dimensions the blob
  // does not hold (up to 2^64 floats).
  const char* const names[3] = {"mean", "matrix", "values"};
  const Shape shapes[3] = {Shape(meta[1]), Shape(meta[2], meta[1]), Shape(meta[2])};
  const DType dtypes[3] = {DType::kF32, DType::kF32, DType::kF64};
  for (int i = 0; i < 3; ++i) {
    const Result<BlobTensor> t = reader.find(names[i]);
    SF_RETURN_IF_ERROR(t.status());
    if (t.value().dtype != dtypes[i] || t.value().shape != shapes[i])
      return Status(StatusCode::kCorrupt, "projection: a record disagrees with the dimensions in meta");
  }
  *method = static_cast<ProjectionMethod>(meta[0]);
  *input_dim = meta[1];
  *output_dim = meta[2];
  return Status::ok();
}

Status load_projection(const BlobReader& reader, Projection& p) {
  uint32_t d = 0, k = 0;
  ProjectionMethod m = ProjectionMethod::kPca;
  SF_RETURN_IF_ERROR(peek_projection(reader, &d, &k, &m));
  if (d != p.input_dim || k != p.output_dim)
    return Status(StatusCode::kShapeMismatch, "projection: blob dims differ from the storage");
  if (!p.valid()) return Status(StatusCode::kOutOfMemory, "projection: storage spans smaller than D and k say");
  // Validate in place (the reader's views) before copying, so a refusal leaves `p` as it was.
  const Result<BlobTensor> mean = reader.find("mean");
  const Result<BlobTensor> matrix = reader.find("matrix");
  const Result<BlobTensor> values = reader.find("values");
  for (const Result<BlobTensor>* t : {&mean, &matrix, &values})
    if (!t->is_ok()) return t->status();
  if (mean.value().dtype != DType::kF32 || mean.value().shape != Shape(d) || matrix.value().dtype != DType::kF32 ||
      matrix.value().shape != Shape(k, d) || values.value().dtype != DType::kF64 || values.value().shape != Shape(k))
    return Status(StatusCode::kShapeMismatch, "projection: blob tensors have other dtypes or shapes than meta says");
  for (const BlobTensor* t : {&mean.value(), &matrix.value()})
    for (size_t i = 0; i + 4 <= t->data_bytes; i += 4) {
      float f;
      std::memcpy(&f, t->data + i, 4);
      if (!std::isfinite(f)) return Status(StatusCode::kCorrupt, "projection: non-finite mean or weight");
    }
  for (size_t i = 0; i + 8 <= values.value().data_bytes; i += 8) {
    double v;
    std::memcpy(&v, values.value().data + i, 8);
    if (!std::isfinite(v)) return Status(StatusCode::kCorrupt, "projection: non-finite value");
  }
  SF_RETURN_IF_ERROR(reader.read("mean", DType::kF32, Shape(d), p.mean.data()));
  SF_RETURN_IF_ERROR(reader.read("matrix", DType::kF32, Shape(k, d), p.matrix.data()));
  SF_RETURN_IF_ERROR(reader.read("values", DType::kF64, Shape(k), p.values.data()));
  p.method = m;
  return Status::ok();
}

size_t QuantizedProjection::arena_bytes(uint32_t input_dim, uint32_t output_dim) {
  const size_t d = input_dim, k = output_dim;
  return Arena::worst_case_bytes(k * d * sizeof(int16_t)) + 2 * Arena::worst_case_bytes(k * sizeof(float)) +
         Arena::worst_case_bytes(d * sizeof(float)) + Arena::worst_case_bytes(d * sizeof(int16_t));
}

Status QuantizedProjection::init(const Projection& p, Arena& arena) {
  if (!p.valid()) return Status(StatusCode::kInvalidArgument, "qprojection: projection storage empty or smaller than D, k");
  const size_t n = static_cast<size_t>(p.input_dim) * p.output_dim;
  for (size_t i = 0; i < n; ++i)
    if (!std::isfinite(p.matrix[i])) return Status(StatusCode::kNumerical, "qprojection: NaN or Inf weight");
  for (uint32_t i = 0; i < p.input_dim; ++i)
    if (!std::isfinite(p.mean[i])) return Status(StatusCode::kNumerical, "qprojection: NaN or Inf in the mean");
  const uint32_t d = p.input_dim, k = p.output_dim;
  Span<int16_t> wq = arena.allocate_array<int16_t>(n);
  Span<float> ws = arena.allocate_array<float>(k);
  Span<float> wl1 = arena.allocate_array<float>(k);
  Span<float> cen = arena.allocate_array<float>(d);
  Span<int16_t> xq = arena.allocate_array<int16_t>(d);
  if (wq.empty() || ws.empty() || wl1.empty() || cen.empty() || xq.empty())
    return Status(StatusCode::kOutOfMemory, "qprojection: arena too small");
  d_ = d;
  k_ = k;
  mean_ = p.mean.data();
  wq_ = wq.data();
  wscale_ = ws.data();
  wl1_ = wl1.data();
  centred_ = cen.data();
  xq_ = xq.data();
  for (uint32_t r = 0; r < k_; ++r) {
    const float* w = p.matrix.data() + static_cast<size_t>(r) * d_;
    float maxabs = 0, l1 = 0;
    for (uint32_t c = 0; c < d_; ++c) {
      maxabs = std::fabs(w[c]) > maxabs ? std::fabs(w[c]) : maxabs;
      l1 += std::fabs(w[c]);
    }
    // Symmetric per-row scale: the largest weight maps to +-32767.
    const float scale = maxabs > 0 ? maxabs / 32767.0f : 1.0f;
    wscale_[r] = scale;
    wl1_[r] = l1;
    for (uint32_t c = 0; c < d_; ++c) {
      const long q = std::lround(w[c] / scale);
      wq_[static_cast<size_t>(r) * d_ + c] = static_cast<int16_t>(q > 32767 ? 32767 : (q < -32767 ? -32767 : q));
    }
  }
  return Status::ok();
}

void QuantizedProjection::apply(const float* x, float* y) const {
  if (x == nullptr || y == nullptr || wq_ == nullptr) return;
  float maxabs = 0;
  for (uint32_t c = 0; c < d_; ++c) {
    centred_[c] = x[c] - mean_[c];
    const float a = std::fabs(centred_[c]);
    maxabs = a > maxabs ? a : maxabs;
  }
  const float sx = maxabs > 0 ? maxabs / 32767.0f : 1.0f;
  const float inv = 1.0f / sx;
  for (uint32_t c = 0; c < d_; ++c) {
    const long q = std::lround(centred_[c] * inv);
    xq_[c] = static_cast<int16_t>(q > 32767 ? 32767 : (q < -32767 ? -32767 : q));
  }
  for (uint32_t r = 0; r < k_; ++r) {
    const int16_t* w = wq_ + static_cast<size_t>(r) * d_;
    // 16x16-bit products summed in 64 bits (SMLALD on the M7).
    int64_t acc = 0;
    for (uint32_t c = 0; c < d_; ++c) acc += static_cast<int32_t>(w[c]) * static_cast<int32_t>(xq_[c]);
    y[r] = static_cast<float>(static_cast<double>(acc) * static_cast<double>(wscale_[r]) * static_cast<double>(sx));
  }
}

void QuantizedProjection::error_bound(const float* x, float* bound) const {
  if (x == nullptr || bound == nullptr || wq_ == nullptr) return;
  float maxabs = 0, l1 = 0;
  for (uint32_t c = 0; c < d_; ++c) {
    const float a = std::fabs(x[c] - mean_[c]);
    maxabs = a > maxabs ? a : maxabs;
    l1 += a;
  }
  const float sx = maxabs > 0 ? maxabs / 32767.0f : 1.0f;
  for (uint32_t r = 0; r < k_; ++r)
    bound[r] = 0.5f * sx * wl1_[r] + 0.5f * wscale_[r] * l1 + 0.25f * static_cast<float>(d_) * wscale_[r] * sx;
}

}  // namespace features
}  // namespace sf
