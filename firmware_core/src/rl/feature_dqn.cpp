#include "slowfeat/rl/feature_dqn.h"

#include <cmath>
#include <cstring>

#include "slowfeat/core/fixed_order.h"
#include <initializer_list>

#include "slowfeat/nn/optim.h"

namespace sf {
namespace rl {

namespace {

struct Layout {  // offsets (floats) inside a parameter block
  size_t w1, b1, w2, b2;
};
Layout layout(const FeatureDqnConfig& c) {
  Layout l{};
  if (c.hidden) {
    l.w1 = 0;
    l.b1 = static_cast<size_t>(c.hidden) * c.features;
    l.w2 = l.b1 + c.hidden;
    l.b2 = l.w2 + static_cast<size_t>(c.actions) * c.hidden;
  } else {
    l.w2 = 0;
    l.b2 = static_cast<size_t>(c.actions) * c.features;
  }
  return l;
}

void init_uniform(float* p, size_t n, uint32_t fan_in, Pcg32& rng) {
  const float bound = 1.0f / std::sqrt(static_cast<float>(fan_in));
  for (size_t i = 0; i < n; ++i) p[i] = (2.0f * rng.uniform() - 1.0f) * bound;
}

float dot(const float* a, const float* b, uint32_t n) { return dot_fixed_order(a, b, n); }

// y[r][o] = w[o] . x[r] + b[o]; w is [out][in] (PyTorch's nn.Linear).
void linear_forward(uint32_t rows, uint32_t in, uint32_t out, const float* x, const float* w, const float* b, float* y) {
  for (uint32_t r = 0; r < rows; ++r)
    for (uint32_t o = 0; o < out; ++o)
      y[static_cast<size_t>(r) * out + o] = dot(w + static_cast<size_t>(o) * in, x + static_cast<size_t>(r) * in, in) + b[o];
}

// dw = dy^T x, db = sum of dy rows (overwritten), dx = dy w (when dx != nullptr).
void linear_backward(uint32_t rows, uint32_t in, uint32_t out, const float* x, const float* w, const float* dy, float* dw,
                     float* db, float* dx) {
  std::memset(dw, 0, sizeof(float) * in * out);
  std::memset(db, 0, sizeof(float) * out);
  for (uint32_t r = 0; r < rows; ++r) {
    const float* xr = x + static_cast<size_t>(r) * in;
    for (uint32_t o = 0; o < out; ++o) {
      const float g = dy[static_cast<size_t>(r) * out + o];
      db[o] += g;
      float* dwo = dw + static_cast<size_t>(o) * in;
      for (uint32_t i = 0; i < in; ++i) dwo[i] += g * xr[i];
    }
  }
  if (!dx) return;
  for (uint32_t r = 0; r < rows; ++r) {
    float* dxr = dx + static_cast<size_t>(r) * in;
    std::memset(dxr, 0, sizeof(float) * in);
    for (uint32_t o = 0; o < out; ++o) {
      const float g = dy[static_cast<size_t>(r) * out + o];
      const float* wo = w + static_cast<size_t>(o) * in;
      for (uint32_t i = 0; i < in; ++i) dxr[i] += g * wo[i];
    }
  }
}

}  // namespace

size_t FeatureDqn::arena_bytes(const FeatureDqnConfig& c) {
  const size_t p = Arena::worst_case_bytes(param_floats(c) * sizeof(float));
  const size_t b = c.batch, h = c.hidden, a = c.actions;
  const size_t act = Arena::worst_case_bytes(b * (h ? h : 1) * sizeof(float)) * 2 +
                     Arena::worst_case_bytes(b * a * sizeof(float)) * 3 + Arena::worst_case_bytes(b * sizeof(float)) * 2;
  return 5 * p + act;
}

Status FeatureDqn::init(const FeatureDqnConfig& c, Arena& arena, Pcg32& init_rng) {
  if (c.features == 0 || c.actions == 0 || c.batch == 0 || c.features > 4096 || c.hidden > 4096 || c.actions > 256 ||
      c.batch > 4096)
    return Status(StatusCode::kInvalidArgument, "feature dqn: features, actions, batch must be in 1..4096 (hidden 0..4096)");
  if (!(c.gamma >= 0.0f && c.gamma <= 1.0f) || !(c.adam.lr > 0.0f) || !(c.huber_delta > 0.0f) || c.target_update_every == 0)
    return Status(StatusCode::kInvalidArgument, "feature dqn: gamma in [0, 1], lr > 0, huber delta > 0, target period > 0");
  c_ = c;
  const size_t n = param_floats(c);
  auto take = [&](size_t floats) { return arena.allocate_array<float>(floats).data(); };
  online_ = take(n);
  target_ = take(n);
  grads_ = take(n);
  m_ = take(n);
  v_ = take(n);
  const size_t b = c.batch, h = c.hidden ? c.hidden : 1;
  h1_ = take(b * h);
  dh1_ = take(b * h);
  q_ = take(b * c.actions);
  q2_ = take(b * c.actions);
  dq_ = take(b * c.actions);
  pred_ = take(b);
  y_ = take(b);
  if (!online_ || !target_ || !grads_ || !m_ || !v_ || !h1_ || !dh1_ || !q_ || !q2_ || !dq_ || !pred_ || !y_)
    return Status(StatusCode::kOutOfMemory, "feature dqn: arena too small");
  const Layout l = layout(c);
  if (c.hidden) {
    init_uniform(online_ + l.w1, static_cast<size_t>(c.hidden) * c.features, c.features, init_rng);
    init_uniform(online_ + l.b1, c.hidden, c.features, init_rng);
  }
  const uint32_t fan2 = c.hidden ? c.hidden : c.features;
  init_uniform(online_ + l.w2, static_cast<size_t>(c.actions) * fan2, fan2, init_rng);
  init_uniform(online_ + l.b2, c.actions, fan2, init_rng);
  std::memcpy(target_, online_, n * sizeof(float));
  std::memset(grads_, 0, n * sizeof(float));
  std::memset(m_, 0, n * sizeof(float));
  std::memset(v_, 0, n * sizeof(float));
  steps_ = 0;
  beta1_pow_ = 1.0;
  beta2_pow_ = 1.0;
  return Status::ok();
}

void FeatureDqn::forward(const float* params, const float* x, uint32_t n, float* q) {
  const Layout l = layout(c_);
  if (c_.hidden) {
    linear_forward(n, c_.features, c_.hidden, x, params + l.w1, params + l.b1, h1_);
    for (size_t i = 0; i < static_cast<size_t>(n) * c_.hidden; ++i) h1_[i] = h1_[i] > 0.0f ? h1_[i] : 0.0f;
    linear_forward(n, c_.hidden, c_.actions, h1_, params + l.w2, params + l.b2, q);
  } else {
    linear_forward(n, c_.features, c_.actions, x, params + l.w2, params + l.b2, q);
  }
}

void FeatureDqn::q_values(const float* features, float* q) {
  if (!online_ || !features || !q) return;
  forward(online_, features, 1, q);
}

uint32_t FeatureDqn::greedy(const float* features) {
  if (!online_ || !features) return 0;
  forward(online_, features, 1, q_);
  uint32_t best = 0;
  for (uint32_t a = 1; a < c_.actions; ++a)
    if (q_[a] > q_[best]) best = a;
  return best;
}

float FeatureDqn::train_batch(const float* s, const uint32_t* a, const float* r, const float* not_done, const float* s2) {
  if (!online_ || !s || !a || !r || !not_done || !s2) return 0.0f;
  const uint32_t b = c_.batch, na = c_.actions;
  // Targets from the target network (its hidden layer is not needed afterwards).
  forward(target_, s2, b, q2_);
  for (uint32_t i = 0; i < b; ++i) {
    const float* row = q2_ + static_cast<size_t>(i) * na;
    float best = row[0];
    for (uint32_t j = 1; j < na; ++j) best = row[j] > best ? row[j] : best;
    y_[i] = r[i] + c_.gamma * not_done[i] * best;
  }
  forward(online_, s, b, q_);
  for (uint32_t i = 0; i < b; ++i) pred_[i] = q_[static_cast<size_t>(i) * na + (a[i] < na ? a[i] : 0)];
  // Huber loss (mean over the batch, summed in double) and its gradient, in y_.
  double loss = 0.0;
  const float delta = c_.huber_delta, inv_b = 1.0f / static_cast<float>(b);
  for (uint32_t i = 0; i < b; ++i) {
    const float e = pred_[i] - y_[i];
    const float ae = std::fabs(e);
    loss += ae < delta ? 0.5 * static_cast<double>(e) * e / delta : static_cast<double>(ae) - 0.5 * delta;
    y_[i] = (ae < delta ? e / delta : (e > 0.0f ? 1.0f : -1.0f)) * inv_b;
  }
  last_loss_ = static_cast<float>(loss / b);
  std::memset(dq_, 0, sizeof(float) * b * na);
  for (uint32_t i = 0; i < b; ++i) dq_[static_cast<size_t>(i) * na + (a[i] < na ? a[i] : 0)] = y_[i];
  const Layout l = layout(c_);
  if (c_.hidden) {
    linear_backward(b, c_.hidden, na, h1_, online_ + l.w2, dq_, grads_ + l.w2, grads_ + l.b2, dh1_);
    for (size_t i = 0; i < static_cast<size_t>(b) * c_.hidden; ++i)
      if (!(h1_[i] > 0.0f)) dh1_[i] = 0.0f;
    linear_backward(b, c_.features, c_.hidden, s, online_ + l.w1, dh1_, grads_ + l.w1, grads_ + l.b1, nullptr);
  } else {
    linear_backward(b, c_.features, na, s, online_ + l.w2, dq_, grads_ + l.w2, grads_ + l.b2, nullptr);
  }
  const size_t n = param_floats(c_);
  const float norm = std::sqrt(dot(grads_, grads_, static_cast<uint32_t>(n)));
  last_norm_ = norm;
  const float scale = c_.grad_clip_norm > 0.0f ? nn::clip_scale(norm, c_.grad_clip_norm) : 1.0f;
  ++steps_;
  // Adam with the bias corrections from powers kept by multiplication (no libm pow: the same
  // bits on every target).
  beta1_pow_ *= static_cast<double>(c_.adam.beta1);
  beta2_pow_ *= static_cast<double>(c_.adam.beta2);
  const float step = static_cast<float>(static_cast<double>(c_.adam.lr) / (1.0 - beta1_pow_));
  const float inv_sqrt_bc2 = static_cast<float>(1.0 / std::sqrt(1.0 - beta2_pow_));
  const float b1 = c_.adam.beta1, b2 = c_.adam.beta2, a1 = 1.0f - b1, a2 = 1.0f - b2, eps = c_.adam.eps;
  for (size_t i = 0; i < n; ++i) {
    const float g = grads_[i] * scale;
    const float mi = b1 * m_[i] + a1 * g;
    const float vi = b2 * v_[i] + a2 * g * g;
    m_[i] = mi;
    v_[i] = vi;
    online_[i] -= step * mi / (std::sqrt(vi) * inv_sqrt_bc2 + eps);
  }
  if (steps_ % c_.target_update_every == 0) update_target();
  return last_loss_;
}

Status FeatureDqn::load_online(const float* params) {
  if (!online_ || !params) return Status(StatusCode::kInvalidArgument, "feature dqn: not initialised, or null weights");
  const size_t n = param_floats(c_);
  for (size_t i = 0; i < n; ++i)
    if (!std::isfinite(params[i])) return Status(StatusCode::kNumerical, "feature dqn: NaN or Inf in the weights");
  std::memcpy(online_, params, n * sizeof(float));
  std::memcpy(target_, params, n * sizeof(float));
  return Status::ok();
}

void FeatureDqn::update_target() {
  if (online_) std::memcpy(target_, online_, param_floats(c_) * sizeof(float));
}

}  // namespace rl
}  // namespace sf
