#include "slowfeat/experiment/source_features.h"

#include <filesystem>
#include <stdexcept>

#include "slowfeat/core/blob.h"
#include "slowfeat/host/files.h"
#include "slowfeat/host/net_io.h"

namespace sf {
namespace experiment {

features::Projection read_projection(const std::string& path, std::vector<uint8_t>* memory) {
  const std::string file = std::filesystem::is_directory(path) ? path + "/projection.sfb" : path;
  const std::vector<uint8_t> bytes = host::read_file(file);
  const Result<BlobReader> r = BlobReader::open(Span<const uint8_t>(bytes.data(), bytes.size()), features::kProjectionBlobKind);
  if (!r.is_ok()) throw std::runtime_error(file + ": not a projection (" + r.status().message() + ")");
  uint32_t d = 0, k = 0;
  features::ProjectionMethod method;
  Status st = features::peek_projection(r.value(), &d, &k, &method);
  if (!st.is_ok()) throw std::runtime_error(file + ": " + st.message());
  memory->assign(features::Projection::arena_bytes(d, k), 0);
  Arena arena(memory->data(), memory->size());
  Result<features::Projection> p = features::Projection::allocate(arena, d, k);
  if (!p.is_ok()) throw std::runtime_error(file + ": " + p.status().message());
  st = features::load_projection(r.value(), p.value());
  if (!st.is_ok()) throw std::runtime_error(file + ": " + st.message());
  return p.value();
}

SourceFeatures::SourceFeatures(const std::string& source_model_path, const std::string& projection_path,
                               uint32_t max_batch)
    : max_batch_(max_batch) {
  host::CnnModel m = host::read_cnn_model(source_model_path);
  if (m.shape.extra != 0)
    throw std::runtime_error(source_model_path + ": the source network takes transfer features itself (extra = " +
                             std::to_string(m.shape.extra) + "); transfer from a network without them");
  shape_ = m.shape;
  params_ = std::move(m.params);
  k_ = shape_.hidden;
  if (!projection_path.empty()) {
    projection_ = read_projection(projection_path, &projection_memory_);
    if (projection_.input_dim != shape_.hidden)
      throw std::runtime_error(projection_path + ": projection of " + std::to_string(projection_.input_dim) +
                               "-d inputs for a source network with " + std::to_string(shape_.hidden) + " hidden units");
    k_ = projection_.output_dim;
    has_projection_ = true;
  }
  ws_memory_.resize(nn::CnnWorkspace::arena_bytes(shape_, max_batch_, false));
  Arena arena(ws_memory_.data(), ws_memory_.size());
  const Status st = ws_.init(shape_, max_batch_, false, arena);
  if (!st.is_ok()) throw std::runtime_error(std::string("source network workspace: ") + st.message());
  hidden_.resize(static_cast<size_t>(max_batch_) * shape_.hidden);
}

SourceFeatures::~SourceFeatures() = default;

void SourceFeatures::compute(const uint8_t* const* frames, uint32_t n, float* out) {
  if (n > max_batch_) throw std::invalid_argument("SourceFeatures::compute: batch above max_batch");
  nn::cnn_load_frames(shape_, frames, n, ws_.x0);
  nn::cnn_forward(shape_, params_.data(), n, nullptr, ws_);
  const uint32_t h = shape_.hidden, stride = shape_.head_in();
  for (uint32_t i = 0; i < n; ++i)
    std::copy(ws_.z + static_cast<size_t>(i) * stride, ws_.z + static_cast<size_t>(i) * stride + h,
              hidden_.data() + static_cast<size_t>(i) * h);
  if (!has_projection_) {
    std::copy(hidden_.data(), hidden_.data() + static_cast<size_t>(n) * h, out);
    return;
  }
  // The heap-free row loop for every n, so that the trainer (one frame per step) and the
  // evaluator (batches) project identically.
  projection_.apply_rows(hidden_.data(), n, out);
}

}  // namespace experiment
}  // namespace sf
