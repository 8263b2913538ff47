// Helpers shared by the feature tests: correlations, synthetic slow signals.
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

#include "slowfeat/core/arena.h"
#include "slowfeat/core/rng.h"
#include "slowfeat/features/projection.h"

namespace sf {
namespace test {

// A projection together with the memory it lives in (tests only: the library never owns memory).
struct OwnedProjection {
  std::vector<uint8_t> memory;
  features::Projection proj;
};

// Storage for one D x k projection, plus `extra_bytes` of arena after it for the caller.
inline OwnedProjection owned_projection(uint32_t d, uint32_t k, size_t extra_bytes = 0) {
  OwnedProjection o;
  o.memory.resize(features::Projection::arena_bytes(d, k) + extra_bytes);
  Arena arena(o.memory.data(), o.memory.size());
  o.proj = features::Projection::allocate(arena, d, k).value();
  return o;
}

// Pearson correlation of column a of A (rows x ca) and column b of B (rows x cb), row-major.
template <typename TA, typename TB>
double column_corr(const TA* a, size_t ca, size_t ia, const TB* b, size_t cb, size_t ib, size_t rows) {
  double ma = 0, mb = 0;
  for (size_t r = 0; r < rows; ++r) {
    ma += a[r * ca + ia];
    mb += b[r * cb + ib];
  }
  ma /= rows;
  mb /= rows;
  double sab = 0, saa = 0, sbb = 0;
  for (size_t r = 0; r < rows; ++r) {
    const double da = a[r * ca + ia] - ma, db = b[r * cb + ib] - mb;
    sab += da * db;
    saa += da * da;
    sbb += db * db;
  }
  return sab / std::sqrt(saa * sbb);
}

// Sources: sinusoids of increasing frequency (source 0 slowest); x = s M + noise.
struct MixedSines {
  std::vector<float> x;        // T x D
  std::vector<double> sources; // T x S
  size_t rows = 0, dim = 0, n_sources = 0;
};

inline MixedSines make_mixed_sines(size_t rows, size_t dim, size_t n_sources, double noise, Pcg32& rng,
                                   double base_freq = 0.002) {
  MixedSines m;
  m.rows = rows;
  m.dim = dim;
  m.n_sources = n_sources;
  std::vector<double> mix(n_sources * dim);
  for (double& v : mix) v = rng.normal();
  std::vector<double> phase(n_sources);
  for (double& p : phase) p = rng.uniform_double(0, 6.283185307179586);
  m.x.resize(rows * dim);
  m.sources.resize(rows * n_sources);
  for (size_t t = 0; t < rows; ++t) {
    for (size_t s = 0; s < n_sources; ++s)
      m.sources[t * n_sources + s] =
          std::sin(6.283185307179586 * base_freq * std::pow(2.3, static_cast<double>(s)) * t + phase[s]);
    for (size_t d = 0; d < dim; ++d) {
      double v = noise * rng.normal();
      for (size_t s = 0; s < n_sources; ++s) v += m.sources[t * n_sources + s] * mix[s * dim + d];
      m.x[t * dim + d] = static_cast<float>(v);
    }
  }
  return m;
}

}  // namespace test
}  // namespace sf
