// Self-test suite for slowfeat/features on the controller (and the host): IncSFA converges to
// the exact SFA of the same stream (fixed-size solver, no heap), a projection survives the
// blob round trip, and the Q15 apply stays within its error bound. Small D so that it runs
// in a few seconds under emulation.
#include <cmath>

#include "check.h"
#include "slowfeat/core/arena.h"
#include "slowfeat/core/blob.h"
#include "slowfeat/core/rng.h"
#include "slowfeat/features/batch_fixed.h"
#include "slowfeat/features/incsfa.h"
#include "slowfeat/features/moments.h"
#include "slowfeat/features/projection.h"
#include "suites.h"

namespace sf {
namespace selftest {

namespace {

constexpr uint32_t kD = 8;
constexpr uint32_t kSources = 5;
constexpr uint32_t kK = 3;
constexpr uint32_t kSamples = 30000;

// x[t] = sum_s sin(2 pi f_s t + phi_s) A[s] + noise: source 0 is the slowest.
struct Stream {
  float mix[kSources][kD];
  double phase[kSources];
  Pcg32 noise{77u};
  void init(Pcg32& rng) {
    for (auto& row : mix)
      for (float& v : row) v = rng.normal();
    for (double& p : phase) p = rng.uniform_double(0.0, 6.283185307179586);
  }
  void sample(uint32_t t, float* x) {
    for (uint32_t d = 0; d < kD; ++d) x[d] = 0.05f * noise.normal();
    double f = 0.004;
    for (uint32_t s = 0; s < kSources; ++s, f *= 2.3) {
      const float v = static_cast<float>(std::sin(6.283185307179586 * f * t + phase[s]));
      for (uint32_t d = 0; d < kD; ++d) x[d] += v * mix[s][d];
    }
  }
};

struct CorrSums {
  double a = 0, b = 0, aa = 0, bb = 0, ab = 0, n = 0;
  void add(double x, double y) {
    a += x;
    b += y;
    aa += x * x;
    bb += y * y;
    ab += x * y;
    n += 1;
  }
  double corr() const {
    const double ca = aa - a * a / n, cb = bb - b * b / n, cab = ab - a * b / n;
    return cab / std::sqrt(ca * cb);
  }
};

alignas(64) uint8_t g_memory[64 * 1024];
features::FixedWorkspace<kD> g_ws;

void check_incsfa_and_projection(Checker& c) {
  Arena arena(g_memory, sizeof(g_memory));
  Pcg32 rng(2026u);
  Stream stream;
  stream.init(rng);
  // Exact SFA and IncSFA see the same stream.
  Span<double> mstore = arena.allocate_array<double>(features::MomentsAccumulator::storage_doubles(kD));
  features::MomentsAccumulator moments;
  SF_CHECK(c, moments.init(mstore, kD).is_ok());
  features::IncSfaParams params;
  params.input_dim = kD;
  params.whitening_dim = kD;
  params.output_dim = kK;
  features::IncSfa inc;
  SF_CHECK(c, inc.init(params, arena, rng).is_ok());
  SF_CHECK(c, arena.used() <= features::MomentsAccumulator::storage_doubles(kD) * sizeof(double) +
                                  features::IncSfa::arena_bytes(params));
  float x[kD];
  bool ok = true;
  for (uint32_t t = 0; t < kSamples; ++t) {
    stream.sample(t, x);
    ok = ok && moments.add(x).is_ok() && inc.update(x).is_ok();
  }
  SF_CHECK(c, ok);

  Result<features::Projection> exact = features::Projection::allocate(arena, kD, kK);
  Result<features::Projection> online = features::Projection::allocate(arena, kD, kK);
  SF_CHECK(c, exact.is_ok() && online.is_ok());
  if (!exact.is_ok() || !online.is_ok()) return;
  features::FitOptions opt;
  opt.k = kK;
  features::FitReport report;
  SF_CHECK(c, features::fit_sfa_fixed<kD>(moments, opt, g_ws, exact.value(), &report).is_ok());
  SF_CHECK(c, report.rank == kD);
  SF_CHECK(c, inc.export_projection(online.value()).is_ok());
  SF_CHECK(c, exact.value().values[0] < exact.value().values[1]);

  // Blob round trip of the online projection.
  const size_t blob_bytes = features::projection_blob_bytes(kD, kK);
  Span<uint8_t> blob = arena.allocate_array<uint8_t>(blob_bytes);
  const Result<size_t> written = features::save_projection(online.value(), blob);
  SF_CHECK(c, written.is_ok() && written.value() == blob_bytes);
  const Result<BlobReader> reader = BlobReader::open(blob, features::kProjectionBlobKind);
  SF_CHECK(c, reader.is_ok());
  Result<features::Projection> loaded = features::Projection::allocate(arena, kD, kK);
  SF_CHECK(c, loaded.is_ok() && features::load_projection(reader.value(), loaded.value()).is_ok());
  SF_CHECK(c, loaded.value().method == features::ProjectionMethod::kIncSfa);

  features::QuantizedProjection q;
  SF_CHECK(c, q.init(loaded.value(), arena).is_ok());

  // Correlation of IncSFA (loaded from the blob) with exact SFA, on fresh samples of the
  // stream; and the Q15 error against the float apply and its bound.
  CorrSums sums[kK];
  float ye[kK], yo[kK], yq[kK], bound[kK];
  bool within = true;
  float max_err = 0;
  for (uint32_t t = kSamples; t < kSamples + 4000; ++t) {
    stream.sample(t, x);
    exact.value().apply(x, ye);
    loaded.value().apply(x, yo);
    q.apply(x, yq);
    q.error_bound(x, bound);
    for (uint32_t j = 0; j < kK; ++j) {
      sums[j].add(ye[j], yo[j]);
      const float err = std::fabs(yq[j] - yo[j]);
      within = within && err <= bound[j] + 1e-5f * (1.0f + std::fabs(yo[j]));
      max_err = err > max_err ? err : max_err;
    }
  }
  for (uint32_t j = 0; j < kK; ++j) {
    const double r = std::fabs(sums[j].corr());
    if (!SF_CHECK(c, r > 0.95)) {
      c.print("  incsfa |corr| component ");
      c.print_uint(j);
      c.print(": ");
      c.print_float(r);
      c.print("\n");
    }
  }
  SF_CHECK(c, within);
  SF_CHECK(c, max_err > 0.0f);
}

}  // namespace

void run_features_checks(Checker& c) {
  c.begin_suite("features");
  check_incsfa_and_projection(c);
}

}  // namespace selftest
}  // namespace sf
