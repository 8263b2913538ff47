// The CNN against PyTorch (tools/reference/make_cnn_reference.py, data in tests/data/cnn/):
// same weights (regenerated from Pcg32), forward, Huber loss, gradients, 3 clipped Adam steps.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "golden_batch.h"
#include "nn_test_util.h"
#include "slowfeat/host/npy.h"
#include "slowfeat/nn/cnn.h"
#include "slowfeat/nn/linear_adam.h"
#include "slowfeat/nn/optim.h"

namespace {

using sf::nn::CnnShape;
using sf::test::load_f32;
using sf::test::loss_and_dq;
using sf::test::rel_err;

constexpr uint64_t kWeightSeed = sf::test::kGoldenWeightSeed;
constexpr float kClip = 0.25f;          // as CLIP_NORM in the script
constexpr size_t kFc1Stride = 97;
constexpr double kTol = 1e-4;

struct Case {
  const char* name;
  CnnShape shape;
};

class CnnGolden : public ::testing::TestWithParam<Case> {};

void expect_tensors(const CnnShape& s, const float* block, const std::string& dir, bool sampled_fc1) {
  for (int t = 0; t < CnnShape::kTensors; ++t) {
    const char* name = sf::nn::cnn_tensor_name(t);
    const float* mine = block + s.tensor_offset(t);
    if (sampled_fc1 && t == 6) {
      const size_t count = (s.tensor_count(t) + kFc1Stride - 1) / kFc1Stride;
      const std::vector<float> ref = load_f32(dir + "/" + name + ".sampled.npy", count);
      std::vector<float> picked(count);
      for (size_t i = 0; i < count; ++i) picked[i] = mine[i * kFc1Stride];
      EXPECT_LE(rel_err(picked.data(), ref.data(), count), kTol) << dir << " " << name;
    } else {
      const std::vector<float> ref = load_f32(dir + "/" + name + ".npy", s.tensor_count(t));
      EXPECT_LE(rel_err(mine, ref.data(), ref.size()), kTol) << dir << " " << name;
    }
  }
}

TEST_P(CnnGolden, MatchesPyTorch) {
  const Case c = GetParam();
  const CnnShape& s = c.shape;
  const std::string dir = sf::test::data_path(std::string("cnn/") + c.name);
  const sf::host::NpyArray frames = sf::host::read_npy(dir + "/frames.npy");
  ASSERT_EQ(frames.shape.size(), 4u);
  const uint32_t n = static_cast<uint32_t>(frames.shape[0]);
  const sf::host::NpyArray actions = sf::host::read_npy(dir + "/actions.npy");
  const std::vector<float> y = load_f32(dir + "/targets.npy", n);
  std::vector<float> extra;
  if (s.extra) extra = load_f32(dir + "/extra.npy", static_cast<size_t>(n) * s.extra);
  const bool sampled = std::string(c.name) == "paper";

  std::vector<float> params(s.param_floats()), grads(s.param_floats(), 0.0f), m(s.param_floats(), 0.0f),
      v(s.param_floats(), 0.0f);
  sf::Pcg32 rng(kWeightSeed);
  sf::nn::cnn_init_params(s, params.data(), rng);
  if (std::string(c.name) == "compact") {
    // The weights the script wrote are bit-identical to ours: the Pcg32 port is exact.
    for (int t = 0; t < CnnShape::kTensors; ++t) {
      const std::vector<float> w =
          load_f32(dir + "/weights/" + sf::nn::cnn_tensor_name(t) + ".npy", s.tensor_count(t));
      EXPECT_EQ(0, std::memcmp(w.data(), params.data() + s.tensor_offset(t), w.size() * sizeof(float)));
    }
  }

  sf::test::OwnedArena mem(sf::nn::CnnWorkspace::arena_bytes(s, n, true));
  sf::nn::CnnWorkspace ws;
  ASSERT_TRUE(ws.init(s, n, true, mem.arena).is_ok());
  EXPECT_LE(mem.arena.used(), sf::nn::CnnWorkspace::arena_bytes(s, n, true));
  std::vector<const uint8_t*> ptrs(n);
  const uint8_t* fbase = frames.data<uint8_t>("frames");
  for (uint32_t i = 0; i < n; ++i) ptrs[i] = fbase + static_cast<size_t>(i) * s.frame_bytes();
  const int32_t* a = actions.data<int32_t>("actions");

  auto forward = [&] {
    sf::nn::cnn_load_frames(s, ptrs.data(), n, ws.x0);
    sf::nn::cnn_forward(s, params.data(), n, s.extra ? extra.data() : nullptr, ws);
  };
  forward();
  const std::vector<float> q_ref = load_f32(dir + "/q.npy", static_cast<size_t>(n) * s.actions);
  EXPECT_LE(rel_err(ws.q, q_ref.data(), q_ref.size()), kTol);
  const std::vector<float> h_ref = load_f32(dir + "/hidden.npy", static_cast<size_t>(n) * s.hidden);
  std::vector<float> h(static_cast<size_t>(n) * s.hidden);
  for (uint32_t i = 0; i < n; ++i)
    std::memcpy(&h[static_cast<size_t>(i) * s.hidden], ws.z + static_cast<size_t>(i) * s.head_in(), sizeof(float) * s.hidden);
  EXPECT_LE(rel_err(h.data(), h_ref.data(), h.size()), kTol);

  const float loss = loss_and_dq(s, n, ws.q, a, y.data(), ws.dq);
  const std::vector<float> loss_ref = load_f32(dir + "/loss.npy", 1);
  EXPECT_LE(rel_err(&loss, loss_ref.data(), 1), kTol);
  sf::nn::cnn_backward(s, params.data(), n, ws, grads.data());
  expect_tensors(s, grads.data(), dir + "/grads", sampled);
  // Accumulating into a zeroed block (the DQN's mode) gives the same bits; into a filled
  // block it adds.
  std::vector<float> acc(s.param_floats(), 0.0f);
  sf::nn::cnn_backward(s, params.data(), n, ws, acc.data(), true);
  EXPECT_EQ(acc, grads);
  sf::nn::cnn_backward(s, params.data(), n, ws, acc.data(), true);
  for (size_t i = 0; i < acc.size(); i += 101) EXPECT_FLOAT_EQ(acc[i], 2.0f * grads[i]);
  const float norm = sf::nn::grad_norm_f32(grads.data(), grads.size());
  const std::vector<float> norm_ref = load_f32(dir + "/grad_norm.npy", 1);
  EXPECT_LE(rel_err(&norm, norm_ref.data(), 1), kTol);
  ASSERT_GT(norm, kClip) << "the data must exercise clipping";

  // Three Adam steps with clipping, recomputing the gradient each time (first is reused).
  for (uint64_t t = 1; t <= 3; ++t) {
    if (t > 1) {
      forward();
      loss_and_dq(s, n, ws.q, a, y.data(), ws.dq);
      sf::nn::cnn_backward(s, params.data(), n, ws, grads.data());
    }
    const float scale = sf::nn::clip_scale(sf::nn::grad_norm_f32(grads.data(), grads.size()), kClip);
    sf::nn::adam_f32_step(sf::nn::AdamConfig{}, t, scale, params.data(), grads.data(), m.data(), v.data(),
                          params.size());
  }
  expect_tensors(s, params.data(), dir + "/after_adam3", sampled);

  // The DQN's fp32 path: fc1's weight gradient formed inside Adam (linear_adam.h), its norm
  // from the Gram matrices; the same three steps land on the same reference.
  sf::Pcg32 again(kWeightSeed);
  sf::nn::cnn_init_params(s, params.data(), again);
  std::fill(m.begin(), m.end(), 0.0f);
  std::fill(v.begin(), v.end(), 0.0f);
  std::fill(grads.begin(), grads.end(), 0.0f);
  const size_t w0 = s.tensor_offset(6), w1 = s.tensor_offset(7);
  for (uint64_t t = 1; t <= 3; ++t) {
    forward();
    loss_and_dq(s, n, ws.q, a, y.data(), ws.dq);
    double sq = 0.0;
    sf::nn::cnn_backward(s, params.data(), n, ws, grads.data(), true, &sq, false);
    sf::nn::LinearGradFactors f;
    f.in = s.flat(), f.out = s.hidden, f.ldx = s.flat(), f.ldy = s.head_in(), f.parts = 1;
    f.x[0] = ws.flat, f.dy[0] = ws.dz, f.n[0] = n;
    const double fc1_sq = sf::nn::linear_weight_grad_sq(f);
    if (t == 1) {
      EXPECT_TRUE(std::all_of(grads.begin() + w0, grads.begin() + w1, [](float g) { return g == 0.0f; }))
          << "fc1's weight gradient is left to Adam";
      const float total = static_cast<float>(std::sqrt(sq + fc1_sq));
      EXPECT_LE(rel_err(&total, norm_ref.data(), 1), kTol);
    }
    const float scale = sf::nn::clip_scale(static_cast<float>(std::sqrt(sq + fc1_sq)), kClip);
    const sf::nn::AdamCoefficients k = sf::nn::AdamCoefficients::at(sf::nn::AdamConfig{}, t);
    sf::nn::adam_f32_apply(k, scale, params.data(), grads.data(), m.data(), v.data(), w0, true);
    sf::nn::adam_f32_apply(k, scale, params.data() + w1, grads.data() + w1, m.data() + w1, v.data() + w1,
                           s.param_floats() - w1, true);
    sf::nn::linear_adam_f32(k, scale, f, params.data() + w0, m.data() + w0, v.data() + w0, 0, s.hidden);
  }
  expect_tensors(s, params.data(), dir + "/after_adam3", sampled);
}

INSTANTIATE_TEST_SUITE_P(Configs, CnnGolden,
                         ::testing::Values(Case{"paper", sf::nn::kPaperCnn}, Case{"compact", sf::nn::kCompactCnn},
                                           Case{"compact_k5", sf::nn::with_extra(sf::nn::kCompactCnn, 5)}),
                         [](const ::testing::TestParamInfo<Case>& i) { return std::string(i.param.name); });

}  // namespace
