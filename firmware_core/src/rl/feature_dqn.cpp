#include "slowfeat/rl/feature_dqn.h"

#include <cmath>
#include <cstring>
#include <initializer_list>

#include "slowfeat/nn/layers.h"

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

size_t panel_floats(const FeatureDqnConfig& c) {
  size_t m = c.batch;
  for (uint32_t v : {c.features, c.hidden, c.actions}) m = v > m ? v : m;
  const size_t p = m * m;
  return p < nn::kGemmPanelCapFloats ? p : nn::kGemmPanelCapFloats;
}

void init_uniform(float* p, size_t n, uint32_t fan_in, Pcg32& rng) {
  const float bound = 1.0f / std::sqrt(static_cast<float>(fan_in));
  for (size_t i = 0; i < n; ++i) p[i] = (2.0f * rng.uniform() - 1.0f) * bound;
}

}  // namespace

size_t FeatureDqn::arena_bytes(const FeatureDqnConfig& c) {
  const size_t p = Arena::worst_case_bytes(param_floats(c) * sizeof(float));
  const size_t b = c.batch, h = c.hidden, a = c.actions;
  const size_t act = Arena::worst_case_bytes(b * (h ? h : 1) * sizeof(float)) * 2 +
                     Arena::worst_case_bytes(b * a * sizeof(float)) * 3 + Arena::worst_case_bytes(b * sizeof(float)) * 2;
  const size_t panels = panel_floats(c);
  const size_t result = SF_NN_EIGEN_GEMM ? panels : 0;
  return 5 * p + act + nn::GemmScratch::arena_bytes(panels, panels, result);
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
  const size_t panels = panel_floats(c);
  SF_RETURN_IF_ERROR(gemm_.init(arena, panels, panels, SF_NN_EIGEN_GEMM ? panels : 0));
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
  return Status::ok();
}

void FeatureDqn::forward(const float* params, const float* x, uint32_t n, float* q) {
  const Layout l = layout(c_);
  if (c_.hidden) {
    nn::linear_f32_forward(nn::LinearDims{n, c_.features, c_.hidden}, x, params + l.w1, params + l.b1, h1_, gemm_);
    nn::relu_f32_forward(h1_, static_cast<size_t>(n) * c_.hidden);
    nn::linear_f32_forward(nn::LinearDims{n, c_.hidden, c_.actions}, h1_, params + l.w2, params + l.b2, q, gemm_);
  } else {
    nn::linear_f32_forward(nn::LinearDims{n, c_.features, c_.actions}, x, params + l.w2, params + l.b2, q, gemm_);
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
  last_loss_ = nn::huber_f32_forward(pred_, y_, b, c_.huber_delta);
  // y_ becomes the gradient of each taken action's Q (the targets are not needed after this).
  nn::huber_f32_backward(pred_, y_, b, c_.huber_delta, y_);
  std::memset(dq_, 0, sizeof(float) * b * na);
  for (uint32_t i = 0; i < b; ++i) dq_[static_cast<size_t>(i) * na + (a[i] < na ? a[i] : 0)] = y_[i];
  const Layout l = layout(c_);
  if (c_.hidden) {
    nn::linear_f32_backward(nn::LinearDims{b, c_.hidden, na}, h1_, online_ + l.w2, dq_, grads_ + l.w2, grads_ + l.b2, dh1_,
                            gemm_);
    nn::relu_f32_backward(h1_, dh1_, static_cast<size_t>(b) * c_.hidden);
    nn::linear_f32_backward(nn::LinearDims{b, c_.features, c_.hidden}, s, online_ + l.w1, dh1_, grads_ + l.w1,
                            grads_ + l.b1, nullptr, gemm_);
  } else {
    nn::linear_f32_backward(nn::LinearDims{b, c_.features, na}, s, online_ + l.w2, dq_, grads_ + l.w2, grads_ + l.b2,
                            nullptr, gemm_);
  }
  const size_t n = param_floats(c_);
  const float scale = c_.grad_clip_norm > 0.0f ? nn::clip_scale(nn::grad_norm_f32(grads_, n), c_.grad_clip_norm) : 1.0f;
  ++steps_;
  nn::adam_f32_step(c_.adam, steps_, scale, online_, grads_, m_, v_, n);
  if (steps_ % c_.target_update_every == 0) update_target();
  return last_loss_;
}

void FeatureDqn::update_target() {
  if (online_) std::memcpy(target_, online_, param_floats(c_) * sizeof(float));
}

}  // namespace rl
}  // namespace sf
