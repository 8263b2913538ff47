// linear_adam.h: the Adam step that forms a linear layer's weight gradient itself, against
// "linear_f32_backward, then adam_f32_apply"; the Gram-matrix gradient norm against the norm
// of the stored gradient; parts and row ranges; every tile remainder.
#include "slowfeat/nn/linear_adam.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <vector>

#include "nn_test_util.h"
#include "slowfeat/core/rng.h"
#include "slowfeat/nn/gemm.h"
#include "slowfeat/nn/layers.h"
#include "slowfeat/nn/optim.h"

namespace {

using sf::test::rel_err;

struct Problem {
  uint32_t batch, in, out, ldx, ldy;
  std::vector<float> x, dy, w, m, v;
  Problem(uint32_t b, uint32_t i, uint32_t o, uint64_t seed, uint32_t pad = 0)
      : batch(b), in(i), out(o), ldx(i + pad), ldy(o + pad) {
    sf::Pcg32 rng(seed);
    x.resize(static_cast<size_t>(b) * ldx);
    dy.resize(static_cast<size_t>(b) * ldy);
    // x as a ReLU output (a third zeros), dy signed.
    for (float& e : x) e = rng.uniform() < 0.33f ? 0.0f : rng.uniform();
    for (float& e : dy) e = 2.0f * rng.uniform() - 1.0f;
    w.resize(static_cast<size_t>(o) * i);
    m.resize(w.size());
    v.resize(w.size());
    for (size_t k = 0; k < w.size(); ++k) {
      w[k] = 0.1f * (2.0f * rng.uniform() - 1.0f);
      m[k] = 0.01f * (2.0f * rng.uniform() - 1.0f);
      v[k] = 1e-4f * rng.uniform();
    }
  }
  sf::nn::LinearGradFactors factors(uint32_t split) const {
    sf::nn::LinearGradFactors f;
    f.in = in, f.out = out, f.ldx = ldx, f.ldy = ldy;
    f.parts = split ? 2 : 1;
    f.x[0] = x.data(), f.dy[0] = dy.data(), f.n[0] = split ? split : batch;
    if (split) f.x[1] = x.data() + static_cast<size_t>(split) * ldx, f.dy[1] = dy.data() + static_cast<size_t>(split) * ldy,
               f.n[1] = batch - split;
    return f;
  }
  // The stored gradient, from the layer's backward.
  std::vector<float> stored_grad() const {
    std::vector<float> dw(w.size()), db(out);
    sf::nn::GemmScratch s;
    // Panels for the portable build's GEMM (the AVX-512 build reads the operands in place).
    constexpr size_t kPanel = 1u << 18;
    static std::vector<uint8_t> mem(sf::nn::GemmScratch::arena_bytes(kPanel, kPanel) + 64);
    sf::Arena arena(mem.data(), mem.size());
    EXPECT_TRUE(s.init(arena, kPanel, kPanel).is_ok());
    sf::nn::linear_f32_backward(sf::nn::LinearDims{batch, in, out, ldx, ldy}, x.data(), w.data(), dy.data(),
                                dw.data(), db.data(), nullptr, s);
    return dw;
  }
};

const sf::nn::AdamCoefficients kCoef = sf::nn::AdamCoefficients::at(sf::nn::AdamConfig{}, 3);

TEST(LinearAdam, MatchesBackwardThenAdamOnEveryTileRemainder) {
  // in: whole 128-float tiles, a partial last vector, fewer than one vector; out: even / odd
  // row counts (2-row tiles); batch 1 and a batch with a part split.
  const uint32_t shapes[][3] = {{32, 256, 8}, {5, 257, 7}, {3, 13, 3}, {8, 144, 1}, {1, 4096, 2}};
  for (const auto& sh : shapes) {
    SCOPED_TRACE(testing::Message() << "batch " << sh[0] << " in " << sh[1] << " out " << sh[2]);
    Problem p(sh[0], sh[1], sh[2], 11 + sh[1], sh[1] % 2 ? 3 : 0);
    std::vector<float> grad = p.stored_grad();
    std::vector<float> w_ref = p.w, m_ref = p.m, v_ref = p.v;
    sf::nn::adam_f32_apply(kCoef, 0.7f, w_ref.data(), grad.data(), m_ref.data(), v_ref.data(), w_ref.size(), false);
    Problem q = p;
    sf::nn::linear_adam_f32(kCoef, 0.7f, q.factors(0), q.w.data(), q.m.data(), q.v.data(), 0, q.out);
    // The same per-element summation order: equal up to the portable build's different
    // GEMM order (the AVX-512 host build gives the same bits).
    EXPECT_LE(rel_err(q.m.data(), m_ref.data(), m_ref.size()), 1e-6);
    EXPECT_LE(rel_err(q.v.data(), v_ref.data(), v_ref.size()), 1e-6);
    EXPECT_LE(rel_err(q.w.data(), w_ref.data(), w_ref.size()), 1e-6);
    // Two parts give the bits of the concatenated batch (the same order of terms), and row
    // ranges piece by piece the bits of one call.
    if (p.batch > 1) {
      Problem r = p;
      const uint32_t split = p.batch / 2;
      sf::nn::linear_adam_f32(kCoef, 0.7f, r.factors(split), r.w.data(), r.m.data(), r.v.data(), 0, 1);
      sf::nn::linear_adam_f32(kCoef, 0.7f, r.factors(split), r.w.data(), r.m.data(), r.v.data(), 1, r.out);
      EXPECT_EQ(r.w, q.w);
      EXPECT_EQ(r.m, q.m);
      EXPECT_EQ(r.v, q.v);
    }
  }
}

TEST(LinearAdam, GramNormEqualsTheStoredGradientsNorm) {
  for (uint32_t split : {0u, 13u}) {
    Problem p(32, 1000, 70, 5, 2);
    const std::vector<float> grad = p.stored_grad();
    double sq = 0.0;
    for (float g : grad) sq += static_cast<double>(g) * g;
    const double gram = sf::nn::linear_weight_grad_sq(p.factors(split));
    EXPECT_NEAR(gram, sq, 1e-6 * sq) << "split " << split;
  }
  // A gradient that cancels exactly (the same x with opposite dy) has norm 0, not a
  // negative rounding residue.
  Problem p(2, 64, 4, 9);
  std::memcpy(p.x.data() + p.ldx, p.x.data(), sizeof(float) * p.in);
  for (uint32_t o = 0; o < p.out; ++o) p.dy[p.ldy + o] = -p.dy[o];
  EXPECT_GE(sf::nn::linear_weight_grad_sq(p.factors(0)), 0.0);
  EXPECT_LE(sf::nn::linear_weight_grad_sq(p.factors(0)), 1e-9);
}

TEST(LinearAdam, RefusesBadFactorsLeavingWeightsUntouched) {
  Problem p(4, 32, 4, 3);
  const std::vector<float> w0 = p.w, m0 = p.m, v0 = p.v;
  sf::nn::LinearGradFactors f = p.factors(0);
  auto apply = [&](const sf::nn::LinearGradFactors& g, uint32_t r0, uint32_t r1, float scale) {
    sf::nn::linear_adam_f32(kCoef, scale, g, p.w.data(), p.m.data(), p.v.data(), r0, r1);
  };
  apply(f, 0, p.out + 1, 1.0f);                 // rows past the tensor
  apply(f, 3, 2, 1.0f);                         // an empty range given backwards
  apply(f, 0, p.out, std::nanf(""));            // NaN clip factor
  sf::nn::LinearGradFactors bad = f;
  bad.parts = 3;
  apply(bad, 0, p.out, 1.0f);
  EXPECT_TRUE(std::isnan(sf::nn::linear_weight_grad_sq(bad)));
  bad = f;
  bad.x[0] = nullptr;
  apply(bad, 0, p.out, 1.0f);
  EXPECT_TRUE(std::isnan(sf::nn::linear_weight_grad_sq(bad)));
  bad = f;
  bad.ldx = f.in - 1;
  apply(bad, 0, p.out, 1.0f);
  bad = f;
  bad.in = 0;
  apply(bad, 0, p.out, 1.0f);
  sf::nn::linear_adam_f32(kCoef, 1.0f, f, p.w.data(), nullptr, p.v.data(), 0, p.out);
  EXPECT_EQ(p.w, w0);
  EXPECT_EQ(p.m, m0);
  EXPECT_EQ(p.v, v0);
}

}  // namespace
