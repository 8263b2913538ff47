#include "slowfeat/host/feature_fit.h"

#include <cmath>
#include <stdexcept>

#include "slowfeat/core/arena.h"
#include "slowfeat/core/blob.h"
#include "slowfeat/core/rng.h"
#include "slowfeat/features/moments.h"
#include "slowfeat/host/files.h"

namespace sf {
namespace host {

void check_status(const Status& s, const std::string& what) {
  if (s.is_ok()) return;
  const std::string message = what + ": " + s.message() + " (" + status_code_name(s.code()) + ")";
  if (s.code() == StatusCode::kInvalidArgument || s.code() == StatusCode::kShapeMismatch)
    throw std::invalid_argument(message);
  throw std::runtime_error(message);
}

OwnedProjection::OwnedProjection(uint32_t input_dim, uint32_t output_dim)
    : memory(features::Projection::arena_bytes(input_dim, output_dim)) {
  Arena arena(memory.data(), memory.size());
  Result<features::Projection> p = features::Projection::allocate(arena, input_dim, output_dim);
  check_status(p.status(), "projection");
  proj = p.value();
}

void check_trajectory_lengths(const std::vector<size_t>& lengths, size_t rows, const std::string& what) {
  if (lengths.empty()) throw std::invalid_argument(what + ": no trajectory lengths");
  size_t total = 0;
  for (size_t i = 0; i < lengths.size(); ++i) {
    if (lengths[i] < 1)
      throw std::invalid_argument(what + ": trajectory " + std::to_string(i) + " has length " +
                               std::to_string(lengths[i]) + " (must be >= 1)");
    total += lengths[i];
  }
  if (total != rows)
    throw std::invalid_argument(what + ": lengths sum to " + std::to_string(total) + " but the input has " +
                             std::to_string(rows) + " rows");
}

void check_finite(const float* x, size_t rows, size_t cols, const std::string& what) {
  for (size_t i = 0; i < rows * cols; ++i) {
    if (!std::isfinite(x[i]))
      throw std::invalid_argument(what + ": non-finite value at row " + std::to_string(i / cols) + ", column " +
                               std::to_string(i % cols));
  }
}

OwnedProjection fit_exact(features::ProjectionMethod method, const float* x, uint32_t dim,
                          const std::vector<size_t>& lengths, const features::FitOptions& options,
                          features::FitReport* report, const std::string& what) {
  if (method != features::ProjectionMethod::kPca && method != features::ProjectionMethod::kSfa)
    throw std::invalid_argument(what + ": the method must be pca or sfa");
  if (options.k == 0 || options.k > dim)
    throw std::invalid_argument(what + ": k = " + std::to_string(options.k) +
                                " must be between 1 and the input dimension " + std::to_string(dim));
  OwnedProjection out(dim, options.k);
  std::vector<double> storage(features::MomentsAccumulator::storage_doubles(dim));
  features::MomentsAccumulator m;
  const bool sfa = method == features::ProjectionMethod::kSfa;
  check_status(m.init(Span<double>(storage.data(), storage.size()), dim, /*derivatives=*/sfa), what);
  size_t start = 0;
  for (size_t len : lengths) {
    check_status(m.add_block(x + start * dim, len, dim), what);
    m.end_trajectory();
    start += len;
  }
  const Status s = sfa ? features::fit_sfa(m, options, out.proj, report) : features::fit_pca(m, options, out.proj, report);
  check_status(s, what);
  return out;
}

IncSfaLearner::IncSfaLearner(const features::IncSfaParams& params, uint64_t seed, const std::string& what)
    : memory_(features::IncSfa::arena_bytes(params)) {
  Arena arena(memory_.data(), memory_.size());
  Pcg32 rng(seed);
  check_status(inc_.init(params, arena, rng), what);
}

void IncSfaLearner::update_rows(const float* x, size_t rows) {
  const uint32_t d = inc_.params().input_dim;
  check_finite(x, rows, d, "incsfa update");
  for (size_t t = 0; t < rows; ++t) check_status(inc_.update(x + t * d), "incsfa update");
}

void IncSfaLearner::update_trajectories(const float* x, const std::vector<size_t>& lengths) {
  size_t rows = 0;
  for (size_t len : lengths) rows += len;
  const uint32_t d = inc_.params().input_dim;
  check_finite(x, rows, d, "incsfa update");
  size_t start = 0;
  for (size_t len : lengths) {
    for (size_t t = 0; t < len; ++t) check_status(inc_.update(x + (start + t) * d), "incsfa update");
    inc_.end_trajectory();
    start += len;
  }
}

OwnedProjection IncSfaLearner::projection() const {
  OwnedProjection out(inc_.params().input_dim, inc_.params().output_dim);
  check_status(inc_.export_projection(out.proj), "incsfa export");
  return out;
}

std::vector<uint8_t> projection_blob(const features::Projection& p) {
  std::vector<uint8_t> blob(features::projection_blob_bytes(p.input_dim, p.output_dim));
  const Result<size_t> n = features::save_projection(p, Span<uint8_t>(blob.data(), blob.size()));
  check_status(n.status(), "saving the projection");
  blob.resize(n.value());
  return blob;
}

OwnedProjection projection_from_blob(const uint8_t* data, size_t size, const std::string& what) {
  const Result<BlobReader> reader = BlobReader::open(Span<const uint8_t>(data, size), features::kProjectionBlobKind);
  check_status(reader.status(), what);
  uint32_t d = 0, k = 0;
  features::ProjectionMethod method = features::ProjectionMethod::kPca;
  check_status(features::peek_projection(reader.value(), &d, &k, &method), what);
  OwnedProjection out(d, k);
  check_status(features::load_projection(reader.value(), out.proj), what);
  return out;
}

void write_projection_file(const std::string& path, const features::Projection& p) {
  const std::vector<uint8_t> blob = projection_blob(p);
  write_file_atomic(path, blob.data(), blob.size());
}

OwnedProjection read_projection_file(const std::string& path) {
  const std::vector<uint8_t> bytes = read_file(path);
  return projection_from_blob(bytes.data(), bytes.size(), path);
}

}  // namespace host
}  // namespace sf
