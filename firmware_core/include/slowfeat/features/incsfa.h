// IncSFA: incremental slow feature analysis (Kompella, Luciw & Schmidhuber 2012, "Incremental
// Slow Feature Analysis: Adaptive Low-Complexity Slow Feature Updating from High-Dimensional
// Input Streams", Neural Computation 24(11)). One update per sample, fixed memory, no heap:
//
//  1. amnesic mean            xbar <- w1 xbar + w2 x;   u = x - xbar
//  2. CCIPCA (Weng et al. 2003) with amnesic averaging, K = whitening_dim components:
//        v_j <- w1 v_j + w2 (r . v_j / |v_j|) r,   r <- r - (r . v_j/|v_j|) v_j/|v_j|
//     with r = u for j = 1; lambda_j = |v_j|. Whitened signal z_j = (u . v_j/|v_j|) / sqrt(lambda_j).
//  3. derivative zdot = z[t] - z[t-1] (none across end_trajectory()).
//  4. minor-component analysis (Peng & Yi 2006) with sequential addition, k = output_dim:
//        w_j <- (1.5 - eta_j) w_j - eta_j C_j w_j,   w_j <- w_j / |w_j|,
//        C_j = zdot zdot^T + gamma sum_{i<j} w_i w_i^T,   eta_j = eta / (1 + 1.2 j)
//     evaluated as zdot (zdot . w_j) + gamma sum_i w_i (w_i . w_j): no K x K matrix is built.
//  Slow features: y = W diag(lambda^-1/2) V^T (x - xbar), slowest first; delta_j is a
//  running average of (w_j . zdot)^2 (weight max(1/n, delta_rate): forgets the transient).
//
// Amnesic weights (as in MDP's CCIPCANode): for the n-th sample, w1 = (n - 1 - l)/n,
// w2 = (1 + l)/n with l = 0 for n < n1, c (n - n1)/(n2 - n1) for n1 <= n < n2, and
// c + (n - n2)/m beyond: the estimate forgets old data at a rate that keeps growing, so it can
// follow a change in the input statistics.
//
// gamma must exceed the largest eigenvalue of the whitened-derivative covariance, or the
// sequential addition does not push found components out of the minor subspace. For whitened
// z, E[zdot zdot^T] = 2 I - (R + R^T) with R the lag-1 autocorrelation, whose eigenvalues
// are at most 4; the default 5 leaves a margin for whitening error early on. (MDP's MCANode
// default gamma = 1 is smaller than that bound.)
//
// Whitening rank from the measured spectrum: a CCIPCA component whose eigenvalue estimate is
// below rank_threshold x the largest one (a direction the input does not vary in: dead ReLU
// units, a constant code, or more components than the input has directions) is not whitened.
// Its 1/sqrt(lambda) would blow float rounding noise up into a large, nearly constant signal,
// which MCA takes for the slowest feature. Such components give z_j = 0, the MCA vectors
// live in the span of the kept ones, and outputs beyond the kept rank are 0. The caller gives
// whitening_dim as the most components it can afford (the memory); the rank in use,
// whitening_rank(), follows the spectrum as it is learned.
//
// Arithmetic: plain loops in a fixed order (four partial sums per dot product), so that a
// build without floating-point contraction (-ffp-contract=off, as firmware_core compiles this
// file) gives the same bits on every IEEE-754 target: the host and the Cortex-M7 agree.
//
// Cost per sample: about 6 D K + 8 K k flops plus the deflation sum, 4 K k^2 flops when
// applied every sample (deflation_step = 0), about 2 K k with the default amortisation.
// Memory: arena_bytes(params) (floats: D*K + k*K + 3 D + 5 K + 3 k, K bytes, plus alignment).
#pragma once

#include <cstddef>
#include <cstdint>

#include "slowfeat/core/arena.h"
#include "slowfeat/core/rng.h"
#include "slowfeat/core/status.h"
#include "slowfeat/features/projection.h"

namespace sf {
namespace features {

struct IncSfaParams {
  uint32_t input_dim = 0;      // D
  uint32_t whitening_dim = 0;  // K, CCIPCA components (k <= K <= D); 0 means min(D, 2 k)
  uint32_t output_dim = 0;     // k
  float amnesic_n1 = 20.0f;    // amnesic averaging (n1, n2, m, c): MDP's defaults
  float amnesic_n2 = 200.0f;
  float amnesic_m = 2000.0f;
  float amnesic_c = 3.0f;
  float mca_eta = 0.05f;       // MCA learning rate (component j uses eta / (1 + 1.2 j))
  float gamma = 5.0f;          // sequential-addition constant, > max eig of E[zdot zdot^T]
  float init_scale = 0.1f;     // initial CCIPCA and MCA vectors: N(0, init_scale^2) entries
  float delta_rate = 1e-3f;    // delta estimates: running mean with weight max(1/n, delta_rate)
  // Amortised sequential addition. The deflation term of component j costs O(K j) per
  // update, O(K k^2) for all k: the bulk of the work for k = 100. Its step eta_j gamma is
  // small (and shrinks with j), so it is applied every S_j = floor(deflation_step /
  // (eta_j gamma)) samples (staggered over j) with the step S_j eta_j gamma, i.e. the same
  // push per sample on average, at most deflation_step per application. Cost drops to
  // O(K k). 0 applies it at every sample (the textbook rule).
  float deflation_step = 0.5f;
  // Components with lambda_j <= rank_threshold * max lambda are not whitened (see above);
  // 0 keeps every component (the caller guarantees K <= the input's rank). The floor is not
  // float rounding: the amnesic CCIPCA estimates of the leading components carry a few per
  // cent of noise, whose square leaks into the components after them, so an empty direction
  // reads 2.5e-4 .. 5.4e-4 x the largest eigenvalue on the corridor test's code (and the
  // first real one 0.046 x): the default sits between.
  float rank_threshold = 2e-3f;
};

class IncSfa {
 public:
  static size_t arena_bytes(const IncSfaParams& params);
  // Carves all state from `arena` and draws the initial vectors from `rng`. Checks every
  // parameter once here (dims 0 < k <= K <= D, each float finite and in its range, state
  // that fits the address space: kInvalidArgument; arena too small: kOutOfMemory), so the
  // per-sample calls below check only their pointers. A refused init leaves the object as it
  // was (the arena may have handed out part of the blocks).
  Status init(const IncSfaParams& params, Arena& arena, Pcg32& rng);

  // One sample (D floats). NaN/Inf returns kNumerical and changes nothing; a null x or a
  // call before init() returns kInvalidArgument.
  Status update(const float* x);
  // The next sample starts a new trajectory (no derivative across the boundary).
  void end_trajectory() { has_prev_ = false; }

  // Current slow features y[k] of x; uses internal scratch (not thread-safe), no heap. Does
  // nothing (y untouched) for a null x or y or before a successful init().
  void features(const float* x, float* y);
  // Writes the current linear map (mean, k x D matrix, delta estimates) into `out`, which
  // must have D and k of this object (kShapeMismatch) and spans that hold them (kOutOfMemory);
  // kInvalidArgument before init().
  Status export_projection(Projection& out) const;

  const IncSfaParams& params() const { return p_; }
  uint64_t samples() const { return n_; }
  uint64_t derivative_updates() const { return nd_; }
  const float* pca_eigenvalues() const { return lambda_; }  // K CCIPCA eigenvalue estimates
  const float* deltas() const { return delta_; }             // k running slowness estimates
  // CCIPCA components whitened at the last update (eigenvalue above the rank threshold).
  uint32_t whitening_rank() const { return rank_; }
  bool component_active(uint32_t j) const { return active_ && j < p_.whitening_dim && active_[j] != 0; }

 private:
  void amnesic(double n, float* w_old, float* w_new) const;
  void update_rank();

  IncSfaParams p_{};
  uint64_t n_ = 0;
  uint64_t nd_ = 0;
  bool has_prev_ = false;
  float* mean_ = nullptr;   // [D]
  float* u_ = nullptr;      // [D] centred sample
  float* r_ = nullptr;      // [D] CCIPCA residual
  float* v_ = nullptr;      // [K x D] unnormalised CCIPCA vectors (rows)
  float* vsq_ = nullptr;    // [K] |v_j|^2
  float* lambda_ = nullptr; // [K] |v_j|
  float* z_ = nullptr;      // [K] whitened sample
  float* zprev_ = nullptr;  // [K]
  float* zdot_ = nullptr;   // [K]
  float* w_ = nullptr;      // [k x K] MCA vectors (rows, unit norm)
  float* g_ = nullptr;      // [k] scratch dot products
  float* delta_ = nullptr;  // [k]
  float* y_ = nullptr;      // [k] scratch
  uint8_t* active_ = nullptr;  // [K] 1 = whitened
  uint32_t rank_ = 0;
};

}  // namespace features
}  // namespace sf
