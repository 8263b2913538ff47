// IncSFA update (see incsfa.h for the equations and their sources).
#include "slowfeat/features/incsfa.h"

#include <cmath>
#include <cstring>

#include "slowfeat/core/fixed_order.h"

namespace sf {
namespace features {

namespace {

constexpr float kTiny = 1e-30f;

IncSfaParams resolved(const IncSfaParams& p) {
  IncSfaParams q = p;
  if (q.whitening_dim == 0) q.whitening_dim = q.input_dim < 2 * q.output_dim ? q.input_dim : 2 * q.output_dim;
  return q;
}

float dot(const float* a, const float* b, uint32_t n) { return dot_fixed_order(a, b, n); }

float squared_norm(const float* a, uint32_t n) { return dot(a, a, n); }

}  // namespace

size_t IncSfa::arena_bytes(const IncSfaParams& params) {
  const IncSfaParams p = resolved(params);
  const size_t d = p.input_dim, kw = p.whitening_dim, k = p.output_dim;
  return 3 * Arena::worst_case_bytes(d * sizeof(float)) + Arena::worst_case_bytes(kw * d * sizeof(float)) +
         5 * Arena::worst_case_bytes(kw * sizeof(float)) + Arena::worst_case_bytes(k * kw * sizeof(float)) +
         3 * Arena::worst_case_bytes(k * sizeof(float)) + Arena::worst_case_bytes(kw);
}

Status IncSfa::init(const IncSfaParams& params, Arena& arena, Pcg32& rng) {
  const IncSfaParams p = resolved(params);
  if (p.input_dim == 0 || p.output_dim == 0 || p.output_dim > p.whitening_dim || p.whitening_dim > p.input_dim)
    return Status(StatusCode::kInvalidArgument, "incsfa: need 0 < k <= whitening_dim <= D");
  // The largest block is K x D floats; arena_bytes() is size_t arithmetic (32 bits on the M7).
  if (static_cast<uint64_t>(p.whitening_dim) * p.input_dim > (static_cast<size_t>(-1) / sizeof(float)) / 8)
    return Status(StatusCode::kInvalidArgument, "incsfa: K x D too large for this address space");
  const float floats[] = {p.amnesic_n1, p.amnesic_n2, p.amnesic_m,  p.amnesic_c,     p.mca_eta,
                          p.gamma,      p.init_scale, p.delta_rate, p.deflation_step, p.rank_threshold};
  for (float f : floats)
    if (!std::isfinite(f)) return Status(StatusCode::kInvalidArgument, "incsfa: a parameter is NaN or Inf");
  if (!(p.mca_eta > 0 && p.mca_eta < 0.5f) || !(p.gamma > 0) || !(p.init_scale > 0) ||
      !(p.delta_rate > 0 && p.delta_rate <= 1) || !(p.deflation_step >= 0 && p.deflation_step <= 1) ||
      !(p.rank_threshold >= 0 && p.rank_threshold < 1))
    return Status(StatusCode::kInvalidArgument,
                  "incsfa: need 0 < eta < 0.5, gamma > 0, init_scale > 0, 0 < delta_rate <= 1, 0 <= deflation_step <= 1, "
                  "0 <= rank_threshold < 1");
  if (!(p.amnesic_n1 >= 1 && p.amnesic_n2 > p.amnesic_n1 && p.amnesic_m > 0 && p.amnesic_c >= 0 &&
        p.amnesic_c < p.amnesic_n1 - 1))
    return Status(StatusCode::kInvalidArgument, "incsfa: need 1 <= n1 < n2, m > 0, 0 <= c < n1 - 1");
  const uint32_t d = p.input_dim, kw = p.whitening_dim, k = p.output_dim;
  float* blocks[13];
  const size_t sizes[13] = {d, d, d, static_cast<size_t>(kw) * d, kw, kw, kw, kw, kw, static_cast<size_t>(k) * kw, k, k, k};
  for (int i = 0; i < 13; ++i) {
    Span<float> s = arena.allocate_array<float>(sizes[i]);
    if (s.empty()) return Status(StatusCode::kOutOfMemory, "incsfa: arena too small");
    blocks[i] = s.data();
  }
  Span<uint8_t> active = arena.allocate_array<uint8_t>(kw);
  if (active.empty()) return Status(StatusCode::kOutOfMemory, "incsfa: arena too small");
  mean_ = blocks[0];
  u_ = blocks[1];
  r_ = blocks[2];
  v_ = blocks[3];
  vsq_ = blocks[4];
  lambda_ = blocks[5];
  z_ = blocks[6];
  zprev_ = blocks[7];
  zdot_ = blocks[8];
  w_ = blocks[9];
  g_ = blocks[10];
  delta_ = blocks[11];
  y_ = blocks[12];
  active_ = active.data();
  p_ = p;
  n_ = 0;
  nd_ = 0;
  has_prev_ = false;
  std::memset(mean_, 0, d * sizeof(float));
  for (uint32_t j = 0; j < kw; ++j) {
    float* v = v_ + static_cast<size_t>(j) * d;
    double sq = 0;
    for (uint32_t i = 0; i < d; ++i) {
      v[i] = p.init_scale * rng.normal();
      sq += static_cast<double>(v[i]) * v[i];
    }
    vsq_[j] = static_cast<float>(sq);
    lambda_[j] = std::sqrt(vsq_[j]);
    zprev_[j] = 0;
  }
  for (uint32_t j = 0; j < k; ++j) {
    float* w = w_ + static_cast<size_t>(j) * kw;
    for (uint32_t i = 0; i < kw; ++i) w[i] = p.init_scale * rng.normal();
    const float norm = std::sqrt(squared_norm(w, kw));
    for (uint32_t i = 0; i < kw; ++i) w[i] /= norm;
    delta_[j] = 0;
  }
  update_rank();
  return Status::ok();
}

void IncSfa::amnesic(double i, float* w_old, float* w_new) const {
  double l = 0;
  if (i < p_.amnesic_n1) {
    l = 0;
  } else if (i < p_.amnesic_n2) {
    l = p_.amnesic_c * (i - p_.amnesic_n1) / (p_.amnesic_n2 - p_.amnesic_n1);
  } else {
    l = p_.amnesic_c + (i - p_.amnesic_n2) / p_.amnesic_m;
  }
  *w_old = static_cast<float>((i - 1.0 - l) / i);
  *w_new = static_cast<float>((1.0 + l) / i);
}

void IncSfa::update_rank() {
  const uint32_t kw = p_.whitening_dim;
  float lmax = 0.0f;
  for (uint32_t j = 0; j < kw; ++j) lmax = lambda_[j] > lmax ? lambda_[j] : lmax;
  const float floor = p_.rank_threshold * lmax;
  rank_ = 0;
  for (uint32_t j = 0; j < kw; ++j) {
    active_[j] = p_.rank_threshold <= 0.0f || lambda_[j] > floor ? 1 : 0;
    rank_ += active_[j];
  }
}

Status IncSfa::update(const float* x) {
  if (mean_ == nullptr) return Status(StatusCode::kInvalidArgument, "incsfa: not initialised");
  if (x == nullptr) return Status(StatusCode::kInvalidArgument, "incsfa: null sample");
  const uint32_t d = p_.input_dim, kw = p_.whitening_dim, k = p_.output_dim;
  for (uint32_t i = 0; i < d; ++i)
    if (!std::isfinite(x[i])) return Status(StatusCode::kNumerical, "incsfa: NaN or Inf in sample");
  ++n_;
  const double n = static_cast<double>(n_);
  // 1. Amnesic mean (weights of the n-th sample: the first sample is the mean).
  float m1, m2;
  amnesic(n, &m1, &m2);
  for (uint32_t i = 0; i < d; ++i) {
    mean_[i] = m1 * mean_[i] + m2 * x[i];
    u_[i] = x[i] - mean_[i];
    r_[i] = u_[i];
  }
  // 2. CCIPCA; MDP's CCIPCANode uses the weights of sample n + 1 (never zero for the old
  //    estimate). Dot products with u and r are carried as scalars to save passes.
  float w1, w2;
  amnesic(n + 1.0, &w1, &w2);
  float rr = squared_norm(r_, d);
  float ur = rr;
  for (uint32_t j = 0; j < kw; ++j) {
    float* v = v_ + static_cast<size_t>(j) * d;
    const float rv = dot(r_, v, d);
    const float uv = dot(u_, v, d);
    const float a = w2 * rv / std::sqrt(vsq_[j] > kTiny ? vsq_[j] : kTiny);
    for (uint32_t i = 0; i < d; ++i) v[i] = w1 * v[i] + a * r_[i];
    // |v'|^2 = w1^2 |v|^2 + 2 w1 a (r.v) + a^2 |r|^2: every term >= 0 (a has the sign of r.v),
    // so the formula is accurate without a pass over v; refreshed exactly every 64 samples.
    float vsq = w1 * w1 * vsq_[j] + 2.0f * w1 * a * rv + a * a * rr;
    if ((n_ + j) % 64 == 0) vsq = squared_norm(v, d);
    if (!(vsq > kTiny)) {  // degenerate (zero residual twice): restart the vector from r
      for (uint32_t i = 0; i < d; ++i) v[i] = r_[i];
      vsq = rr > kTiny ? rr : kTiny;
    }
    vsq_[j] = vsq;
    const float lam = std::sqrt(vsq);
    lambda_[j] = lam;
    const float uv_new = w1 * uv + a * ur;
    const float rv_new = w1 * rv + a * rr;
    z_[j] = uv_new / (lam * std::sqrt(lam));  // (u . v/|v|) / sqrt(lambda)
    // Deflate: r <- r - (r . vn) vn. |r|^2 and u.r follow by algebra unless that cancels
    // (more than 3/4 of |r|^2 removed): then they are recomputed.
    const float c = rv_new / vsq;
    for (uint32_t i = 0; i < d; ++i) r_[i] -= c * v[i];
    const float rr_new = rr - c * rv_new;
    if (rr_new > 0.25f * rr) {
      rr = rr_new;
      ur -= c * uv_new;
    } else {
      rr = squared_norm(r_, d);
      ur = dot(u_, r_, d);
    }
  }
  // The whitening rank from the updated spectrum: components below it carry no signal.
  update_rank();
  for (uint32_t j = 0; j < kw; ++j)
    if (!active_[j]) z_[j] = 0.0f;
  // 3./4. Derivative and MCA with sequential addition, inside the kept components.
  if (has_prev_) {
    ++nd_;
    for (uint32_t j = 0; j < kw; ++j) zdot_[j] = z_[j] - zprev_[j];
    const float inv_n = 1.0f / static_cast<float>(nd_);
    const float dw2 = inv_n > p_.delta_rate ? inv_n : p_.delta_rate;
    const float dw1 = 1.0f - dw2;
    const uint32_t found = k < rank_ ? k : rank_;  // slow features the kept rank holds
    for (uint32_t j = 0; j < found; ++j) {
      float* w = w_ + static_cast<size_t>(j) * kw;
      const float eta = p_.mca_eta / (1.0f + 1.2f * static_cast<float>(j));
      const float s = dot(zdot_, w, kw);
      delta_[j] = dw1 * delta_[j] + dw2 * s * s;
      // Sequential addition, every `interval` samples with the step scaled to match (see
      // IncSfaParams::deflation_step): dot products with the already-updated w_i (i < j)
      // first, then one fused update.
      const float eg1 = eta * p_.gamma;
      uint32_t interval = 1;
      if (p_.deflation_step > 0 && j > 0) {
        const float ratio = p_.deflation_step / eg1;
        interval = ratio > 1.0f ? static_cast<uint32_t>(ratio) : 1u;
      }
      const bool deflate = j > 0 && (nd_ + j) % interval == 0;
      if (deflate)
        for (uint32_t i = 0; i < j; ++i) g_[i] = dot(w_ + static_cast<size_t>(i) * kw, w, kw);
      const float keep = 1.5f - eta, push = eta * s;
      for (uint32_t i = 0; i < kw; ++i) w[i] = keep * w[i] - push * zdot_[i];
      if (deflate) {
        const float eg = eg1 * static_cast<float>(interval);
        for (uint32_t i = 0; i < j; ++i) {
          const float f = eg * g_[i];
          const float* wi = w_ + static_cast<size_t>(i) * kw;
          for (uint32_t q = 0; q < kw; ++q) w[q] -= f * wi[q];
        }
      }
      for (uint32_t i = 0; i < kw; ++i)
        if (!active_[i]) w[i] = 0.0f;
      const float norm = std::sqrt(squared_norm(w, kw));
      if (norm > kTiny)
        for (uint32_t i = 0; i < kw; ++i) w[i] /= norm;
    }
  }
  std::memcpy(zprev_, z_, kw * sizeof(float));
  has_prev_ = true;
  return Status::ok();
}

void IncSfa::features(const float* x, float* y) {
  if (mean_ == nullptr || x == nullptr || y == nullptr) return;
  const uint32_t d = p_.input_dim, kw = p_.whitening_dim, k = p_.output_dim;
  for (uint32_t i = 0; i < d; ++i) u_[i] = x[i] - mean_[i];
  for (uint32_t j = 0; j < kw; ++j)
    zdot_[j] = active_[j] ? dot(u_, v_ + static_cast<size_t>(j) * d, d) / (lambda_[j] * std::sqrt(lambda_[j])) : 0.0f;
  for (uint32_t r = 0; r < k; ++r) y[r] = r < rank_ ? dot(w_ + static_cast<size_t>(r) * kw, zdot_, kw) : 0.0f;
}

Status IncSfa::export_projection(Projection& out) const {
  const uint32_t d = p_.input_dim, kw = p_.whitening_dim, k = p_.output_dim;
  if (mean_ == nullptr) return Status(StatusCode::kInvalidArgument, "incsfa: not initialised");
  if (out.input_dim != d || out.output_dim != k)
    return Status(StatusCode::kShapeMismatch, "incsfa: projection storage has other D or k");
  if (!out.valid()) return Status(StatusCode::kOutOfMemory, "incsfa: projection spans smaller than D and k say");
  std::memcpy(out.mean.data(), mean_, d * sizeof(float));
  for (uint32_t r = 0; r < k; ++r) {
    float* row = out.matrix.data() + static_cast<size_t>(r) * d;
    std::memset(row, 0, d * sizeof(float));
    if (r < rank_)
      for (uint32_t j = 0; j < kw; ++j) {
        if (!active_[j]) continue;
        const float scale = w_[static_cast<size_t>(r) * kw + j] / (lambda_[j] * std::sqrt(lambda_[j]));
        const float* v = v_ + static_cast<size_t>(j) * d;
        for (uint32_t i = 0; i < d; ++i) row[i] += scale * v[i];
      }
    out.values[r] = r < rank_ ? delta_[r] : 0.0;
  }
  out.method = ProjectionMethod::kIncSfa;
  return Status::ok();
}

}  // namespace features
}  // namespace sf
