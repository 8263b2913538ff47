// Finite-difference gradient checks of every layer and of the whole network. Each check
// uses a scalar loss L = sum_i r_i * out_i with fixed random r, evaluated in double from the
// float outputs, and central differences on a sample of coordinates.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <vector>

#include "nn_test_util.h"
#include "slowfeat/core/rng.h"
#include "slowfeat/nn/cnn.h"
#include "slowfeat/nn/layers.h"

namespace {

using sf::nn::CnnShape;

std::vector<float> randn(size_t n, sf::Pcg32& rng, float scale = 1.0f) {
  std::vector<float> v(n);
  for (float& x : v) x = rng.normal() * scale;
  return v;
}

double dot(const float* a, const std::vector<float>& r) {
  double s = 0.0;
  for (size_t i = 0; i < r.size(); ++i) s += static_cast<double>(a[i]) * r[i];
  return s;
}

// Compares analytic gradient `g` of `loss` w.r.t. `x` with central differences on up to
// `samples` coordinates. Returns the norm-wise relative error over the sampled coordinates.
double fd_error(std::vector<float>& x, const std::vector<float>& g, const std::function<double()>& loss,
                sf::Pcg32& rng, float h = 1e-2f, size_t samples = 48) {
  std::vector<float> num, ana;
  for (size_t s = 0; s < samples && s < x.size(); ++s) {
    const size_t i = x.size() <= samples ? s : rng.below(static_cast<uint32_t>(x.size()));
    const float keep = x[i];
    x[i] = keep + h;
    const double lp = loss();
    x[i] = keep - h;
    const double lm = loss();
    x[i] = keep;
    num.push_back(static_cast<float>((lp - lm) / (2.0 * h)));
    ana.push_back(g[i]);
  }
  return sf::test::rel_err(ana.data(), num.data(), num.size());
}

struct Panels {
  Panels() : mem(sf::nn::GemmScratch::arena_bytes(1 << 16, 1 << 16)) {
    EXPECT_TRUE(scratch.init(mem.arena, 1 << 16, 1 << 16).is_ok());
  }
  sf::test::OwnedArena mem;
  sf::nn::GemmScratch scratch;
};

TEST(GradCheck, Conv2d) {
  Panels p;
  sf::Pcg32 rng(11);
  // Odd size and stride 2 exercise the padding edges; batch 2 the CNHW batching.
  const sf::nn::Conv2dDims d{2, 3, 4, 9, 9, 3, 2, 1};
  std::vector<float> in = randn(d.in_floats(), rng), w = randn(4 * d.col_rows(), rng, 0.3f), b = randn(4, rng);
  std::vector<float> col(d.col_floats()), out(d.out_floats()), dcol(d.col_floats()), din(d.in_floats());
  std::vector<float> dw(w.size()), db(b.size());
  const std::vector<float> r = randn(d.out_floats(), rng);
  auto loss = [&] {
    sf::nn::conv2d_f32_forward(d, in.data(), w.data(), b.data(), col.data(), dcol.data(), out.data(), p.scratch);
    return dot(out.data(), r);
  };
  loss();
  sf::nn::conv2d_f32_backward(d, in.data(), col.data(), w.data(), r.data(), dw.data(), db.data(), dcol.data(),
                              din.data(), p.scratch);
  EXPECT_LT(fd_error(w, dw, loss, rng), 1e-3);
  EXPECT_LT(fd_error(b, db, loss, rng), 1e-3);
  EXPECT_LT(fd_error(in, din, loss, rng, 1e-2f, 200), 1e-3);
  // Without the kept im2col (recomputed from the input) the gradients are the same.
  std::vector<float> dw2(w.size()), db2(b.size()), din2(din.size());
  sf::nn::conv2d_f32_backward(d, in.data(), nullptr, w.data(), r.data(), dw2.data(), db2.data(), dcol.data(),
                              din2.data(), p.scratch);
  EXPECT_EQ(dw, dw2);
  EXPECT_EQ(din, din2);
}

TEST(GradCheck, Conv2dMatchesDirectConvolution) {
  Panels p;
  sf::Pcg32 rng(5);
  const sf::nn::Conv2dDims d{2, 2, 3, 8, 8, 3, 2, 1};
  std::vector<float> in = randn(d.in_floats(), rng), w = randn(3 * d.col_rows(), rng), b = randn(3, rng);
  std::vector<float> col(d.col_floats()), out(d.out_floats());
  std::vector<float> block(sf::nn::conv_block_floats(d));
  sf::nn::conv2d_f32_forward(d, in.data(), w.data(), b.data(), nullptr, block.data(), out.data(), p.scratch);
  double max_err = 0.0;
  for (uint32_t n = 0; n < 2; ++n)
    for (uint32_t co = 0; co < 3; ++co)
      for (uint32_t oh = 0; oh < 4; ++oh)
        for (uint32_t ow = 0; ow < 4; ++ow) {
          double acc = b[co];
          for (uint32_t ci = 0; ci < 2; ++ci)
            for (int kh = 0; kh < 3; ++kh)
              for (int kw = 0; kw < 3; ++kw) {
                const int ih = static_cast<int>(oh) * 2 - 1 + kh, iw = static_cast<int>(ow) * 2 - 1 + kw;
                if (ih < 0 || iw < 0 || ih >= 8 || iw >= 8) continue;
                acc += static_cast<double>(w[((co * 2 + ci) * 3 + kh) * 3 + kw]) * in[((ci * 2 + n) * 8 + ih) * 8 + iw];
              }
          const float got = out[((co * 2 + n) * 4 + oh) * 4 + ow];  // CNHW
          max_err = std::fmax(max_err, std::fabs(got - acc));
        }
  EXPECT_LT(max_err, 1e-5);
}

TEST(GradCheck, Linear) {
  Panels p;
  sf::Pcg32 rng(12);
  const sf::nn::LinearDims d{3, 7, 5, 9, 6};  // strided rows as the network's concat layout
  std::vector<float> x = randn(3 * 9, rng), w = randn(5 * 7, rng), b = randn(5, rng), y(3 * 6, 0.0f);
  std::vector<float> dw(w.size()), db(5), dx(x.size(), 0.0f);
  std::vector<float> r = randn(3 * 6, rng);
  for (uint32_t n = 0; n < 3; ++n) r[n * 6 + 5] = 0.0f;  // the padding column is not an output
  auto loss = [&] {
    sf::nn::linear_f32_forward(d, x.data(), w.data(), b.data(), y.data(), p.scratch);
    return dot(y.data(), r);
  };
  loss();
  sf::nn::linear_f32_backward(d, x.data(), w.data(), r.data(), dw.data(), db.data(), dx.data(), p.scratch);
  EXPECT_LT(fd_error(w, dw, loss, rng), 1e-3);
  EXPECT_LT(fd_error(b, db, loss, rng), 1e-3);
  for (uint32_t n = 0; n < 3; ++n) x[n * 9 + 7] = x[n * 9 + 8] = 0.0f;  // padding: gradient is not defined there
  std::vector<float> xs, dxs;
  for (uint32_t n = 0; n < 3; ++n)
    for (uint32_t i = 0; i < 7; ++i) dxs.push_back(dx[n * 9 + i]);
  // Check dx on the real columns only.
  std::vector<float> num;
  for (uint32_t n = 0; n < 3; ++n)
    for (uint32_t i = 0; i < 7; ++i) {
      float& xi = x[n * 9 + i];
      const float keep = xi;
      xi = keep + 1e-2f;
      const double lp = loss();
      xi = keep - 1e-2f;
      const double lm = loss();
      xi = keep;
      num.push_back(static_cast<float>((lp - lm) / 2e-2));
    }
  EXPECT_LT(sf::test::rel_err(dxs.data(), num.data(), num.size()), 1e-3);
}

// A layer big enough for the packing-free AVX-512 kernels (>= 64 Ki weights, see
// linear_avx512.h), with a batch (13 = 8 + 4 + 1) and sizes (out 70 = 48 + 22 rows, in
// 1024 = 21 * 48 + 16) that exercise every tile and remainder, and strided rows; checked
// against a double-precision reference (on other hosts this checks Eigen's path).
TEST(GradCheck, LargeLinearMatchesDoubleReference) {
  Panels p;
  sf::Pcg32 rng(31);
  const uint32_t n_b = 13, in = 1024, out = 70, ldx = 1040, ldy = 72;
  const sf::nn::LinearDims d{n_b, in, out, ldx, ldy};
  std::vector<float> x = randn(static_cast<size_t>(n_b) * ldx, rng), w = randn(static_cast<size_t>(out) * in, rng);
  std::vector<float> b = randn(out, rng), dy = randn(static_cast<size_t>(n_b) * ldy, rng);
  std::vector<float> y(static_cast<size_t>(n_b) * ldy, 0.0f), dw(w.size(), 0.0f), db(out), dx(x.size(), 0.0f);
  sf::nn::linear_f32_forward(d, x.data(), w.data(), b.data(), y.data(), p.scratch);
  sf::nn::linear_f32_backward(d, x.data(), w.data(), dy.data(), dw.data(), db.data(), dx.data(), p.scratch);
  double ey = 0.0, edx = 0.0, edw = 0.0;
  for (uint32_t n = 0; n < n_b; ++n)
    for (uint32_t o = 0; o < out; ++o) {
      double acc = b[o];
      for (uint32_t i = 0; i < in; ++i) acc += static_cast<double>(x[n * ldx + i]) * w[o * in + i];
      ey = std::fmax(ey, std::fabs(y[n * ldy + o] - acc));
    }
  for (uint32_t n = 0; n < n_b; ++n)
    for (uint32_t i = 0; i < in; ++i) {
      double acc = 0.0;
      for (uint32_t o = 0; o < out; ++o) acc += static_cast<double>(dy[n * ldy + o]) * w[o * in + i];
      edx = std::fmax(edx, std::fabs(dx[n * ldx + i] - acc));
    }
  for (uint32_t o = 0; o < out; ++o)
    for (uint32_t i = 0; i < in; ++i) {
      double acc = 0.0;
      for (uint32_t n = 0; n < n_b; ++n) acc += static_cast<double>(dy[n * ldy + o]) * x[n * ldx + i];
      edw = std::fmax(edw, std::fabs(dw[o * in + i] - acc));
    }
  // Sums of 1024 (70, 13) unit-variance products: float rounding stays well below these.
  EXPECT_LT(ey, 1e-3);
  EXPECT_LT(edx, 2e-4);
  EXPECT_LT(edw, 5e-5);
}

TEST(GradCheck, ReluAndHuber) {
  sf::Pcg32 rng(13);
  std::vector<float> x = randn(64, rng);
  for (float& v : x)
    if (std::fabs(v) < 0.05f) v = 0.5f;  // keep finite differences away from the kink
  std::vector<float> y(x.size()), r = randn(x.size(), rng);
  auto loss = [&] {
    y = x;
    sf::nn::relu_f32_forward(y.data(), y.size());
    return dot(y.data(), r);
  };
  loss();
  std::vector<float> g = r;
  sf::nn::relu_f32_backward(y.data(), g.data(), g.size());
  EXPECT_LT(fd_error(x, g, loss, rng, 1e-3f, 64), 1e-3);

  // Huber: errors on both sides of delta.
  std::vector<float> pred = randn(32, rng, 2.0f), target = randn(32, rng, 2.0f), dpred(32);
  for (size_t i = 0; i < 32; ++i)
    if (std::fabs(std::fabs(pred[i] - target[i]) - 1.0f) < 0.05f) pred[i] += 0.2f;
  auto hl = [&] { return static_cast<double>(sf::nn::huber_f32_forward(pred.data(), target.data(), 32, 1.0f)); };
  sf::nn::huber_f32_backward(pred.data(), target.data(), 32, 1.0f, dpred.data());
  EXPECT_LT(fd_error(pred, dpred, hl, rng, 1e-3f, 32), 2e-3);
  int small = 0, large = 0;
  for (size_t i = 0; i < 32; ++i) (std::fabs(pred[i] - target[i]) < 1.0f ? small : large)++;
  EXPECT_GT(small, 0);
  EXPECT_GT(large, 0);
}

TEST(GradCheck, WholeNetwork) {
  // A small instance of the same architecture (16x16 input, extra features) so that every
  // parameter tensor can be sampled quickly.
  const CnnShape s{3, 16, 4, 5, 6, 8, 2, 3};
  const uint32_t n = 3;
  sf::Pcg32 rng(14);
  std::vector<float> params(s.param_floats());
  sf::nn::cnn_init_params(s, params.data(), rng);
  std::vector<float> grads(s.param_floats(), 0.0f);
  sf::test::OwnedArena mem(sf::nn::CnnWorkspace::arena_bytes(s, n, true));
  sf::nn::CnnWorkspace ws;
  ASSERT_TRUE(ws.init(s, n, true, mem.arena).is_ok());
  const std::vector<float> x0 = randn(static_cast<size_t>(n) * s.input_floats(), rng);
  const std::vector<float> extra = randn(static_cast<size_t>(n) * s.extra, rng);
  const std::vector<float> r = randn(static_cast<size_t>(n) * s.actions, rng);
  auto loss = [&] {
    std::copy(x0.begin(), x0.end(), ws.x0);
    sf::nn::cnn_forward(s, params.data(), n, extra.data(), ws);
    return dot(ws.q, r);
  };
  loss();
  std::copy(r.begin(), r.end(), ws.dq);
  sf::nn::cnn_backward(s, params.data(), n, ws, grads.data());
  // Which ReLUs are active: a finite difference is only valid if neither perturbation flips one.
  auto pattern = [&] {
    std::vector<bool> m;
    for (int l = 0; l < 3; ++l)
      for (size_t i = 0; i < sf::nn::conv_out_floats(s, l, n); ++i) m.push_back(ws.act[l][i] > 0.0f);
    for (size_t i = 0; i < static_cast<size_t>(n) * s.head_in(); ++i) m.push_back(ws.z[i] > 0.0f);
    return m;
  };
  const std::vector<bool> base = pattern();
  const float h = 3e-3f;
  for (int t = 0; t < CnnShape::kTensors; ++t) {
    const size_t off = s.tensor_offset(t), cnt = s.tensor_count(t);
    std::vector<float> num, ana;
    int skipped = 0;
    for (int k = 0; k < 40; ++k) {
      const size_t i = off + rng.below(static_cast<uint32_t>(cnt));
      const float keep = params[i];
      params[i] = keep + h;
      const double lp = loss();
      const bool same_p = pattern() == base;
      params[i] = keep - h;
      const double lm = loss();
      const bool same_m = pattern() == base;
      params[i] = keep;
      if (!same_p || !same_m) {
        ++skipped;
        continue;
      }
      num.push_back(static_cast<float>((lp - lm) / (2.0 * h)));
      ana.push_back(grads[i]);
    }
    EXPECT_GE(num.size(), 5u) << sf::nn::cnn_tensor_name(t);
    // Inside one linear region the difference quotient is exact up to float rounding of the
    // outputs (~1e-7 relative, divided by 2h); a wrong gradient is off by O(1).
    EXPECT_LT(sf::test::rel_err(ana.data(), num.data(), num.size()), 5e-2)
        << sf::nn::cnn_tensor_name(t) << " (" << skipped << " samples crossed a ReLU kink)";
  }
  // Padding of the gradient block stays zero.
  for (int t = 0; t < CnnShape::kTensors; ++t)
    for (size_t i = s.tensor_offset(t) + s.tensor_count(t); i < s.tensor_offset(t + 1); ++i) EXPECT_EQ(grads[i], 0.0f);
}

}  // namespace
