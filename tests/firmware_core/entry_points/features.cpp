// Bad-argument cases of sf::features (features/).
#include "entry_points.h"

#include "slowfeat/core/rng.h"
#include "slowfeat/features/batch.h"
#include "slowfeat/features/batch_fixed.h"
#include "slowfeat/features/incsfa.h"
#include "slowfeat/features/jacobi.h"
#include "slowfeat/features/moments.h"
#include "slowfeat/features/projection.h"

namespace sf_entry_points {
namespace {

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

const EntryPointCase kCases[] = {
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
};

const CannotFail kCannotFail[] = {
    {"sf::features::IncSfa::arena_bytes", "a size query; init() refuses what would not fit"},
    {"sf::features::IncSfa::amnesic", "private helper of update()"},
    {"sf::features::IncSfa::update_rank", "private helper of init()/update()"},
    {"sf::features::Projection::arena_bytes", "a size query; allocate() refuses what would not fit"},
    {"sf::features::QuantizedProjection::arena_bytes", "a size query; init() refuses what would not fit"},
    {"sf::features::projection_blob_bytes", "a size query; save_projection() checks the buffer"},
};

}  // namespace

ModuleTables features_entry_points() { return ModuleTables{"features", kCases, {}, kCannotFail}; }

}  // namespace sf_entry_points
