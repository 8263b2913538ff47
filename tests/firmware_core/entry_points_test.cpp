// Bad arguments for every public firmware_core entry point (issue 11, controller side). Each
// row of kCases calls one entry point with wrong shapes, null buffers, spans or arenas that
// are too small, out-of-range scales or NaN configs, or on an object that was never
// initialised, and expects the documented Status and outputs left untouched (the sentinel
// values below). Runs in the host and host-asan presets: ASan/UBSan turn any out-of-bounds
// access a refusal misses into a failure.
//
// MAINTAINERS: a new public function needs a row in kCases (or, if it cannot fail, a row in
// kCannotFail with the reason; kPendingOtherBranches only shrinks). The test firmware_core.entry_points_listed
// (tools/check_entry_point_cases.sh) lists every function libfirmware_core.a defines in the
// sf namespace (nm) and fails when one of them is named in neither table, so a function
// without a case is noticed in CI. Header-only functions (inline, templates) do not show up
// in nm: give them a row by hand (fit_pca_fixed, ... below).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <vector>

#include "slowfeat/core/arena.h"
#include "slowfeat/core/blob.h"
#include "slowfeat/core/crc32.h"
#include "slowfeat/core/rng.h"
#include "slowfeat/core/span.h"
#include "slowfeat/core/status.h"
#include "slowfeat/features/batch.h"
#include "slowfeat/features/batch_fixed.h"
#include "slowfeat/features/incsfa.h"
#include "slowfeat/features/jacobi.h"
#include "slowfeat/features/moments.h"
#include "slowfeat/features/projection.h"
#include "slowfeat/nn/cnn.h"
#include "slowfeat/nn/cnn_shape.h"
#include "slowfeat/nn/gemm.h"
#include "slowfeat/nn/layers.h"
#include "slowfeat/nn/linear_adam.h"
#include "slowfeat/nn/optim.h"
#include "slowfeat/nn/parallel.h"
#include "slowfeat/rl/dqn.h"
#include "slowfeat/rl/replay.h"
#include "slowfeat/rl/feature_dqn.h"
#include "slowfeat/rl/slow_feature_learner.h"
#include "slowfeat/rl/hil_wire.h"

namespace {

using sf::Status;
using sf::StatusCode;

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr float kInf = std::numeric_limits<float>::infinity();
// Outputs are pre-filled with these; a refusal must leave them as they are.
constexpr float kSentinel = -12345.0f;
constexpr uint8_t kSentinelByte = 0xA5;

#define EXPECT_STATUS(expr, expected_code)                                           \
  do {                                                                               \
    const ::sf::Status sf_s_ = (expr);                                               \
    EXPECT_EQ(sf_s_.code(), (expected_code)) << #expr << ": " << sf_s_.message();   \
    EXPECT_NE(std::strlen(sf_s_.message()), 0u) << #expr << ": a refusal must say why"; \
  } while (0)

bool all_equal(const float* p, size_t n, float v) {
  for (size_t i = 0; i < n; ++i)
    if (!(p[i] == v)) return false;
  return true;
}
bool all_equal(const uint8_t* p, size_t n, uint8_t v) {
  for (size_t i = 0; i < n; ++i)
    if (p[i] != v) return false;
  return true;
}

// A valid two-record blob (kind "test") for the reader cases.
std::vector<uint8_t> small_blob() {
  std::vector<uint8_t> buf(512);
  const float w[4] = {1, 2, 3, 4};
  sf::BlobWriter writer(sf::Span<uint8_t>(buf.data(), buf.size()), "test");
  EXPECT_TRUE(writer.add("w", sf::DType::kF32, sf::Shape(2, 2), w).is_ok());
  EXPECT_TRUE(writer.add("empty", sf::DType::kF32, sf::Shape(0), nullptr).is_ok());
  const sf::Result<size_t> n = writer.finish();
  EXPECT_TRUE(n.is_ok());
  buf.resize(n.is_ok() ? n.value() : 0);
  return buf;
}

// ---------------------------------------------------------------------------------- core

void arena_ctor() {
  sf::Arena null_arena(nullptr, 4096);  // null memory: capacity 0, never hands out memory
  EXPECT_EQ(null_arena.capacity(), 0u);
  EXPECT_EQ(null_arena.allocate(1, 1), nullptr);
  EXPECT_TRUE(null_arena.failed());
}

void arena_allocate() {
  alignas(64) uint8_t memory[128];
  sf::Arena arena(memory, sizeof(memory));
  EXPECT_EQ(arena.allocate(8, 3), nullptr);  // alignment not a power of two
  EXPECT_EQ(arena.allocate(8, 0), nullptr);
  EXPECT_EQ(arena.allocate(129, 1), nullptr);  // larger than the arena
  EXPECT_EQ(arena.allocate(static_cast<size_t>(-1), 1), nullptr);
  EXPECT_TRUE(arena.failed());
  EXPECT_EQ(arena.used(), 0u);
}

void arena_allocate_array() {
  alignas(64) uint8_t memory[128];
  sf::Arena arena(memory, sizeof(memory));
  // count * sizeof(double) wraps around size_t: must fail, not return a tiny block.
  const size_t wraps = static_cast<size_t>(-1) / sizeof(double) + 2;
  EXPECT_TRUE(arena.allocate_array<double>(wraps).empty());
  EXPECT_TRUE(arena.allocate_array<float>(33).empty());
  EXPECT_TRUE(arena.failed());
  EXPECT_EQ(arena.used(), 0u);
}

void arena_rewind() {
  alignas(64) uint8_t memory[128];
  sf::Arena arena(memory, sizeof(memory));
  ASSERT_NE(arena.allocate(16, 1), nullptr);
  arena.rewind(100);  // a mark above the fill level is ignored, not trusted
  EXPECT_EQ(arena.used(), 16u);
}

void status_code_name() {
  EXPECT_STREQ(sf::status_code_name(static_cast<StatusCode>(250)), "unknown");
  EXPECT_STREQ(sf::status_code_name(StatusCode::kCorrupt), "corrupt");
}

void crc32_update() {
  EXPECT_EQ(sf::crc32_update(0x1234u, nullptr, 1000), 0x1234u);  // null adds no bytes
}

void dtype_size() { EXPECT_EQ(sf::dtype_size(static_cast<sf::DType>(0)), 0u); }
void dtype_name() { EXPECT_STREQ(sf::dtype_name(static_cast<sf::DType>(77)), "unknown"); }

void blob_writer_ctor() {
  // A null buffer, a buffer smaller than a header, a kind over 15 characters: finish() says so.
  uint8_t small[8];
  std::memset(small, kSentinelByte, sizeof(small));
  {
    sf::BlobWriter w(sf::Span<uint8_t>(nullptr, 4096), "test");
    EXPECT_STATUS(w.finish().status(), StatusCode::kOutOfMemory);
  }
  {
    sf::BlobWriter w(sf::Span<uint8_t>(small, sizeof(small)), "test");
    EXPECT_STATUS(w.finish().status(), StatusCode::kOutOfMemory);
  }
  {
    uint8_t buf[256];
    std::memset(buf, kSentinelByte, sizeof(buf));
    sf::BlobWriter w(sf::Span<uint8_t>(buf, sizeof(buf)), "a-kind-of-sixteen");
    EXPECT_STATUS(w.finish().status(), StatusCode::kInvalidArgument);
    EXPECT_TRUE(all_equal(buf, sizeof(buf), kSentinelByte));
  }
  EXPECT_TRUE(all_equal(small, sizeof(small), kSentinelByte));
}

void blob_writer_add() {
  uint8_t buf[256];
  const float w[4] = {1, 2, 3, 4};
  sf::BlobWriter writer(sf::Span<uint8_t>(buf, sizeof(buf)), "test");
  EXPECT_STATUS(writer.add(nullptr, sf::DType::kF32, sf::Shape(4), w), StatusCode::kInvalidArgument);
  sf::BlobWriter w2(sf::Span<uint8_t>(buf, sizeof(buf)), "test");
  EXPECT_STATUS(w2.add("x", sf::DType::kF32, sf::Shape(4), nullptr), StatusCode::kInvalidArgument);
  sf::BlobWriter w3(sf::Span<uint8_t>(buf, sizeof(buf)), "test");
  EXPECT_STATUS(w3.add("x", static_cast<sf::DType>(0), sf::Shape(4), w), StatusCode::kInvalidArgument);
  sf::BlobWriter w4(sf::Span<uint8_t>(buf, sizeof(buf)), "test");
  sf::Shape bad_rank(4);
  bad_rank.rank = 5;
  EXPECT_STATUS(w4.add("x", sf::DType::kF32, bad_rank, w), StatusCode::kInvalidArgument);
  sf::BlobWriter w5(sf::Span<uint8_t>(buf, sizeof(buf)), "test");
  EXPECT_STATUS(w5.add("a-name-that-is-much-longer-than-39-characters", sf::DType::kF32, sf::Shape(4), w),
                StatusCode::kInvalidArgument);
  // Too big for the buffer: refused before a byte of the record is written.
  uint8_t tight[96];
  std::memset(tight, kSentinelByte, sizeof(tight));
  sf::BlobWriter w6(sf::Span<uint8_t>(tight, sizeof(tight)), "test");
  EXPECT_STATUS(w6.add("x", sf::DType::kF32, sf::Shape(4), w), StatusCode::kOutOfMemory);
  EXPECT_TRUE(all_equal(tight + sf::kBlobHeaderBytes, sizeof(tight) - sf::kBlobHeaderBytes, kSentinelByte));
}

void blob_writer_finish() {
  // The first error of add() is what finish() returns, and no size is reported.
  uint8_t buf[256];
  sf::BlobWriter writer(sf::Span<uint8_t>(buf, sizeof(buf)), "test");
  (void)writer.add("", sf::DType::kF32, sf::Shape(1), buf);
  const sf::Result<size_t> r = writer.finish();
  EXPECT_STATUS(r.status(), StatusCode::kInvalidArgument);
}

void blob_reader_open() {
  EXPECT_STATUS(sf::BlobReader::open(sf::Span<const uint8_t>(nullptr, 100), nullptr).status(), StatusCode::kTruncated);
  const std::vector<uint8_t> blob = small_blob();
  EXPECT_STATUS(sf::BlobReader::open(sf::Span<const uint8_t>(blob.data(), blob.size()), "other").status(),
                StatusCode::kWrongKind);
  EXPECT_STATUS(sf::BlobReader::open(sf::Span<const uint8_t>(blob.data(), blob.size() - 1), "test").status(),
                StatusCode::kTruncated);
}

void blob_reader_record() {
  const std::vector<uint8_t> blob = small_blob();
  const auto r = sf::BlobReader::open(sf::Span<const uint8_t>(blob.data(), blob.size()), "test");
  ASSERT_TRUE(r.is_ok());
  const sf::BlobTensor past = r.value().record(2);  // 2 records: index 2 is past the end
  EXPECT_STREQ(past.name, "");
  EXPECT_EQ(past.data, nullptr);
  const sf::BlobTensor none = sf::BlobReader().record(0);  // a reader that was never opened
  EXPECT_EQ(none.data, nullptr);
}

void blob_reader_find() {
  const std::vector<uint8_t> blob = small_blob();
  const auto r = sf::BlobReader::open(sf::Span<const uint8_t>(blob.data(), blob.size()), "test");
  ASSERT_TRUE(r.is_ok());
  EXPECT_STATUS(r.value().find(nullptr).status(), StatusCode::kInvalidArgument);
  EXPECT_STATUS(r.value().find("missing").status(), StatusCode::kNotFound);
  EXPECT_STATUS(sf::BlobReader().find("w").status(), StatusCode::kNotFound);
}

void blob_reader_read() {
  const std::vector<uint8_t> blob = small_blob();
  const auto r = sf::BlobReader::open(sf::Span<const uint8_t>(blob.data(), blob.size()), "test");
  ASSERT_TRUE(r.is_ok());
  float out[6];
  for (float& v : out) v = kSentinel;
  EXPECT_STATUS(r.value().read("w", sf::DType::kF32, sf::Shape(2, 3), out), StatusCode::kShapeMismatch);
  EXPECT_STATUS(r.value().read("w", sf::DType::kF32, sf::Shape(4), out), StatusCode::kShapeMismatch);
  EXPECT_STATUS(r.value().read("w", sf::DType::kF64, sf::Shape(2, 2), out), StatusCode::kShapeMismatch);
  EXPECT_STATUS(r.value().read("w", sf::DType::kF32, sf::Shape(2, 2), nullptr), StatusCode::kInvalidArgument);
  EXPECT_TRUE(all_equal(out, 6, kSentinel));
}

void pcg32_below() {
  sf::Pcg32 rng(1);
  EXPECT_EQ(rng.below(0), 0u);  // documented: an empty range gives 0, not a division by zero
}

void pcg32_set_state() {
  // An even increment (not a valid PCG stream) is made odd, so the generator keeps its period.
  sf::Pcg32 rng(1);
  sf::Pcg32State s = rng.state();
  s.increment = 2;
  rng.set_state(s);
  EXPECT_EQ(rng.state().increment % 2, 1u);
}

// ------------------------------------------------------------------------------ features

// D = 4 accumulator with 50 samples of one trajectory (storage owned by the caller).
struct Moments4 {
  double storage[sf::features::MomentsAccumulator::storage_doubles(4)];
  sf::features::MomentsAccumulator m;
  Moments4() {
    EXPECT_TRUE(m.init(sf::Span<double>(storage, sizeof(storage) / sizeof(double)), 4).is_ok());
    sf::Pcg32 rng(7);
    for (int t = 0; t < 50; ++t) {
      float x[4];
      for (float& v : x) v = rng.normal();
      EXPECT_TRUE(m.add(x).is_ok());
    }
  }
};

// A projection D = 4, k = 2 in caller memory, filled with sentinels.
struct Proj42 {
  float mean[4], matrix[8];
  double values[2];
  sf::features::Projection p;
  Proj42() {
    for (float& v : mean) v = kSentinel;
    for (float& v : matrix) v = kSentinel;
    for (double& v : values) v = kSentinel;
    p.input_dim = 4;
    p.output_dim = 2;
    p.mean = sf::Span<float>(mean, 4);
    p.matrix = sf::Span<float>(matrix, 8);
    p.values = sf::Span<double>(values, 2);
  }
  bool untouched() const {
    return all_equal(mean, 4, kSentinel) && all_equal(matrix, 8, kSentinel) && values[0] == kSentinel &&
           values[1] == kSentinel;
  }
};

void moments_init() {
  double storage[sf::features::MomentsAccumulator::storage_doubles(3)];
  sf::features::MomentsAccumulator m;
  EXPECT_STATUS(m.init(sf::Span<double>(storage, 10), 3), StatusCode::kOutOfMemory);
  EXPECT_STATUS(m.init(sf::Span<double>(storage, sizeof(storage) / sizeof(double)), 0), StatusCode::kInvalidArgument);
  EXPECT_STATUS(m.init(sf::Span<double>(nullptr, 1000), 3), StatusCode::kInvalidArgument);
  if (sizeof(size_t) == 4) {  // 2 D^2 doubles wrap a 32-bit size_t: refused, not a tiny storage
    EXPECT_STATUS(m.init(sf::Span<double>(storage, 10), 40000), StatusCode::kInvalidArgument);
  }
  EXPECT_EQ(m.dim(), 0u);  // still uninitialised
}

void moments_reset() {
  sf::features::MomentsAccumulator m;
  m.reset();  // before init: nothing to clear, no crash
  EXPECT_EQ(m.dim(), 0u);
}

void moments_add() {
  sf::features::MomentsAccumulator uninit;
  const float x[4] = {1, 2, 3, 4};
  EXPECT_STATUS(uninit.add(x), StatusCode::kInvalidArgument);
  Moments4 m;
  EXPECT_STATUS(m.m.add(static_cast<const float*>(nullptr)), StatusCode::kInvalidArgument);
  EXPECT_STATUS(m.m.add(static_cast<const double*>(nullptr)), StatusCode::kInvalidArgument);
  const float nan_x[4] = {1, kNaN, 3, 4};
  EXPECT_STATUS(m.m.add(nan_x), StatusCode::kNumerical);
  const double inf_x[4] = {1, 2, kInf, 4};
  EXPECT_STATUS(m.m.add(inf_x), StatusCode::kNumerical);
  EXPECT_EQ(m.m.count(), 50.0);
}

void moments_add_block() {
  Moments4 m;
  const float x[8] = {1, 2, 3, 4, 5, 6, 7, 8};
  EXPECT_STATUS(m.m.add_block(x, 2, 3), StatusCode::kInvalidArgument);  // stride < D
  EXPECT_STATUS(m.m.add_block(static_cast<const float*>(nullptr), 2, 4), StatusCode::kInvalidArgument);
  EXPECT_STATUS(m.m.add_block(static_cast<const double*>(nullptr), 2, 4), StatusCode::kInvalidArgument);
  const float bad[8] = {1, 2, 3, 4, 5, kNaN, 7, 8};
  EXPECT_STATUS(m.m.add_block(bad, 2, 4), StatusCode::kNumerical);
  EXPECT_EQ(m.m.count(), 50.0);
  sf::features::MomentsAccumulator uninit;
  EXPECT_STATUS(uninit.add_block(x, 2, 4), StatusCode::kInvalidArgument);
}

void moments_merge() {
  Moments4 a;
  double storage[sf::features::MomentsAccumulator::storage_doubles(3)];
  sf::features::MomentsAccumulator other;
  ASSERT_TRUE(other.init(sf::Span<double>(storage, sizeof(storage) / sizeof(double)), 3).is_ok());
  EXPECT_STATUS(a.m.merge(other), StatusCode::kShapeMismatch);
  sf::features::MomentsAccumulator uninit;
  EXPECT_STATUS(uninit.merge(a.m), StatusCode::kShapeMismatch);
  EXPECT_EQ(a.m.count(), 50.0);
}

void moments_covariance() {
  Moments4 m;
  double out[16];
  for (double& v : out) v = kSentinel;
  EXPECT_STATUS(m.m.covariance(sf::Span<double>(out, 15)), StatusCode::kOutOfMemory);
  EXPECT_STATUS(m.m.covariance(sf::Span<double>(nullptr, 16)), StatusCode::kOutOfMemory);
  sf::features::MomentsAccumulator uninit;
  EXPECT_STATUS(uninit.covariance(sf::Span<double>(out, 16)), StatusCode::kInvalidArgument);
  for (double v : out) EXPECT_EQ(v, kSentinel);
}

void moments_derivative_moment() {
  Moments4 m;
  double out[16];
  for (double& v : out) v = kSentinel;
  EXPECT_STATUS(m.m.derivative_moment(sf::Span<double>(out, 4)), StatusCode::kOutOfMemory);
  sf::features::MomentsAccumulator uninit;
  EXPECT_STATUS(uninit.derivative_moment(sf::Span<double>(out, 16)), StatusCode::kInvalidArgument);
  double storage[sf::features::MomentsAccumulator::storage_doubles(4)];
  sf::features::MomentsAccumulator no_deriv;
  ASSERT_TRUE(no_deriv.init(sf::Span<double>(storage, sizeof(storage) / sizeof(double)), 4, false).is_ok());
  EXPECT_STATUS(no_deriv.derivative_moment(sf::Span<double>(out, 16)), StatusCode::kInvalidArgument);
  for (double v : out) EXPECT_EQ(v, kSentinel);
}

// The fit checks shared by fit_pca, fit_sfa and their fixed-size twins.
template <typename Fit>
void fit_rejects(Fit fit) {
  Moments4 m;
  Proj42 out;
  sf::features::FitOptions opt;
  opt.k = 2;
  sf::features::MomentsAccumulator uninit;
  EXPECT_STATUS(fit(uninit, opt, out.p), StatusCode::kInvalidArgument);
  opt.k = 0;
  EXPECT_STATUS(fit(m.m, opt, out.p), StatusCode::kInvalidArgument);
  opt.k = 5;
  EXPECT_STATUS(fit(m.m, opt, out.p), StatusCode::kInvalidArgument);
  opt.k = 3;  // storage is for k = 2
  EXPECT_STATUS(fit(m.m, opt, out.p), StatusCode::kShapeMismatch);
  opt.k = 2;
  opt.rank_threshold = std::numeric_limits<double>::quiet_NaN();
  EXPECT_STATUS(fit(m.m, opt, out.p), StatusCode::kInvalidArgument);
  opt.rank_threshold = std::numeric_limits<double>::infinity();
  EXPECT_STATUS(fit(m.m, opt, out.p), StatusCode::kInvalidArgument);
  opt.rank_threshold = -1;
  EXPECT_STATUS(fit(m.m, opt, out.p), StatusCode::kInvalidArgument);
  opt.rank_threshold = 1e-10;
  out.p.matrix = sf::Span<float>(out.matrix, 7);  // D and k say 8 floats
  EXPECT_STATUS(fit(m.m, opt, out.p), StatusCode::kOutOfMemory);
  out.p.matrix = sf::Span<float>(nullptr, 8);
  EXPECT_STATUS(fit(m.m, opt, out.p), StatusCode::kOutOfMemory);
  EXPECT_TRUE(out.untouched());
}

void fit_pca() {
  fit_rejects([](const sf::features::MomentsAccumulator& m, const sf::features::FitOptions& o,
                 sf::features::Projection& p) { return sf::features::fit_pca(m, o, p, nullptr); });
}
void fit_sfa() {
  fit_rejects([](const sf::features::MomentsAccumulator& m, const sf::features::FitOptions& o,
                 sf::features::Projection& p) { return sf::features::fit_sfa(m, o, p, nullptr); });
}
sf::features::FixedWorkspace<4> g_fixed_ws;
void fit_pca_fixed() {
  fit_rejects([](const sf::features::MomentsAccumulator& m, const sf::features::FitOptions& o,
                 sf::features::Projection& p) { return sf::features::fit_pca_fixed<4>(m, o, g_fixed_ws, p, nullptr); });
  // D of the workspace differs from the accumulator's.
  Moments4 m;
  Proj42 out;
  sf::features::FitOptions opt;
  opt.k = 2;
  static sf::features::FixedWorkspace<5> ws5;
  EXPECT_STATUS(sf::features::fit_pca_fixed<5>(m.m, opt, ws5, out.p, nullptr), StatusCode::kShapeMismatch);
  EXPECT_TRUE(out.untouched());
}
void fit_sfa_fixed() {
  fit_rejects([](const sf::features::MomentsAccumulator& m, const sf::features::FitOptions& o,
                 sf::features::Projection& p) { return sf::features::fit_sfa_fixed<4>(m, o, g_fixed_ws, p, nullptr); });
}

void project_rows_gemm() {
  Proj42 p;
  for (float& v : p.matrix) v = 1.0f;
  for (float& v : p.mean) v = 0.0f;
  const float x[8] = {1, 2, 3, 4, 5, 6, 7, 8};
  float y[4] = {kSentinel, kSentinel, kSentinel, kSentinel};
  sf::features::project_rows_gemm(p.p, nullptr, 2, y);
  sf::features::project_rows_gemm(p.p, x, 2, nullptr);
  p.p.matrix = sf::Span<float>(p.matrix, 3);
  sf::features::project_rows_gemm(p.p, x, 2, y);
  EXPECT_TRUE(all_equal(y, 4, kSentinel));
}

void jacobi() {
  double a[4] = {2, 1, 1, 2}, values[2] = {kSentinel, kSentinel}, vectors[4] = {kSentinel, kSentinel, kSentinel, kSentinel};
  EXPECT_STATUS(sf::features::jacobi_eigen_symmetric(a, 0, values, vectors), StatusCode::kInvalidArgument);
  EXPECT_STATUS(sf::features::jacobi_eigen_symmetric(a, 70000, values, vectors), StatusCode::kInvalidArgument);
  EXPECT_STATUS(sf::features::jacobi_eigen_symmetric(nullptr, 2, values, vectors), StatusCode::kInvalidArgument);
  EXPECT_STATUS(sf::features::jacobi_eigen_symmetric(a, 2, nullptr, vectors), StatusCode::kInvalidArgument);
  EXPECT_STATUS(sf::features::jacobi_eigen_symmetric(a, 2, values, nullptr), StatusCode::kInvalidArgument);
  a[1] = a[2] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_STATUS(sf::features::jacobi_eigen_symmetric(a, 2, values, vectors), StatusCode::kNumerical);
  for (double v : values) EXPECT_EQ(v, kSentinel);
  for (double v : vectors) EXPECT_EQ(v, kSentinel);
}

sf::features::IncSfaParams incsfa_params() {
  sf::features::IncSfaParams p;
  p.input_dim = 6;
  p.whitening_dim = 4;
  p.output_dim = 2;
  return p;
}

void incsfa_init() {
  alignas(64) static uint8_t memory[16384];
  sf::Arena arena(memory, sizeof(memory));
  sf::Pcg32 rng(3);
  sf::features::IncSfa s;
  const auto refuses = [&](sf::features::IncSfaParams p, StatusCode code) {
    EXPECT_STATUS(s.init(p, arena, rng), code);
    EXPECT_EQ(s.params().input_dim, 0u);  // the object stayed uninitialised
  };
  sf::features::IncSfaParams p = incsfa_params();
  p.output_dim = 0;
  refuses(p, StatusCode::kInvalidArgument);
  p = incsfa_params();
  p.whitening_dim = 7;  // K > D
  refuses(p, StatusCode::kInvalidArgument);
  p = incsfa_params();
  p.output_dim = 5;  // k > K
  refuses(p, StatusCode::kInvalidArgument);
  p = incsfa_params();
  p.gamma = kNaN;
  refuses(p, StatusCode::kInvalidArgument);
  p = incsfa_params();
  p.gamma = kInf;
  refuses(p, StatusCode::kInvalidArgument);
  p = incsfa_params();
  p.amnesic_m = kInf;
  refuses(p, StatusCode::kInvalidArgument);
  p = incsfa_params();
  p.amnesic_n2 = kInf;
  refuses(p, StatusCode::kInvalidArgument);
  p = incsfa_params();
  p.mca_eta = 0.7f;
  refuses(p, StatusCode::kInvalidArgument);
  p = incsfa_params();
  p.delta_rate = kNaN;
  refuses(p, StatusCode::kInvalidArgument);
  p = incsfa_params();
  p.rank_threshold = 1.0f;  // would drop every component
  refuses(p, StatusCode::kInvalidArgument);
  p = incsfa_params();
  p.input_dim = p.whitening_dim = 0xFFFFFFF0u;  // K x D floats exceed any address space
  refuses(p, StatusCode::kInvalidArgument);
  sf::Arena tiny(memory, 64);
  EXPECT_STATUS(s.init(incsfa_params(), tiny, rng), StatusCode::kOutOfMemory);
  EXPECT_EQ(s.params().input_dim, 0u);
}

void incsfa_update() {
  sf::features::IncSfa uninit;
  const float x[6] = {1, 2, 3, 4, 5, 6};
  EXPECT_STATUS(uninit.update(x), StatusCode::kInvalidArgument);
  alignas(64) static uint8_t memory[16384];
  sf::Arena arena(memory, sizeof(memory));
  sf::Pcg32 rng(3);
  sf::features::IncSfa s;
  ASSERT_TRUE(s.init(incsfa_params(), arena, rng).is_ok());
  EXPECT_STATUS(s.update(nullptr), StatusCode::kInvalidArgument);
  const float bad[6] = {1, 2, kInf, 4, 5, 6};
  EXPECT_STATUS(s.update(bad), StatusCode::kNumerical);
  EXPECT_EQ(s.samples(), 0u);
}

void incsfa_features() {
  sf::features::IncSfa uninit;
  const float x[6] = {1, 2, 3, 4, 5, 6};
  float y[2] = {kSentinel, kSentinel};
  uninit.features(x, y);
  EXPECT_TRUE(all_equal(y, 2, kSentinel));
  alignas(64) static uint8_t memory[16384];
  sf::Arena arena(memory, sizeof(memory));
  sf::Pcg32 rng(3);
  sf::features::IncSfa s;
  ASSERT_TRUE(s.init(incsfa_params(), arena, rng).is_ok());
  s.features(nullptr, y);
  s.features(x, nullptr);
  EXPECT_TRUE(all_equal(y, 2, kSentinel));
}

void incsfa_export_projection() {
  Proj42 out6;  // D = 4: wrong for an IncSfa of D = 6
  sf::features::IncSfa uninit;
  EXPECT_STATUS(uninit.export_projection(out6.p), StatusCode::kInvalidArgument);
  alignas(64) static uint8_t memory[16384];
  sf::Arena arena(memory, sizeof(memory));
  sf::Pcg32 rng(3);
  sf::features::IncSfa s;
  ASSERT_TRUE(s.init(incsfa_params(), arena, rng).is_ok());
  EXPECT_STATUS(s.export_projection(out6.p), StatusCode::kShapeMismatch);
  EXPECT_TRUE(out6.untouched());
  float mean[6], matrix[12];
  double values[2];
  sf::features::Projection p;
  p.input_dim = 6;
  p.output_dim = 2;
  p.mean = sf::Span<float>(mean, 6);
  p.matrix = sf::Span<float>(matrix, 11);  // one short
  p.values = sf::Span<double>(values, 2);
  for (float& v : mean) v = kSentinel;
  EXPECT_STATUS(s.export_projection(p), StatusCode::kOutOfMemory);
  EXPECT_TRUE(all_equal(mean, 6, kSentinel));
}

void projection_allocate() {
  alignas(64) static uint8_t memory[1024];
  sf::Arena arena(memory, sizeof(memory));
  EXPECT_STATUS(sf::features::Projection::allocate(arena, 0, 1).status(), StatusCode::kInvalidArgument);
  EXPECT_STATUS(sf::features::Projection::allocate(arena, 4, 0).status(), StatusCode::kInvalidArgument);
  EXPECT_STATUS(sf::features::Projection::allocate(arena, 4, 5).status(), StatusCode::kInvalidArgument);
  EXPECT_STATUS(sf::features::Projection::allocate(arena, 100, 50).status(), StatusCode::kOutOfMemory);
  EXPECT_STATUS(sf::features::Projection::allocate(arena, 0xFFFFFFFFu, 0xFFFFFFF0u).status(), StatusCode::kOutOfMemory);
}

void projection_apply() {
  const float x[4] = {1, 2, 3, 4};
  float y[2] = {kSentinel, kSentinel};
  sf::features::Projection empty;  // never allocated
  empty.apply(x, y);
  Proj42 p;
  p.p.apply(nullptr, y);
  p.p.apply(x, nullptr);
  p.p.mean = sf::Span<float>(p.mean, 3);
  p.p.apply(x, y);
  EXPECT_TRUE(all_equal(y, 2, kSentinel));
}

void projection_apply_rows() {
  const float x[8] = {1, 2, 3, 4, 5, 6, 7, 8};
  float y[4] = {kSentinel, kSentinel, kSentinel, kSentinel};
  sf::features::Projection empty;
  empty.apply_rows(x, 2, y);
  Proj42 p;
  p.p.apply_rows(nullptr, 2, y);
  p.p.apply_rows(x, 2, nullptr);
  p.p.values = sf::Span<double>();
  p.p.apply_rows(x, 2, y);
  EXPECT_TRUE(all_equal(y, 4, kSentinel));
}

void projection_method_name() {
  EXPECT_STREQ(sf::features::projection_method_name(static_cast<sf::features::ProjectionMethod>(9)), "unknown");
}

void save_projection() {
  Proj42 p;
  uint8_t out[1024];
  std::memset(out, kSentinelByte, sizeof(out));
  EXPECT_STATUS(sf::features::save_projection(p.p, sf::Span<uint8_t>(out, 100)).status(), StatusCode::kOutOfMemory);
  p.p.matrix = sf::Span<float>(p.matrix, 6);
  EXPECT_STATUS(sf::features::save_projection(p.p, sf::Span<uint8_t>(out, sizeof(out))).status(),
                StatusCode::kInvalidArgument);
  sf::features::Projection empty;
  EXPECT_STATUS(sf::features::save_projection(empty, sf::Span<uint8_t>(out, sizeof(out))).status(),
                StatusCode::kInvalidArgument);
}

// A saved D = 4, k = 2 projection, optionally with one weight replaced by `bad_weight`.
std::vector<uint8_t> saved_projection(float bad_weight = 0.5f) {
  Proj42 p;
  for (float& v : p.mean) v = 0.25f;
  for (float& v : p.matrix) v = 0.5f;
  p.matrix[3] = bad_weight;
  p.values[0] = p.values[1] = 1.0;
  std::vector<uint8_t> blob(sf::features::projection_blob_bytes(4, 2));
  const auto n = sf::features::save_projection(p.p, sf::Span<uint8_t>(blob.data(), blob.size()));
  EXPECT_TRUE(n.is_ok());
  return blob;
}

void peek_projection() {
  const std::vector<uint8_t> blob = saved_projection();
  const auto r = sf::BlobReader::open(sf::Span<const uint8_t>(blob.data(), blob.size()), "projection");
  ASSERT_TRUE(r.is_ok());
  uint32_t d = 77, k = 77;
  sf::features::ProjectionMethod m = sf::features::ProjectionMethod::kSfa;
  EXPECT_STATUS(sf::features::peek_projection(r.value(), nullptr, &k, &m), StatusCode::kInvalidArgument);
  EXPECT_STATUS(sf::features::peek_projection(r.value(), &d, nullptr, &m), StatusCode::kInvalidArgument);
  EXPECT_STATUS(sf::features::peek_projection(r.value(), &d, &k, nullptr), StatusCode::kInvalidArgument);
  EXPECT_STATUS(sf::features::peek_projection(sf::BlobReader(), &d, &k, &m), StatusCode::kNotFound);
  EXPECT_EQ(d, 77u);
  EXPECT_EQ(k, 77u);
}

void load_projection() {
  const std::vector<uint8_t> blob = saved_projection();
  const auto r = sf::BlobReader::open(sf::Span<const uint8_t>(blob.data(), blob.size()), "projection");
  ASSERT_TRUE(r.is_ok());
  sf::features::Projection empty;
  EXPECT_STATUS(sf::features::load_projection(r.value(), empty), StatusCode::kShapeMismatch);
  Proj42 short_storage;
  short_storage.p.matrix = sf::Span<float>(short_storage.matrix, 7);
  EXPECT_STATUS(sf::features::load_projection(r.value(), short_storage.p), StatusCode::kOutOfMemory);
  EXPECT_TRUE(short_storage.untouched());
  // A NaN weight is refused before anything reaches the storage.
  const std::vector<uint8_t> nan_blob = saved_projection(kNaN);
  const auto rn = sf::BlobReader::open(sf::Span<const uint8_t>(nan_blob.data(), nan_blob.size()), "projection");
  ASSERT_TRUE(rn.is_ok());
  Proj42 target;
  EXPECT_STATUS(sf::features::load_projection(rn.value(), target.p), StatusCode::kCorrupt);
  EXPECT_TRUE(target.untouched());
}

void qprojection_init() {
  alignas(64) static uint8_t memory[4096];
  sf::Arena arena(memory, sizeof(memory));
  sf::features::QuantizedProjection q;
  sf::features::Projection empty;
  EXPECT_STATUS(q.init(empty, arena), StatusCode::kInvalidArgument);
  Proj42 p;
  for (float& v : p.mean) v = 0;
  for (float& v : p.matrix) v = 1;
  p.matrix[5] = kNaN;
  EXPECT_STATUS(q.init(p.p, arena), StatusCode::kNumerical);
  p.matrix[5] = 1;
  p.mean[0] = kInf;
  EXPECT_STATUS(q.init(p.p, arena), StatusCode::kNumerical);
  p.mean[0] = 0;
  sf::Arena tiny(memory, 32);
  EXPECT_STATUS(q.init(p.p, tiny), StatusCode::kOutOfMemory);
  EXPECT_EQ(q.input_dim(), 0u);  // still uninitialised
}

void qprojection_apply() {
  sf::features::QuantizedProjection uninit;
  const float x[4] = {1, 2, 3, 4};
  float y[2] = {kSentinel, kSentinel};
  uninit.apply(x, y);
  alignas(64) static uint8_t memory[4096];
  sf::Arena arena(memory, sizeof(memory));
  Proj42 p;
  for (float& v : p.mean) v = 0;
  for (float& v : p.matrix) v = 1;
  sf::features::QuantizedProjection q;
  ASSERT_TRUE(q.init(p.p, arena).is_ok());
  q.apply(nullptr, y);
  q.apply(x, nullptr);
  EXPECT_TRUE(all_equal(y, 2, kSentinel));
}

void qprojection_error_bound() {
  sf::features::QuantizedProjection uninit;
  const float x[4] = {1, 2, 3, 4};
  float b[2] = {kSentinel, kSentinel};
  uninit.error_bound(x, b);
  uninit.error_bound(nullptr, b);
  EXPECT_TRUE(all_equal(b, 2, kSentinel));
}

// ------------------------------------------------------------------------------------ nn

// A tiny network: 3 x 8 x 8 input, 2/2/2 channels, 4 hidden units, 2 extra features, 3 actions.
constexpr sf::nn::CnnShape kTiny{3, 8, 2, 2, 2, 4, 2, 3};

// A workspace for kTiny with its own arena memory.
struct TinyWs {
  std::vector<uint8_t> memory;
  sf::nn::CnnWorkspace ws;
  std::vector<float> params;
  explicit TinyWs(uint32_t batch, bool learning)
      : memory(sf::nn::CnnWorkspace::arena_bytes(kTiny, batch, learning) + 64), params(kTiny.param_floats()) {
    sf::Arena arena(memory.data(), memory.size());
    EXPECT_TRUE(ws.init(kTiny, batch, learning, arena).is_ok());
    sf::Pcg32 rng(5);
    sf::nn::cnn_init_params(kTiny, params.data(), rng);
  }
};

void check_cnn_shape() {
  sf::nn::CnnShape s = kTiny;
  s.actions = 0;
  EXPECT_STATUS(sf::nn::check_cnn_shape(s), StatusCode::kInvalidArgument);
  s = kTiny;
  s.in_size = 0;
  EXPECT_STATUS(sf::nn::check_cnn_shape(s), StatusCode::kInvalidArgument);
  s = kTiny;
  s.hidden = 0xFFFFFFFFu;  // the FC layer alone exceeds any address space
  s.conv3 = 0xFFFFu;
  EXPECT_STATUS(sf::nn::check_cnn_shape(s), StatusCode::kInvalidArgument);
  EXPECT_TRUE(sf::nn::check_cnn_shape(kTiny).is_ok());
}

void cnn_workspace_init() {
  std::vector<uint8_t> memory(sf::nn::CnnWorkspace::arena_bytes(kTiny, 2, true));
  sf::Arena arena(memory.data(), memory.size());
  sf::nn::CnnWorkspace ws;
  sf::nn::CnnShape bad = kTiny;
  bad.conv2 = 0;
  EXPECT_STATUS(ws.init(bad, 2, true, arena), StatusCode::kInvalidArgument);
  EXPECT_STATUS(ws.init(kTiny, 0, true, arena), StatusCode::kInvalidArgument);
  sf::Arena small(memory.data(), memory.size() / 2);
  EXPECT_STATUS(ws.init(kTiny, 2, true, small), StatusCode::kOutOfMemory);
  EXPECT_EQ(ws.shape.actions, 0u);  // not usable: cnn_forward refuses it
}

void gemm_scratch_init() {
  alignas(64) uint8_t memory[256];
  sf::Arena arena(memory, sizeof(memory));
  sf::nn::GemmScratch s;
  EXPECT_STATUS(s.init(arena, 1000, 10), StatusCode::kOutOfMemory);
  EXPECT_EQ(s.block_a, nullptr);
  EXPECT_EQ(s.a_floats, 0u);
}

void cnn_check_call() {
  TinyWs t(2, false);
  const float extra[4] = {0, 0, 0, 0};
  EXPECT_TRUE(sf::nn::cnn_check_call(kTiny, t.params.data(), 2, extra, t.ws, false).is_ok());
  EXPECT_STATUS(sf::nn::cnn_check_call(kTiny, t.params.data(), 3, extra, t.ws, false), StatusCode::kOutOfMemory);
  EXPECT_STATUS(sf::nn::cnn_check_call(kTiny, t.params.data(), 0, extra, t.ws, false), StatusCode::kInvalidArgument);
  EXPECT_STATUS(sf::nn::cnn_check_call(kTiny, nullptr, 1, extra, t.ws, false), StatusCode::kInvalidArgument);
  EXPECT_STATUS(sf::nn::cnn_check_call(kTiny, t.params.data(), 1, nullptr, t.ws, false), StatusCode::kInvalidArgument);
  sf::nn::CnnShape other = kTiny;
  other.hidden = 5;
  EXPECT_STATUS(sf::nn::cnn_check_call(other, t.params.data(), 1, extra, t.ws, false), StatusCode::kInvalidArgument);
  EXPECT_STATUS(sf::nn::cnn_check_call(kTiny, t.params.data(), 1, nullptr, t.ws, true, t.params.data()),
                StatusCode::kInvalidArgument);  // an acting workspace has no backward buffers
  sf::nn::CnnWorkspace never;
  EXPECT_STATUS(sf::nn::cnn_check_call(kTiny, t.params.data(), 1, extra, never, false), StatusCode::kInvalidArgument);
}

void cnn_forward() {
  TinyWs t(2, false);
  const float extra[6] = {0, 0, 0, 0, 0, 0};
  for (size_t i = 0; i < 2 * kTiny.actions; ++i) t.ws.q[i] = kSentinel;
  sf::nn::cnn_forward(kTiny, t.params.data(), 3, extra, t.ws);  // above capacity
  sf::nn::cnn_forward(kTiny, nullptr, 1, extra, t.ws);
  sf::nn::cnn_forward(kTiny, t.params.data(), 1, nullptr, t.ws);  // extra > 0 needs extra
  sf::nn::CnnShape other = kTiny;
  other.actions = 4;
  sf::nn::cnn_forward(other, t.params.data(), 1, extra, t.ws);  // workspace planned for kTiny
  EXPECT_TRUE(all_equal(t.ws.q, 2 * kTiny.actions, kSentinel));
}

void cnn_backward() {
  TinyWs act(1, false);
  TinyWs learn(2, true);
  std::vector<float> grads(kTiny.param_floats(), kSentinel);
  sf::nn::cnn_backward(kTiny, act.params.data(), 1, act.ws, grads.data());  // acting workspace
  sf::nn::cnn_backward(kTiny, learn.params.data(), 3, learn.ws, grads.data());  // above capacity
  sf::nn::cnn_backward(kTiny, learn.params.data(), 1, learn.ws, nullptr);
  EXPECT_TRUE(all_equal(grads.data(), grads.size(), kSentinel));
}

void cnn_load_frames() {
  std::vector<float> x0(2 * kTiny.input_floats(), kSentinel);
  std::vector<uint8_t> frame(kTiny.frame_bytes(), 7);
  const uint8_t* frames[2] = {frame.data(), nullptr};
  sf::nn::cnn_load_frames(kTiny, frames, 2, x0.data());  // second frame null: nothing loaded
  sf::nn::cnn_load_frames(kTiny, nullptr, 2, x0.data());
  EXPECT_TRUE(all_equal(x0.data(), x0.size(), kSentinel));
  sf::nn::cnn_load_frames(kTiny, frames, 1, nullptr);  // no crash
}

void cnn_init_params() {
  sf::Pcg32 rng(1);
  sf::nn::cnn_init_params(kTiny, nullptr, rng);  // no crash
  sf::nn::CnnShape bad = kTiny;
  bad.conv1 = 0;
  std::vector<float> block(kTiny.param_floats(), kSentinel);
  sf::nn::cnn_init_params(bad, block.data(), rng);
  EXPECT_TRUE(all_equal(block.data(), block.size(), kSentinel));
}

void cnn_tensor_name() {
  EXPECT_STREQ(sf::nn::cnn_tensor_name(-1), "");
  EXPECT_STREQ(sf::nn::cnn_tensor_name(10), "");
}

void gemm_f32() {
  sf::nn::GemmScratch s;
  float a[6] = {1, 2, 3, 4, 5, 6}, b[6] = {1, 2, 3, 4, 5, 6};
  float c[4] = {kSentinel, kSentinel, kSentinel, kSentinel};
  using sf::nn::Op;
  sf::nn::gemm_f32(Op::kN, Op::kN, 2, 2, 3, nullptr, 2, b, 3, c, 2, false, s);
  sf::nn::gemm_f32(Op::kN, Op::kN, 2, 2, 3, a, 2, nullptr, 3, c, 2, false, s);
  sf::nn::gemm_f32(Op::kN, Op::kN, 2, 2, 3, a, 1, b, 3, c, 2, false, s);  // lda < m
  sf::nn::gemm_f32(Op::kN, Op::kN, 2, 2, 3, a, 2, b, 2, c, 2, false, s);  // ldb < k
  sf::nn::gemm_f32(Op::kN, Op::kN, 2, 2, 3, a, 2, b, 3, c, 1, false, s);  // ldc < m
  sf::nn::gemm_f32(Op::kT, Op::kN, 2, 2, 3, a, 2, b, 3, c, 2, false, s);  // op(A) = A^T: lda >= k
  EXPECT_TRUE(all_equal(c, 4, kSentinel));
  sf::nn::gemm_f32(Op::kN, Op::kN, 2, 2, 3, a, 2, b, 3, nullptr, 2, false, s);  // no crash
}

sf::nn::Conv2dDims tiny_conv() { return sf::nn::Conv2dDims{1, 1, 1, 4, 4, 3, 2, 1}; }

void im2col_f32() {
  std::vector<float> in(16, 1.0f), col(9 * 4, kSentinel);
  sf::nn::Conv2dDims d = tiny_conv();
  sf::nn::im2col_f32(d, in.data(), 1, 1, col.data(), 4);  // sample 1 of a batch of 1
  sf::nn::im2col_f32(d, in.data(), 0, 1, col.data(), 3);  // ld < count * OH * OW
  sf::nn::im2col_f32(d, nullptr, 0, 1, col.data(), 4);
  d.stride = 0;  // out_h() would divide by zero
  sf::nn::im2col_f32(d, in.data(), 0, 1, col.data(), 4);
  d = tiny_conv();
  d.kernel = 7;  // larger than the padded input
  sf::nn::im2col_f32(d, in.data(), 0, 1, col.data(), 4);
  EXPECT_TRUE(all_equal(col.data(), col.size(), kSentinel));
}

void col2im_f32() {
  std::vector<float> col(9 * 4, 1.0f), din(16, kSentinel);
  sf::nn::Conv2dDims d = tiny_conv();
  sf::nn::col2im_f32(d, col.data(), 0, 2, din.data());  // two samples of a batch of 1
  sf::nn::col2im_f32(d, nullptr, 0, 1, din.data());
  d.stride = 0;
  sf::nn::col2im_f32(d, col.data(), 0, 1, din.data());
  EXPECT_TRUE(all_equal(din.data(), din.size(), kSentinel));
}

void conv2d_f32_forward() {
  sf::nn::GemmScratch s;
  std::vector<float> in(16, 1.0f), w(9, 0.5f), b(1, 0.0f), block(9 * 4), out(4, kSentinel);
  sf::nn::Conv2dDims d = tiny_conv();
  sf::nn::conv2d_f32_forward(d, nullptr, w.data(), b.data(), nullptr, block.data(), out.data(), s);
  sf::nn::conv2d_f32_forward(d, in.data(), w.data(), b.data(), nullptr, nullptr, out.data(), s);  // no scratch
  d.stride = 0;
  sf::nn::conv2d_f32_forward(d, in.data(), w.data(), b.data(), nullptr, block.data(), out.data(), s);
  EXPECT_TRUE(all_equal(out.data(), out.size(), kSentinel));
}

void conv2d_f32_backward() {
  sf::nn::GemmScratch s;
  std::vector<float> in(16, 1.0f), w(9, 0.5f), dout(4, 1.0f), block(9 * 4), dw(9, kSentinel), db(1, kSentinel),
      din(16, kSentinel);
  sf::nn::Conv2dDims d = tiny_conv();
  sf::nn::conv2d_f32_backward(d, nullptr, nullptr, w.data(), dout.data(), dw.data(), db.data(), block.data(),
                              din.data(), s);  // neither input nor its im2col
  sf::nn::conv2d_f32_backward(d, in.data(), nullptr, w.data(), nullptr, dw.data(), db.data(), block.data(),
                              din.data(), s);
  d.kernel = 0;
  sf::nn::conv2d_f32_backward(d, in.data(), nullptr, w.data(), dout.data(), dw.data(), db.data(), block.data(),
                              din.data(), s);
  EXPECT_TRUE(all_equal(dw.data(), dw.size(), kSentinel));
  EXPECT_TRUE(all_equal(db.data(), db.size(), kSentinel));
  EXPECT_TRUE(all_equal(din.data(), din.size(), kSentinel));
}

void linear_f32_forward() {
  sf::nn::GemmScratch s;
  float x[6] = {1, 2, 3, 4, 5, 6}, w[6] = {1, 1, 1, 1, 1, 1}, b[2] = {0, 0};
  float y[4] = {kSentinel, kSentinel, kSentinel, kSentinel};
  sf::nn::linear_f32_forward(sf::nn::LinearDims{2, 3, 2, 2, 0}, x, w, b, y, s);  // ldx < in
  sf::nn::linear_f32_forward(sf::nn::LinearDims{2, 3, 2, 0, 1}, x, w, b, y, s);  // ldy < out
  sf::nn::linear_f32_forward(sf::nn::LinearDims{2, 3, 2}, x, nullptr, b, y, s);
  sf::nn::linear_f32_forward(sf::nn::LinearDims{2, 3, 2}, x, w, nullptr, y, s);
  EXPECT_TRUE(all_equal(y, 4, kSentinel));
}

void linear_f32_backward() {
  sf::nn::GemmScratch s;
  float x[6] = {1, 2, 3, 4, 5, 6}, w[6] = {1, 1, 1, 1, 1, 1}, dy[4] = {1, 1, 1, 1};
  float dw[6], db[2], dx[6];
  for (float* p : {dw, dx})
    for (int i = 0; i < 6; ++i) p[i] = kSentinel;
  db[0] = db[1] = kSentinel;
  sf::nn::linear_f32_backward(sf::nn::LinearDims{2, 3, 2, 2, 0}, x, w, dy, dw, db, dx, s);  // ldx < in
  sf::nn::linear_f32_backward(sf::nn::LinearDims{2, 3, 2}, x, w, nullptr, dw, db, dx, s);
  sf::nn::linear_f32_backward(sf::nn::LinearDims{2, 3, 2}, x, w, dy, nullptr, db, dx, s);
  EXPECT_TRUE(all_equal(dw, 6, kSentinel));
  EXPECT_TRUE(all_equal(db, 2, kSentinel));
  EXPECT_TRUE(all_equal(dx, 6, kSentinel));
}

void linear_f32_backward_input() {
  sf::nn::GemmScratch s;
  float w[6] = {1, 1, 1, 1, 1, 1}, dy[4] = {1, 1, 1, 1};
  float db[2] = {kSentinel, kSentinel}, dx[6];
  for (float& e : dx) e = kSentinel;
  sf::nn::linear_f32_backward_input(sf::nn::LinearDims{2, 3, 2, 2, 0}, w, dy, db, dx, s);  // ldx < in
  sf::nn::linear_f32_backward_input(sf::nn::LinearDims{2, 3, 2, 0, 1}, w, dy, db, dx, s);  // ldy < out
  sf::nn::linear_f32_backward_input(sf::nn::LinearDims{2, 3, 2}, nullptr, dy, db, dx, s);
  sf::nn::linear_f32_backward_input(sf::nn::LinearDims{2, 3, 2}, w, nullptr, db, dx, s);
  sf::nn::linear_f32_backward_input(sf::nn::LinearDims{2, 3, 2}, w, dy, nullptr, dx, s);
  EXPECT_TRUE(all_equal(db, 2, kSentinel));
  EXPECT_TRUE(all_equal(dx, 6, kSentinel));
}

// Factors of a 2-sample, 3-input, 2-output weight gradient.
sf::nn::LinearGradFactors good_factors(const float* x, const float* dy) {
  sf::nn::LinearGradFactors f;
  f.in = 3, f.out = 2, f.parts = 1;
  f.x[0] = x, f.dy[0] = dy, f.n[0] = 2;
  return f;
}

std::vector<sf::nn::LinearGradFactors> bad_factors(const float* x, const float* dy) {
  std::vector<sf::nn::LinearGradFactors> bad(6, good_factors(x, dy));
  bad[0].parts = 0;
  bad[1].parts = sf::nn::LinearGradFactors::kMaxParts + 1;
  bad[2].x[0] = nullptr;
  bad[3].dy[0] = nullptr;
  bad[4].ldx = 2;  // below in
  bad[5].in = 0;
  return bad;
}

void linear_weight_grad_sq() {
  const float x[6] = {1, 2, 3, 4, 5, 6}, dy[4] = {1, -1, 2, 0.5f};
  for (const sf::nn::LinearGradFactors& f : bad_factors(x, dy)) EXPECT_TRUE(std::isnan(sf::nn::linear_weight_grad_sq(f)));
}

void linear_adam_f32() {
  const float x[6] = {1, 2, 3, 4, 5, 6}, dy[4] = {1, -1, 2, 0.5f};
  float w[6], m[6], v[6];
  for (float* p : {w, m, v})
    for (int i = 0; i < 6; ++i) p[i] = kSentinel;
  const sf::nn::AdamCoefficients k = sf::nn::AdamCoefficients::at(sf::nn::AdamConfig{}, 1);
  for (const sf::nn::LinearGradFactors& f : bad_factors(x, dy)) sf::nn::linear_adam_f32(k, 1.0f, f, w, m, v, 0, 2);
  const sf::nn::LinearGradFactors f = good_factors(x, dy);
  sf::nn::linear_adam_f32(k, 1.0f, f, w, m, v, 0, 3);  // rows past the tensor
  sf::nn::linear_adam_f32(k, 1.0f, f, w, m, v, 2, 1);  // a range given backwards
  sf::nn::linear_adam_f32(k, kNaN, f, w, m, v, 0, 2);
  sf::nn::linear_adam_f32(k, 1.0f, f, nullptr, m, v, 0, 2);
  sf::nn::linear_adam_f32(k, 1.0f, f, w, m, nullptr, 0, 2);
  for (const float* p : {w, m, v}) EXPECT_TRUE(all_equal(p, 6, kSentinel));
}

void relu_f32_forward() { sf::nn::relu_f32_forward(nullptr, 10); }  // no crash
void relu_f32_backward() {
  float dy[2] = {kSentinel, kSentinel};
  sf::nn::relu_f32_backward(nullptr, dy, 2);
  EXPECT_TRUE(all_equal(dy, 2, kSentinel));
}

void huber_f32_forward() {
  const float p[2] = {1, 2}, t[2] = {0, 0};
  EXPECT_TRUE(std::isnan(sf::nn::huber_f32_forward(nullptr, t, 2, 1.0f)));
  EXPECT_TRUE(std::isnan(sf::nn::huber_f32_forward(p, t, 2, 0.0f)));
  EXPECT_TRUE(std::isnan(sf::nn::huber_f32_forward(p, t, 2, kNaN)));
}

void huber_f32_backward() {
  const float p[2] = {1, 2}, t[2] = {0, 0};
  float d[2] = {kSentinel, kSentinel};
  sf::nn::huber_f32_backward(p, t, 2, -1.0f, d);
  sf::nn::huber_f32_backward(p, nullptr, 2, 1.0f, d);
  EXPECT_TRUE(all_equal(d, 2, kSentinel));
  sf::nn::huber_f32_backward(p, t, 2, 1.0f, nullptr);  // no crash
}

template <typename Step>
void adam_rejects(Step step) {
  float params[4] = {kSentinel, kSentinel, kSentinel, kSentinel}, grads[4] = {1, 1, 1, 1};
  float m[4] = {kSentinel, kSentinel, kSentinel, kSentinel}, v[4] = {kSentinel, kSentinel, kSentinel, kSentinel};
  sf::nn::AdamConfig c;
  step(c, 0, 1.0f, params, grads, m, v, 4);  // t = 0: 1 - beta^0 = 0, no bias correction
  step(c, 1, kNaN, params, grads, m, v, 4);
  step(c, 1, 1.0f, params, grads, nullptr, v, 4);
  c.beta2 = 1.0f;
  step(c, 1, 1.0f, params, grads, m, v, 4);
  c = sf::nn::AdamConfig{};
  c.lr = kInf;
  step(c, 1, 1.0f, params, grads, m, v, 4);
  c = sf::nn::AdamConfig{};
  c.eps = kNaN;
  step(c, 1, 1.0f, params, grads, m, v, 4);
  EXPECT_TRUE(all_equal(params, 4, kSentinel));
  EXPECT_TRUE(all_equal(m, 4, kSentinel));
  EXPECT_TRUE(all_equal(v, 4, kSentinel));
}

void adam_f32_step() {
  adam_rejects([](const sf::nn::AdamConfig& c, uint64_t t, float s, float* p, float* g, float* m, float* v, size_t n) {
    sf::nn::adam_f32_step(c, t, s, p, g, m, v, n);
  });
}
void adam_f32_step_and_clear() {
  adam_rejects([](const sf::nn::AdamConfig& c, uint64_t t, float s, float* p, float* g, float* m, float* v, size_t n) {
    sf::nn::adam_f32_step_and_clear(c, t, s, p, g, m, v, n);
  });
}

void grad_norm_f32() { EXPECT_TRUE(std::isnan(sf::nn::grad_norm_f32(nullptr, 4))); }

void serial_for_run() {
  sf::nn::SerialFor serial;
  serial.run(nullptr, nullptr, 3);  // no crash
}

// ------------------------------------------------------------------------------------ rl

struct TinyReplay {
  std::vector<uint8_t> memory;
  sf::rl::ReplayBuffer r;
  TinyReplay() : memory(sf::rl::ReplayBuffer::arena_bytes(4, 6, 2)) {
    sf::Arena arena(memory.data(), memory.size());
    EXPECT_TRUE(r.init(4, 6, 2, arena).is_ok());
  }
};

void replay_init() {
  std::vector<uint8_t> memory(sf::rl::ReplayBuffer::arena_bytes(4, 6, 2));
  sf::Arena arena(memory.data(), memory.size());
  sf::rl::ReplayBuffer r;
  EXPECT_STATUS(r.init(0, 6, 2, arena), StatusCode::kInvalidArgument);
  EXPECT_STATUS(r.init(4, 0, 2, arena), StatusCode::kInvalidArgument);
  EXPECT_STATUS(r.init(0xFFFFFFFFu, 6, 2, arena), StatusCode::kInvalidArgument);  // slots = 2^32
  sf::Arena small(memory.data(), 100);
  EXPECT_STATUS(r.init(4, 6, 2, small), StatusCode::kOutOfMemory);
  EXPECT_EQ(r.slots(), 0u);  // nothing half set up
}

void replay_begin_episode() {
  sf::rl::ReplayBuffer never;
  const uint8_t frame[6] = {};
  const float extra[2] = {};
  never.begin_episode(frame, extra);  // before init: nothing stored, no crash
  TinyReplay t;
  t.r.begin_episode(nullptr, extra);
  t.r.begin_episode(frame, nullptr);  // extra = 2 needs extra features
  uint64_t cur[3];
  t.r.cursor(cur);
  EXPECT_EQ(cur[1], 0u);  // no slot filled
}

void replay_add_step() {
  TinyReplay t;
  const uint8_t frame[6] = {};
  const float extra[2] = {};
  t.r.begin_episode(frame, extra);
  t.r.add_step(1, 0.5f, false, nullptr, extra);
  t.r.add_step(1, 0.5f, false, frame, nullptr);
  EXPECT_EQ(t.r.size(), 0u);
}

void replay_sample_index() {
  TinyReplay t;
  sf::Pcg32 rng(1);
  EXPECT_EQ(t.r.sample_index(rng), sf::rl::ReplayBuffer::kNoSlot);  // empty: no endless loop
  sf::rl::ReplayBuffer never;
  EXPECT_EQ(never.sample_index(rng), sf::rl::ReplayBuffer::kNoSlot);
}

void replay_get() {
  TinyReplay t;
  const sf::rl::Transition tr = t.r.get(sf::rl::ReplayBuffer::kNoSlot);
  EXPECT_EQ(tr.frame, nullptr);
  EXPECT_EQ(tr.next_frame, nullptr);
  EXPECT_EQ(sf::rl::ReplayBuffer().get(0).frame, nullptr);
}

void replay_n_step_return() {
  TinyReplay t;
  const sf::rl::ReplayBuffer::NStep ns = t.r.n_step_return(99, 3, 0.9f);
  EXPECT_EQ(ns.ret, 0.0f);
  EXPECT_EQ(ns.discount, 0.0f);
}

void replay_cursor() {
  TinyReplay t;
  t.r.cursor(nullptr);  // no crash
}

void replay_set_cursor() {
  TinyReplay t;
  EXPECT_STATUS(t.r.set_cursor(nullptr), StatusCode::kInvalidArgument);
  const uint64_t bad[3] = {99, 0, 0};
  EXPECT_STATUS(t.r.set_cursor(bad), StatusCode::kCorrupt);
  const uint64_t more_transitions[3] = {0, 2, 3};
  EXPECT_STATUS(t.r.set_cursor(more_transitions), StatusCode::kCorrupt);
}

sf::rl::DqnConfig tiny_dqn_config() {
  sf::rl::DqnConfig c;
  c.replay_capacity = 8;
  c.batch = 2;
  c.epsilon_decay_steps = 10;
  c.learning_starts = 1000;
  return c;
}

// An initialised agent over kTiny with its arena memory.
struct TinyAgent {
  std::vector<uint8_t> memory;
  sf::rl::DqnAgent agent;
  TinyAgent() : memory(sf::rl::DqnAgent::arena_bytes(kTiny, tiny_dqn_config()) + 64) {
    sf::Arena arena(memory.data(), memory.size());
    sf::Pcg32 init_rng(1), rng(2);
    EXPECT_TRUE(agent.init(kTiny, tiny_dqn_config(), arena, init_rng, rng).is_ok());
  }
};

void dqn_init() {
  std::vector<uint8_t> memory(sf::rl::DqnAgent::arena_bytes(kTiny, tiny_dqn_config()) + 64);
  sf::Pcg32 init_rng(1), rng(2);
  sf::rl::DqnAgent agent;
  std::vector<uint8_t> frame(kTiny.frame_bytes(), 3);
  const float extra[2] = {0, 0};
  const auto refuses = [&](const sf::nn::CnnShape& s, const sf::rl::DqnConfig& c, StatusCode code) {
    sf::Arena arena(memory.data(), memory.size());
    EXPECT_STATUS(agent.init(s, c, arena, init_rng, rng), code);
    EXPECT_EQ(agent.greedy(frame.data(), extra), sf::rl::DqnAgent::kNoAction);  // still unusable
  };
  sf::rl::DqnConfig c = tiny_dqn_config();
  c.epsilon_decay_steps = 0;
  refuses(kTiny, c, StatusCode::kInvalidArgument);
  c = tiny_dqn_config();
  c.gamma = kNaN;
  refuses(kTiny, c, StatusCode::kInvalidArgument);
  c = tiny_dqn_config();
  c.adam.lr = kInf;
  refuses(kTiny, c, StatusCode::kInvalidArgument);
  c = tiny_dqn_config();
  c.adam.beta1 = 1.0f;
  refuses(kTiny, c, StatusCode::kInvalidArgument);
  c = tiny_dqn_config();
  c.huber_delta = 0.0f;
  refuses(kTiny, c, StatusCode::kInvalidArgument);
  c = tiny_dqn_config();
  c.grad_clip_norm = kNaN;
  refuses(kTiny, c, StatusCode::kInvalidArgument);
  c = tiny_dqn_config();
  c.epsilon_start = 1.5f;
  refuses(kTiny, c, StatusCode::kInvalidArgument);
  c = tiny_dqn_config();
  c.tasks = 3;
  refuses(kTiny, c, StatusCode::kInvalidArgument);
  sf::nn::CnnShape s = kTiny;
  s.actions = 0;
  refuses(s, tiny_dqn_config(), StatusCode::kInvalidArgument);
  sf::Arena small(memory.data(), memory.size() / 3);
  EXPECT_STATUS(agent.init(kTiny, tiny_dqn_config(), small, init_rng, rng), StatusCode::kOutOfMemory);
  EXPECT_EQ(agent.greedy(frame.data(), extra), sf::rl::DqnAgent::kNoAction);
}

void dqn_greedy() {
  sf::rl::DqnAgent never;
  std::vector<uint8_t> frame(kTiny.frame_bytes(), 3);
  const float extra[2] = {0, 0};
  float q[3] = {kSentinel, kSentinel, kSentinel};
  EXPECT_EQ(never.greedy(frame.data(), extra, q), sf::rl::DqnAgent::kNoAction);
  TinyAgent t;
  EXPECT_EQ(t.agent.greedy(nullptr, extra, q), sf::rl::DqnAgent::kNoAction);
  EXPECT_EQ(t.agent.greedy(frame.data(), nullptr, q), sf::rl::DqnAgent::kNoAction);  // extra = 2
  EXPECT_TRUE(all_equal(q, 3, kSentinel));
  EXPECT_LT(t.agent.greedy(frame.data(), extra, q), kTiny.actions);  // and the valid call works
}

void dqn_act_with_epsilon() {
  TinyAgent t;
  sf::Pcg32 rng(9);
  const sf::Pcg32State before = rng.state();
  EXPECT_EQ(t.agent.act_with_epsilon(nullptr, nullptr, 1.0f, rng), sf::rl::DqnAgent::kNoAction);
  EXPECT_EQ(rng.state().state, before.state);  // no draw for a refused call
}

void dqn_act() {
  sf::rl::DqnAgent never;
  EXPECT_EQ(never.act(nullptr, nullptr), sf::rl::DqnAgent::kNoAction);
}

void dqn_begin_episode() {
  TinyAgent t;
  std::vector<uint8_t> frame(kTiny.frame_bytes(), 3);
  t.agent.begin_episode(nullptr, nullptr);
  t.agent.begin_episode(frame.data(), nullptr);  // extra = 2
  EXPECT_EQ(t.agent.episodes(), 0u);
  sf::rl::DqnAgent never;
  never.begin_episode(frame.data(), nullptr);  // no crash
}

void dqn_observe() {
  TinyAgent t;
  std::vector<uint8_t> frame(kTiny.frame_bytes(), 3);
  const float extra[2] = {0, 0};
  t.agent.begin_episode(frame.data(), extra);
  t.agent.observe(kTiny.actions, 1.0f, frame.data(), extra, false);  // action out of range
  t.agent.observe(0, kNaN, frame.data(), extra, false);
  t.agent.observe(0, kInf, frame.data(), extra, false);
  t.agent.observe(0, 1.0f, nullptr, extra, false);
  t.agent.observe(0, 1.0f, frame.data(), nullptr, false);
  EXPECT_EQ(t.agent.env_steps(), 0u);
  EXPECT_EQ(t.agent.replay().size(), 0u);
  sf::rl::DqnAgent never;
  never.observe(0, 1.0f, frame.data(), extra, false);  // no crash
}

void dqn_train_step() {
  sf::rl::DqnAgent never;
  EXPECT_EQ(never.train_step(), 0.0f);  // nothing to learn from, no crash
}

void dqn_update_target() {
  sf::rl::DqnAgent never;
  never.update_target();  // no crash
}

void dqn_soft_update_target() {
  sf::rl::DqnAgent never;
  never.soft_update_target();  // no crash
}

void dqn_save() {
  sf::rl::DqnAgent never;
  uint8_t buf[64];
  EXPECT_STATUS(never.save(sf::Span<uint8_t>(buf, sizeof(buf)), false).status(), StatusCode::kInvalidArgument);
  TinyAgent t;
  std::memset(buf, kSentinelByte, sizeof(buf));
  EXPECT_STATUS(t.agent.save(sf::Span<uint8_t>(buf, sizeof(buf)), false).status(), StatusCode::kOutOfMemory);
  EXPECT_TRUE(all_equal(buf, sizeof(buf), kSentinelByte));
}

void dqn_load() {
  sf::rl::DqnAgent never;
  TinyAgent t;
  std::vector<uint8_t> blob(sf::rl::DqnAgent::state_blob_bytes(kTiny, tiny_dqn_config(), false));
  const auto n = t.agent.save(sf::Span<uint8_t>(blob.data(), blob.size()), false);
  ASSERT_TRUE(n.is_ok());
  EXPECT_STATUS(never.load(sf::Span<const uint8_t>(blob.data(), n.value())), StatusCode::kInvalidArgument);
  EXPECT_STATUS(t.agent.load(sf::Span<const uint8_t>(nullptr, 0)), StatusCode::kTruncated);
}

// ---------------------------------------------------------------------------------- table

struct EntryPointCase {
  const char* entry_point;  // as nm -C names it, without the parameter list
  void (*run)();
};

// --- the on-device learner (rl/feature_dqn.h, rl/slow_feature_learner.h) ---
sf::rl::FeatureDqnConfig tiny_head() {
  sf::rl::FeatureDqnConfig c;
  c.features = 2;
  c.hidden = 3;
  c.actions = 2;
  c.batch = 2;
  return c;
}

struct TinyHead {
  std::vector<uint64_t> memory;
  sf::Arena arena;
  sf::rl::FeatureDqn head;
  TinyHead() : memory(sf::rl::FeatureDqn::arena_bytes(tiny_head()) / 8 + 1), arena(memory.data(), memory.size() * 8) {
    sf::Pcg32 rng(3);
    EXPECT_TRUE(head.init(tiny_head(), arena, rng).is_ok());
  }
};

void feature_dqn_arena_bytes() { EXPECT_GT(sf::rl::FeatureDqn::arena_bytes(tiny_head()), 0u); }

void feature_dqn_init() {
  std::vector<uint64_t> memory(sf::rl::FeatureDqn::arena_bytes(tiny_head()) / 8 + 1);
  sf::Arena arena(memory.data(), memory.size() * 8);
  sf::rl::FeatureDqn h;
  sf::Pcg32 rng(3);
  sf::rl::FeatureDqnConfig c = tiny_head();
  c.features = 0;
  EXPECT_STATUS(h.init(c, arena, rng), StatusCode::kInvalidArgument);
  c = tiny_head();
  c.gamma = 1.5f;
  EXPECT_STATUS(h.init(c, arena, rng), StatusCode::kInvalidArgument);
  c = tiny_head();
  c.target_update_every = 0;
  EXPECT_STATUS(h.init(c, arena, rng), StatusCode::kInvalidArgument);
  sf::Arena small(memory.data(), 64);
  EXPECT_STATUS(h.init(tiny_head(), small, rng), StatusCode::kOutOfMemory);
}

void feature_dqn_q_values() {
  sf::rl::FeatureDqn never;
  const float f[2] = {1, 2};
  float q[2] = {kSentinel, kSentinel};
  never.q_values(f, q);
  TinyHead t;
  t.head.q_values(nullptr, q);
  EXPECT_TRUE(all_equal(q, 2, kSentinel));
  t.head.q_values(f, nullptr);  // no crash
}

void feature_dqn_greedy() {
  sf::rl::FeatureDqn never;
  const float f[2] = {1, 2};
  EXPECT_EQ(never.greedy(f), 0u);
  TinyHead t;
  EXPECT_EQ(t.head.greedy(nullptr), 0u);
}

void feature_dqn_train_batch() {
  sf::rl::FeatureDqn never;
  const float s[4] = {1, 2, 3, 4}, r[2] = {0, 1}, nd[2] = {1, 1};
  const uint32_t a[2] = {0, 1};
  EXPECT_EQ(never.train_batch(s, a, r, nd, s), 0.0f);
  TinyHead t;
  const std::vector<float> before(t.head.online(), t.head.online() + sf::rl::FeatureDqn::param_floats(tiny_head()));
  EXPECT_EQ(t.head.train_batch(nullptr, a, r, nd, s), 0.0f);
  EXPECT_EQ(t.head.train_batch(s, nullptr, r, nd, s), 0.0f);
  EXPECT_EQ(t.head.train_batch(s, a, r, nd, nullptr), 0.0f);
  EXPECT_EQ(t.head.grad_steps(), 0u);
  for (size_t i = 0; i < before.size(); ++i) EXPECT_EQ(t.head.online()[i], before[i]);
}

void feature_dqn_update_target() {
  sf::rl::FeatureDqn never;
  never.update_target();  // before init: nothing, no crash
}

void feature_dqn_load_online() {
  sf::rl::FeatureDqn never;
  std::vector<float> w(sf::rl::FeatureDqn::param_floats(tiny_head()), 0.5f);
  EXPECT_STATUS(never.load_online(w.data()), StatusCode::kInvalidArgument);
  TinyHead t;
  EXPECT_STATUS(t.head.load_online(nullptr), StatusCode::kInvalidArgument);
  const float first = t.head.online()[0];
  w[3] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_STATUS(t.head.load_online(w.data()), StatusCode::kNumerical);
  EXPECT_EQ(t.head.online()[0], first);  // unchanged
}

sf::rl::SlowFeatureLearnerConfig tiny_learner() {
  sf::rl::SlowFeatureLearnerConfig c;
  c.state_dim = 4;
  c.state_quant = sf::quant::ActQuant{0.1f, -128};
  c.incsfa.input_dim = 4;
  c.incsfa.output_dim = 2;
  c.incsfa.whitening_dim = 3;
  c.head = tiny_head();
  c.replay_capacity = 8;
  c.learning_starts = 2;
  c.snapshot_every = 2;
  c.train_every = 1;
  return c;
}

struct TinyLearner {
  std::vector<uint64_t> memory;
  sf::Arena arena;
  sf::rl::SlowFeatureLearner learner;
  TinyLearner()
      : memory(sf::rl::SlowFeatureLearner::arena_bytes(tiny_learner()) / 8 + 1), arena(memory.data(), memory.size() * 8) {
    sf::Pcg32 init(1), rng(2), act(3);
    EXPECT_TRUE(learner.init(tiny_learner(), arena, init, rng, act).is_ok());
  }
};

void sfl_arena_bytes() { EXPECT_GT(sf::rl::SlowFeatureLearner::arena_bytes(tiny_learner()), 0u); }

void sfl_init() {
  std::vector<uint64_t> memory(sf::rl::SlowFeatureLearner::arena_bytes(tiny_learner()) / 8 + 1);
  sf::Arena arena(memory.data(), memory.size() * 8);
  sf::rl::SlowFeatureLearner l;
  sf::Pcg32 init(1), rng(2), act(3);
  sf::rl::SlowFeatureLearnerConfig c = tiny_learner();
  c.incsfa.output_dim = 1;  // the head takes 2
  EXPECT_STATUS(l.init(c, arena, init, rng, act), StatusCode::kInvalidArgument);
  c = tiny_learner();
  c.replay_capacity = 1;  // below the batch
  EXPECT_STATUS(l.init(c, arena, init, rng, act), StatusCode::kInvalidArgument);
  c = tiny_learner();
  c.epsilon.decay_steps = 0;
  EXPECT_STATUS(l.init(c, arena, init, rng, act), StatusCode::kInvalidArgument);
  sf::Arena small(memory.data(), 64);
  EXPECT_STATUS(l.init(tiny_learner(), small, init, rng, act), StatusCode::kOutOfMemory);
  EXPECT_FALSE(l.has_snapshot());
}

void sfl_begin_episode() {
  sf::rl::SlowFeatureLearner never;
  const int8_t h[4] = {1, 2, 3, 4};
  EXPECT_STATUS(never.begin_episode(h), StatusCode::kInvalidArgument);
  TinyLearner t;
  EXPECT_STATUS(t.learner.begin_episode(nullptr), StatusCode::kInvalidArgument);
  EXPECT_EQ(t.learner.incsfa().samples(), 0u);
}

void sfl_observe() {
  sf::rl::SlowFeatureLearner never;
  const int8_t h[4] = {1, 2, 3, 4};
  EXPECT_STATUS(never.observe(0, 0.0f, h, false, false), StatusCode::kInvalidArgument);
  TinyLearner t;
  ASSERT_TRUE(t.learner.begin_episode(h).is_ok());
  EXPECT_STATUS(t.learner.observe(2, 0.0f, h, false, false), StatusCode::kInvalidArgument);  // 2 actions
  EXPECT_STATUS(t.learner.observe(0, std::nanf(""), h, false, false), StatusCode::kInvalidArgument);
  EXPECT_STATUS(t.learner.observe(0, 0.0f, nullptr, false, false), StatusCode::kInvalidArgument);
  EXPECT_EQ(t.learner.env_steps(), 0u);
}

void sfl_greedy() {
  sf::rl::SlowFeatureLearner never;
  const int8_t h[4] = {1, 2, 3, 4};
  float q[2] = {kSentinel, kSentinel};
  EXPECT_EQ(never.greedy(h, q), 0u);
  TinyLearner t;
  EXPECT_EQ(t.learner.greedy(nullptr, q), 0u);  // before a snapshot / null: action 0, zero Q
  EXPECT_EQ(q[0], 0.0f);
}

void sfl_features() {
  // A state without a snapshot or null pointers: nothing written (the hot path has no Status).
  TinyLearner t;
  float f[2] = {kSentinel, kSentinel};
  t.learner.features(nullptr, f);
  EXPECT_TRUE(all_equal(f, 2, kSentinel));
  sf::rl::SlowFeatureLearner never;
  const int8_t h[4] = {1, 2, 3, 4};
  never.features(h, f);
  EXPECT_TRUE(all_equal(f, 2, kSentinel));
}

void sfl_act() {
  sf::rl::SlowFeatureLearner never;
  const int8_t h[4] = {1, 2, 3, 4};
  EXPECT_EQ(never.act(h), 0u);
  TinyLearner t;
  EXPECT_EQ(t.learner.act(nullptr), 0u);
}

void sfl_policy_blob_bytes() { EXPECT_GT(sf::rl::SlowFeatureLearner::policy_blob_bytes(tiny_learner()), 0u); }

void sfl_save_policy() {
  std::vector<uint8_t> out(sf::rl::SlowFeatureLearner::policy_blob_bytes(tiny_learner()), kSentinelByte);
  sf::rl::SlowFeatureLearner never;
  EXPECT_STATUS(never.save_policy(sf::Span<uint8_t>(out.data(), out.size())).status(), StatusCode::kInvalidArgument);
  TinyLearner t;  // no snapshot yet
  EXPECT_STATUS(t.learner.save_policy(sf::Span<uint8_t>(out.data(), out.size())).status(), StatusCode::kInvalidArgument);
  const int8_t h[4] = {1, 2, 3, 4}, h2[4] = {4, 3, 2, 1};
  ASSERT_TRUE(t.learner.begin_episode(h).is_ok());
  for (int i = 0; i < 4; ++i) ASSERT_TRUE(t.learner.observe(0, 0.0f, i % 2 ? h : h2, false, false).is_ok());
  EXPECT_STATUS(t.learner.save_policy(sf::Span<uint8_t>(out.data(), 40)).status(), StatusCode::kOutOfMemory);
  EXPECT_TRUE(t.learner.save_policy(sf::Span<uint8_t>(out.data(), out.size())).is_ok());
}

void sfl_load_policy() {
  sf::rl::SlowFeatureLearner never;
  const uint8_t junk[64] = {};
  EXPECT_STATUS(never.load_policy(sf::Span<const uint8_t>(junk, sizeof(junk))), StatusCode::kInvalidArgument);
  TinyLearner t;
  EXPECT_STATUS(t.learner.load_policy(sf::Span<const uint8_t>(junk, sizeof(junk))), StatusCode::kBadMagic);
  const std::vector<uint8_t> other = small_blob();
  EXPECT_STATUS(t.learner.load_policy(sf::Span<const uint8_t>(other.data(), other.size())), StatusCode::kWrongKind);
  EXPECT_FALSE(t.learner.has_snapshot());
}

void sfl_set_policy() {
  sf::rl::SlowFeatureLearner never;
  std::vector<float> mean(4, 0.0f), matrix(8, 0.1f), head(sf::rl::FeatureDqn::param_floats(tiny_head()), 0.2f);
  std::vector<double> values(2, 1.0);
  EXPECT_STATUS(never.set_policy(mean.data(), matrix.data(), values.data(), head.data()), StatusCode::kInvalidArgument);
  TinyLearner t;
  EXPECT_STATUS(t.learner.set_policy(nullptr, matrix.data(), values.data(), head.data()), StatusCode::kInvalidArgument);
  EXPECT_STATUS(t.learner.set_policy(mean.data(), matrix.data(), values.data(), nullptr), StatusCode::kInvalidArgument);
  matrix[5] = std::numeric_limits<float>::infinity();
  EXPECT_STATUS(t.learner.set_policy(mean.data(), matrix.data(), values.data(), head.data()), StatusCode::kCorrupt);
  EXPECT_FALSE(t.learner.has_snapshot());
}

void hil_encode_config() {
  uint8_t out[sf::rl::kHilConfigBytes];
  std::memset(out, kSentinelByte, sizeof(out));
  sf::rl::encode_hil_config(tiny_learner(), nullptr, out);  // null generators: nothing written
  EXPECT_TRUE(all_equal(out, sizeof(out), kSentinelByte));
}

void hil_decode_config() {
  sf::rl::SlowFeatureLearnerConfig c = tiny_learner();
  sf::Pcg32State g[3];
  uint8_t in[sf::rl::kHilConfigBytes];
  sf::Pcg32 a(1), b(2), d(3);
  const sf::Pcg32State s[3] = {a.state(), b.state(), d.state()};
  sf::rl::encode_hil_config(c, s, in);
  EXPECT_STATUS(sf::rl::decode_hil_config(nullptr, sizeof(in), &c, g), StatusCode::kInvalidArgument);
  EXPECT_STATUS(sf::rl::decode_hil_config(in, sizeof(in), nullptr, g), StatusCode::kInvalidArgument);
  EXPECT_STATUS(sf::rl::decode_hil_config(in, sizeof(in) - 1, &c, g), StatusCode::kCorrupt);
  in[0] = 'S';
  EXPECT_STATUS(sf::rl::decode_hil_config(in, sizeof(in), &c, g), StatusCode::kCorrupt);
  in[0] = sf::rl::kHilConfig;
  in[2] ^= 1;  // magic
  EXPECT_STATUS(sf::rl::decode_hil_config(in, sizeof(in), &c, g), StatusCode::kCorrupt);
  in[2] ^= 1;
  sf::rl::SlowFeatureLearnerConfig back;
  ASSERT_TRUE(sf::rl::decode_hil_config(in, sizeof(in), &back, g).is_ok());  // and the round trip
  EXPECT_EQ(back.replay_capacity, c.replay_capacity);
  EXPECT_EQ(back.head.hidden, c.head.hidden);
  EXPECT_EQ(g[2].state, s[2].state);
}

void sfa_agent_init() {
  sf::rl::SlowFeatureAgent agent;
  sf::quant::QuantPolicy invalid;  // no layers: refused by the runner's validation
  std::vector<uint64_t> inference(64), memory(sf::rl::SlowFeatureLearner::arena_bytes(tiny_learner()) / 8 + 1);
  sf::Arena arena(memory.data(), memory.size() * 8);
  sf::Pcg32 init(1), rng(2), act(3);
  EXPECT_STATUS(agent.init(invalid, sf::Span<uint8_t>(reinterpret_cast<uint8_t*>(inference.data()), 512),
                           sf::quant::KernelPath::kPortable, tiny_learner(), arena, init, rng, act),
                StatusCode::kInvalidArgument);
  invalid.transfer = true;
  EXPECT_STATUS(agent.init(invalid, sf::Span<uint8_t>(reinterpret_cast<uint8_t*>(inference.data()), 512),
                           sf::quant::KernelPath::kPortable, tiny_learner(), arena, init, rng, act),
                StatusCode::kInvalidArgument);
  EXPECT_FALSE(agent.in_episode());
}

void sfa_agent_begin_episode() {
  sf::rl::SlowFeatureAgent never;
  std::vector<uint8_t> frame(64 * 64 * 3, 7);
  uint32_t a = 77;
  EXPECT_STATUS(never.begin_episode(frame.data(), &a), StatusCode::kInvalidArgument);  // runner not initialised
  EXPECT_STATUS(never.begin_episode(nullptr, &a), StatusCode::kInvalidArgument);
  EXPECT_STATUS(never.begin_episode(frame.data(), nullptr), StatusCode::kInvalidArgument);
  EXPECT_EQ(a, 77u);
}

void sfa_agent_step() {
  sf::rl::SlowFeatureAgent never;
  std::vector<uint8_t> frame(64 * 64 * 3, 7);
  uint32_t a = 77;
  EXPECT_STATUS(never.step(0.0f, frame.data(), false, false, &a), StatusCode::kInvalidArgument);  // no episode
  EXPECT_STATUS(never.step(0.0f, nullptr, false, false, &a), StatusCode::kInvalidArgument);
  EXPECT_STATUS(never.step(0.0f, frame.data(), false, false, nullptr), StatusCode::kInvalidArgument);
  EXPECT_EQ(a, 77u);
}

void sfa_agent_greedy() {
  sf::rl::SlowFeatureAgent never;
  std::vector<uint8_t> frame(64 * 64 * 3, 7);
  uint32_t a = 77;
  EXPECT_STATUS(never.greedy(frame.data(), &a), StatusCode::kInvalidArgument);
  EXPECT_STATUS(never.greedy(nullptr, &a), StatusCode::kInvalidArgument);
  EXPECT_EQ(a, 77u);
}

const EntryPointCase kCases[] = {
    {"sf::Arena::Arena", arena_ctor},
    {"sf::Arena::allocate", arena_allocate},
    {"sf::Arena::allocate_array", arena_allocate_array},
    {"sf::Arena::rewind", arena_rewind},
    {"sf::status_code_name", status_code_name},
    {"sf::crc32_update", crc32_update},
    {"sf::dtype_size", dtype_size},
    {"sf::dtype_name", dtype_name},
    {"sf::BlobWriter::BlobWriter", blob_writer_ctor},
    {"sf::BlobWriter::add", blob_writer_add},
    {"sf::BlobWriter::finish", blob_writer_finish},
    {"sf::BlobReader::open", blob_reader_open},
    {"sf::BlobReader::record", blob_reader_record},
    {"sf::BlobReader::find", blob_reader_find},
    {"sf::BlobReader::read", blob_reader_read},
    {"sf::Pcg32::below", pcg32_below},
    {"sf::Pcg32::set_state", pcg32_set_state},
    // features
    {"sf::features::MomentsAccumulator::init", moments_init},
    {"sf::features::MomentsAccumulator::reset", moments_reset},
    {"sf::features::MomentsAccumulator::add", moments_add},
    {"sf::features::MomentsAccumulator::add_block", moments_add_block},
    {"sf::features::MomentsAccumulator::merge", moments_merge},
    {"sf::features::MomentsAccumulator::covariance", moments_covariance},
    {"sf::features::MomentsAccumulator::derivative_moment", moments_derivative_moment},
    {"sf::features::fit_pca", fit_pca},
    {"sf::features::fit_sfa", fit_sfa},
    {"sf::features::fit_pca_fixed", fit_pca_fixed},  // header template: not in nm
    {"sf::features::fit_sfa_fixed", fit_sfa_fixed},  // header template: not in nm
    {"sf::features::project_rows_gemm", project_rows_gemm},
    {"sf::features::jacobi_eigen_symmetric", jacobi},
    {"sf::features::IncSfa::init", incsfa_init},
    {"sf::features::IncSfa::update", incsfa_update},
    {"sf::features::IncSfa::features", incsfa_features},
    {"sf::features::IncSfa::export_projection", incsfa_export_projection},
    {"sf::features::Projection::allocate", projection_allocate},
    {"sf::features::Projection::apply", projection_apply},
    {"sf::features::Projection::apply_rows", projection_apply_rows},
    {"sf::features::projection_method_name", projection_method_name},
    {"sf::features::save_projection", save_projection},
    {"sf::features::peek_projection", peek_projection},
    {"sf::features::load_projection", load_projection},
    {"sf::features::QuantizedProjection::init", qprojection_init},
    {"sf::features::QuantizedProjection::apply", qprojection_apply},
    {"sf::features::QuantizedProjection::error_bound", qprojection_error_bound},
    // nn
    {"sf::nn::check_cnn_shape", check_cnn_shape},
    {"sf::nn::CnnWorkspace::init", cnn_workspace_init},
    {"sf::nn::GemmScratch::init", gemm_scratch_init},
    {"sf::nn::cnn_check_call", cnn_check_call},
    {"sf::nn::cnn_forward", cnn_forward},
    {"sf::nn::cnn_backward", cnn_backward},
    {"sf::nn::cnn_load_frames", cnn_load_frames},
    {"sf::nn::cnn_init_params", cnn_init_params},
    {"sf::nn::cnn_tensor_name", cnn_tensor_name},
    {"sf::nn::gemm_f32", gemm_f32},
    {"sf::nn::im2col_f32", im2col_f32},
    {"sf::nn::col2im_f32", col2im_f32},
    {"sf::nn::conv2d_f32_forward", conv2d_f32_forward},
    {"sf::nn::conv2d_f32_backward", conv2d_f32_backward},
    {"sf::nn::linear_f32_forward", linear_f32_forward},
    {"sf::nn::linear_f32_backward", linear_f32_backward},
    {"sf::nn::linear_f32_backward_input", linear_f32_backward_input},
    {"sf::nn::linear_weight_grad_sq", linear_weight_grad_sq},
    {"sf::nn::linear_adam_f32", linear_adam_f32},
    {"sf::nn::relu_f32_forward", relu_f32_forward},
    {"sf::nn::relu_f32_backward", relu_f32_backward},
    {"sf::nn::huber_f32_forward", huber_f32_forward},
    {"sf::nn::huber_f32_backward", huber_f32_backward},
    {"sf::nn::adam_f32_step", adam_f32_step},
    {"sf::nn::adam_f32_step_and_clear", adam_f32_step_and_clear},
    {"sf::nn::grad_norm_f32", grad_norm_f32},
    {"sf::nn::SerialFor::run", serial_for_run},  // inline: not in nm
    // rl
    {"sf::rl::ReplayBuffer::init", replay_init},
    {"sf::rl::ReplayBuffer::begin_episode", replay_begin_episode},
    {"sf::rl::ReplayBuffer::add_step", replay_add_step},
    {"sf::rl::ReplayBuffer::sample_index", replay_sample_index},
    {"sf::rl::ReplayBuffer::get", replay_get},
    {"sf::rl::ReplayBuffer::n_step_return", replay_n_step_return},
    {"sf::rl::ReplayBuffer::cursor", replay_cursor},
    {"sf::rl::ReplayBuffer::set_cursor", replay_set_cursor},
    {"sf::rl::DqnAgent::init", dqn_init},
    {"sf::rl::DqnAgent::greedy", dqn_greedy},
    {"sf::rl::DqnAgent::act_with_epsilon", dqn_act_with_epsilon},
    {"sf::rl::DqnAgent::act", dqn_act},
    {"sf::rl::DqnAgent::begin_episode", dqn_begin_episode},
    {"sf::rl::DqnAgent::observe", dqn_observe},
    {"sf::rl::DqnAgent::train_step", dqn_train_step},
    {"sf::rl::DqnAgent::update_target", dqn_update_target},
    {"sf::rl::DqnAgent::soft_update_target", dqn_soft_update_target},
    {"sf::rl::DqnAgent::save", dqn_save},
    {"sf::rl::DqnAgent::load", dqn_load},
    {"sf::rl::FeatureDqn::arena_bytes", feature_dqn_arena_bytes},
    {"sf::rl::FeatureDqn::init", feature_dqn_init},
    {"sf::rl::FeatureDqn::q_values", feature_dqn_q_values},
    {"sf::rl::FeatureDqn::greedy", feature_dqn_greedy},
    {"sf::rl::FeatureDqn::train_batch", feature_dqn_train_batch},
    {"sf::rl::FeatureDqn::update_target", feature_dqn_update_target},
    {"sf::rl::FeatureDqn::load_online", feature_dqn_load_online},
    {"sf::rl::SlowFeatureLearner::arena_bytes", sfl_arena_bytes},
    {"sf::rl::SlowFeatureLearner::init", sfl_init},
    {"sf::rl::SlowFeatureLearner::begin_episode", sfl_begin_episode},
    {"sf::rl::SlowFeatureLearner::observe", sfl_observe},
    {"sf::rl::SlowFeatureLearner::greedy", sfl_greedy},
    {"sf::rl::SlowFeatureLearner::features", sfl_features},
    {"sf::rl::SlowFeatureLearner::act", sfl_act},
    {"sf::rl::SlowFeatureLearner::policy_blob_bytes", sfl_policy_blob_bytes},
    {"sf::rl::SlowFeatureLearner::save_policy", sfl_save_policy},
    {"sf::rl::SlowFeatureLearner::load_policy", sfl_load_policy},
    {"sf::rl::SlowFeatureLearner::set_policy", sfl_set_policy},
    {"sf::rl::encode_hil_config", hil_encode_config},
    {"sf::rl::decode_hil_config", hil_decode_config},
    {"sf::rl::SlowFeatureAgent::init", sfa_agent_init},
    {"sf::rl::SlowFeatureAgent::begin_episode", sfa_agent_begin_episode},
    {"sf::rl::SlowFeatureAgent::step", sfa_agent_step},
    {"sf::rl::SlowFeatureAgent::greedy", sfa_agent_greedy},
};

// Defined functions that take no argument that can be wrong, or are private helpers of a
// class whose public entry points have cases. Each with the reason.
struct CannotFail {
  const char* entry_point;
  const char* reason;
};
const CannotFail kCannotFail[] = {
    {"sf::Pcg32::Pcg32", "any seed and stream are valid"},
    {"sf::Pcg32::next_u32", "no arguments"},
    {"sf::Pcg32::uniform", "no arguments (the lo/hi overload is inline arithmetic)"},
    {"sf::Pcg32::uniform_double", "no arguments"},
    {"sf::Pcg32::normal", "no arguments"},
    {"sf::Pcg32::state", "no arguments"},
    {"sf::enable_flush_to_zero", "no arguments"},
    {"sf::flush_to_zero_enabled", "no arguments"},
    {"sf::features::IncSfa::arena_bytes", "a size query; init() refuses what would not fit"},
    {"sf::features::IncSfa::amnesic", "private helper of update()"},
    {"sf::features::IncSfa::update_rank", "private helper of init()/update()"},
    {"sf::features::Projection::arena_bytes", "a size query; allocate() refuses what would not fit"},
    {"sf::features::QuantizedProjection::arena_bytes", "a size query; init() refuses what would not fit"},
    {"sf::features::projection_blob_bytes", "a size query; save_projection() checks the buffer"},
    {"sf::nn::clip_scale", "arithmetic on two floats (optim.h says what a NaN norm gives)"},
    {"sf::rl::DqnAgent::run_task", "private: ParallelFor task of train_step()"},
    {"sf::rl::DqnAgent::run_reduce", "private: ParallelFor task of train_step()"},
    {"sf::rl::DqnAgent::run_adam", "private: ParallelFor task of train_step()"},
    {"sf::rl::DqnAgent::train_rows", "private: per-task part of train_step()"},
    {"sf::rl::ReplayBuffer::write_slot", "private helper of begin_episode()/add_step()"},
    {"sf::rl::FeatureDqn::forward", "private: the forward pass of q_values()/greedy()/train_batch()"},
    {"sf::rl::SlowFeatureLearner::see", "private: the IncSFA update of begin_episode()/observe()"},
    {"sf::rl::SlowFeatureLearner::train", "private: the gradient step of observe()"},
};

// Written while branches int8 and bf16 add firmware_core code (issue 11 landed in parallel):
// their functions and new source files are listed here so that merging them keeps CI green,
// and each still needs a row in kCases. Remove an entry once it has one; add nothing new here.
const CannotFail kPendingOtherBranches[] = {
    {"pending-source:kernels.cpp", "branch int8: sf::quant kernels (return Status already)"},
    {"pending-source:kernels_arm_dsp.cpp", "branch int8"},
    {"pending-source:kernels_avx512.cpp", "branch int8"},
    {"pending-source:model.cpp", "branch int8"},
    {"pending-source:policy_runner.cpp", "branch int8"},
    {"pending-source:quantize.cpp", "branch int8"},
    {"pending-source:requant.cpp", "branch int8"},
    {"pending-source:cnn_bf16.cpp", "branch bf16"},
    {"pending-source:layers_bf16.cpp", "branch bf16"},
    {"pending-source:bf16.cpp", "branch bf16"},
    {"pending-source:gemm_bf16.cpp", "branch bf16"},
    {"pending-source:optim_bf16.cpp", "branch bf16"},
    {"pending-source:precision.cpp", "branch bf16"},
    {"sf::nn::cnn_flatten", "branch bf16 (cnn.cpp)"},
    {"sf::nn::cnn_unflatten", "branch bf16 (cnn.cpp)"},
    {"sf::nn::cnn_hidden_forward", "branch bf16 (cnn.cpp)"},
    {"sf::nn::cnn_hidden_backward", "branch bf16 (cnn.cpp)"},
    {"sf::nn::AdamCoefficients::at", "branch bf16 (optim.cpp)"},
    {"sf::nn::adam_f32_apply", "branch bf16 (optim.cpp)"},
    {"sf::rl::DqnAgent::refresh_bf16", "branch bf16 (dqn.cpp)"},
    {"sf::rl::DqnAgent::saved_precision", "branch bf16 (dqn.cpp)"},
};

TEST(EntryPoints, EveryCaseRejectsBadArgumentsAndLeavesOutputsUntouched) {
  for (const EntryPointCase& c : kCases) {
    SCOPED_TRACE(c.entry_point);
    c.run();
  }
}

TEST(EntryPoints, TablesNameEachFunctionOnce) {
  std::vector<const char*> names;
  for (const EntryPointCase& c : kCases) names.push_back(c.entry_point);
  for (const CannotFail& c : kCannotFail) {
    EXPECT_NE(std::strlen(c.reason), 0u) << c.entry_point;
    names.push_back(c.entry_point);
  }
  for (const CannotFail& c : kPendingOtherBranches) names.push_back(c.entry_point);
  for (size_t i = 0; i < names.size(); ++i)
    for (size_t j = i + 1; j < names.size(); ++j) EXPECT_STRNE(names[i], names[j]) << "listed twice";
}

}  // namespace
