// Adam with the linear weight gradient computed inside the step (slowfeat/nn/linear_adam.h):
// the same bits as storing the gradient (linear_f32_backward) and applying it
// (adam_f32_apply), whole or cut into slices and row ranges; the plain reference loop within
// float rounding; the Gram-matrix norm equal to the stored gradient's.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "nn_test_util.h"
#include "slowfeat/core/rng.h"
#include "slowfeat/nn/layers.h"
#include "slowfeat/nn/linear_adam.h"
#include "slowfeat/nn/optim.h"

namespace {

std::vector<float> randn(size_t n, sf::Pcg32& rng, float scale = 1.0f) {
  std::vector<float> v(n);
  for (float& x : v) x = rng.normal() * scale;
  return v;
}

// 37 rows (4-row tiles and a 1-row remainder), in = 245 (96-column tiles, a 3-vector tile,
// a masked 5-lane tail), batch 13 cut 7 + 6, strided rows.
TEST(LinearAdam, MatchesStoredGradientPath) {
  sf::Pcg32 rng(21);
  const uint32_t nb = 13, in = 245, out = 37, ldx = 250, ldy = 40;
  const std::vector<float> x = randn(static_cast<size_t>(nb) * ldx, rng), dy = randn(static_cast<size_t>(nb) * ldy, rng);
  const std::vector<float> w0 = randn(static_cast<size_t>(out) * in, rng, 0.1f), m0 = randn(w0.size(), rng, 0.01f);
  std::vector<float> v0(w0.size());
  for (float& e : v0) e = 1e-3f * std::fabs(rng.normal());
  const sf::nn::AdamCoefficients k = sf::nn::AdamCoefficients::at(sf::nn::AdamConfig{}, 4);
  const float scale = 0.6f;

  sf::test::OwnedArena mem(sf::nn::GemmScratch::arena_bytes(1 << 16, 1 << 16, 1 << 16));
  sf::nn::GemmScratch gemm;
  ASSERT_TRUE(gemm.init(mem.arena, 1 << 16, 1 << 16, 1 << 16).is_ok());
  std::vector<float> dw(w0.size()), db(out), w = w0, m = m0, v = v0;
  sf::nn::linear_f32_backward(sf::nn::LinearDims{nb, in, out, ldx, ldy}, x.data(), nullptr, dy.data(), dw.data(),
                              db.data(), nullptr, gemm);
  sf::nn::adam_f32_apply(k, scale, w.data(), dw.data(), m.data(), v.data(), w.size(), false);
  double sq_want = 0.0;
  for (float g : dw) sq_want += static_cast<double>(g) * g;

  for (uint32_t cut : {nb, 7u}) {
    const sf::nn::LinearBatchSlice slices[2] = {{x.data(), ldx, dy.data(), ldy, cut},
                                                {x.data() + cut * ldx, ldx, dy.data() + cut * ldy, ldy, nb - cut}};
    const uint32_t count = cut == nb ? 1 : 2;
    EXPECT_NEAR(sf::nn::linear_weight_grad_sq(slices, count, in, out), sq_want, 1e-6 * sq_want);
    std::vector<float> wf = w0, mf = m0, vf = v0;
    for (uint32_t r : {0u, 20u})
      sf::nn::adam_linear_f32(k, scale, slices, count, in, out, r, r == 0 ? 20 : out, wf.data(), mf.data(), vf.data());
    EXPECT_LT(sf::test::rel_err(wf.data(), w.data(), w.size()), 1e-6) << count << " slice(s)";
    EXPECT_LT(sf::test::rel_err(mf.data(), m.data(), m.size()), 1e-6);
    EXPECT_LT(sf::test::rel_err(vf.data(), v.data(), v.size()), 1e-6);
    if (sf::nn::adam_linear_f32_fused()) {  // the same tiles in the same order: the same bits
      EXPECT_EQ(wf, w) << count << " slice(s)";
      EXPECT_EQ(mf, m);
      EXPECT_EQ(vf, v);
    }
    // The plain loop, within float rounding of the sums and of the update.
    std::vector<float> wr = w0, mr = m0, vr = v0;
    sf::nn::adam_linear_f32_reference(k, scale, slices, count, in, out, 0, out, wr.data(), mr.data(), vr.data());
    EXPECT_LT(sf::test::rel_err(wr.data(), w.data(), w.size()), 1e-5);
    EXPECT_LT(sf::test::rel_err(mr.data(), m.data(), m.size()), 1e-5);
  }
}

}  // namespace
