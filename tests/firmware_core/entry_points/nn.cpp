// Bad-argument cases of sf::nn (nn/, float32).
#include "entry_points.h"

#include "slowfeat/core/rng.h"
#include "slowfeat/nn/cnn.h"
#include "slowfeat/nn/gemm.h"
#include "slowfeat/nn/layers.h"
#include "slowfeat/nn/linear_adam.h"
#include "slowfeat/nn/optim.h"
#include "slowfeat/nn/parallel.h"

namespace sf_entry_points {
namespace {

// A workspace for kTiny with its own arena memory.
struct TinyWs {
  std::vector<uint8_t> memory;
  sf::nn::CnnWorkspace ws;
  std::vector<float> params;
  explicit TinyWs(uint32_t batch, bool learning)
      : memory(sf::nn::CnnWorkspace::arena_bytes(kTiny, batch, learning) + 64), params(kTiny.param_floats()) {
    sf::Arena arena(memory.data(), memory.size());
    EXPECT_TRUE(ws.init(kTiny, batch, learning, arena).is_ok());
    sf::Pcg32 rng(5);
    sf::nn::cnn_init_params(kTiny, params.data(), rng);
  }
};

void check_cnn_shape() {
  sf::nn::CnnShape s = kTiny;
  s.actions = 0;
  EXPECT_STATUS(sf::nn::check_cnn_shape(s), StatusCode::kInvalidArgument);
  s = kTiny;
  s.in_size = 0;
  EXPECT_STATUS(sf::nn::check_cnn_shape(s), StatusCode::kInvalidArgument);
  s = kTiny;
  s.hidden = 0xFFFFFFFFu;  // the FC layer alone exceeds any address space
  s.conv3 = 0xFFFFu;
  EXPECT_STATUS(sf::nn::check_cnn_shape(s), StatusCode::kInvalidArgument);
  EXPECT_TRUE(sf::nn::check_cnn_shape(kTiny).is_ok());
}

void cnn_workspace_init() {
  std::vector<uint8_t> memory(sf::nn::CnnWorkspace::arena_bytes(kTiny, 2, true));
  sf::Arena arena(memory.data(), memory.size());
  sf::nn::CnnWorkspace ws;
  sf::nn::CnnShape bad = kTiny;
  bad.conv2 = 0;
  EXPECT_STATUS(ws.init(bad, 2, true, arena), StatusCode::kInvalidArgument);
  EXPECT_STATUS(ws.init(kTiny, 0, true, arena), StatusCode::kInvalidArgument);
  sf::Arena small(memory.data(), memory.size() / 2);
  EXPECT_STATUS(ws.init(kTiny, 2, true, small), StatusCode::kOutOfMemory);
  EXPECT_EQ(ws.shape.actions, 0u);  // not usable: cnn_forward refuses it
}

void gemm_scratch_init() {
  alignas(64) uint8_t memory[256];
  sf::Arena arena(memory, sizeof(memory));
  sf::nn::GemmScratch s;
  EXPECT_STATUS(s.init(arena, 1000, 10), StatusCode::kOutOfMemory);
  EXPECT_EQ(s.block_a, nullptr);
  EXPECT_EQ(s.a_floats, 0u);
}

void cnn_check_call() {
  TinyWs t(2, false);
  const float extra[4] = {0, 0, 0, 0};
  EXPECT_TRUE(sf::nn::cnn_check_call(kTiny, t.params.data(), 2, extra, t.ws, false).is_ok());
  EXPECT_STATUS(sf::nn::cnn_check_call(kTiny, t.params.data(), 3, extra, t.ws, false), StatusCode::kOutOfMemory);
  EXPECT_STATUS(sf::nn::cnn_check_call(kTiny, t.params.data(), 0, extra, t.ws, false), StatusCode::kInvalidArgument);
  EXPECT_STATUS(sf::nn::cnn_check_call(kTiny, nullptr, 1, extra, t.ws, false), StatusCode::kInvalidArgument);
  EXPECT_STATUS(sf::nn::cnn_check_call(kTiny, t.params.data(), 1, nullptr, t.ws, false), StatusCode::kInvalidArgument);
  sf::nn::CnnShape other = kTiny;
  other.hidden = 5;
  EXPECT_STATUS(sf::nn::cnn_check_call(other, t.params.data(), 1, extra, t.ws, false), StatusCode::kInvalidArgument);
  EXPECT_STATUS(sf::nn::cnn_check_call(kTiny, t.params.data(), 1, nullptr, t.ws, true, t.params.data()),
                StatusCode::kInvalidArgument);  // an acting workspace has no backward buffers
  sf::nn::CnnWorkspace never;
  EXPECT_STATUS(sf::nn::cnn_check_call(kTiny, t.params.data(), 1, extra, never, false), StatusCode::kInvalidArgument);
}

void cnn_forward() {
  TinyWs t(2, false);
  const float extra[6] = {0, 0, 0, 0, 0, 0};
  for (size_t i = 0; i < 2 * kTiny.actions; ++i) t.ws.q[i] = kSentinel;
  sf::nn::cnn_forward(kTiny, t.params.data(), 3, extra, t.ws);  // above capacity
  sf::nn::cnn_forward(kTiny, nullptr, 1, extra, t.ws);
  sf::nn::cnn_forward(kTiny, t.params.data(), 1, nullptr, t.ws);  // extra > 0 needs extra
  sf::nn::CnnShape other = kTiny;
  other.actions = 4;
  sf::nn::cnn_forward(other, t.params.data(), 1, extra, t.ws);  // workspace planned for kTiny
  EXPECT_TRUE(all_equal(t.ws.q, 2 * kTiny.actions, kSentinel));
}

void cnn_backward() {
  TinyWs act(1, false);
  TinyWs learn(2, true);
  std::vector<float> grads(kTiny.param_floats(), kSentinel);
  sf::nn::cnn_backward(kTiny, act.params.data(), 1, act.ws, grads.data());  // acting workspace
  sf::nn::cnn_backward(kTiny, learn.params.data(), 3, learn.ws, grads.data());  // above capacity
  sf::nn::cnn_backward(kTiny, learn.params.data(), 1, learn.ws, nullptr);
  EXPECT_TRUE(all_equal(grads.data(), grads.size(), kSentinel));
}

void cnn_load_frames() {
  std::vector<float> x0(2 * kTiny.input_floats(), kSentinel);
  std::vector<uint8_t> frame(kTiny.frame_bytes(), 7);
  const uint8_t* frames[2] = {frame.data(), nullptr};
  sf::nn::cnn_load_frames(kTiny, frames, 2, x0.data());  // second frame null: nothing loaded
  sf::nn::cnn_load_frames(kTiny, nullptr, 2, x0.data());
  EXPECT_TRUE(all_equal(x0.data(), x0.size(), kSentinel));
  sf::nn::cnn_load_frames(kTiny, frames, 1, nullptr);  // no crash
}

void cnn_init_params() {
  sf::Pcg32 rng(1);
  sf::nn::cnn_init_params(kTiny, nullptr, rng);  // no crash
  sf::nn::CnnShape bad = kTiny;
  bad.conv1 = 0;
  std::vector<float> block(kTiny.param_floats(), kSentinel);
  sf::nn::cnn_init_params(bad, block.data(), rng);
  EXPECT_TRUE(all_equal(block.data(), block.size(), kSentinel));
}

void cnn_tensor_name() {
  EXPECT_STREQ(sf::nn::cnn_tensor_name(-1), "");
  EXPECT_STREQ(sf::nn::cnn_tensor_name(10), "");
}

void gemm_f32() {
  sf::nn::GemmScratch s;
  float a[6] = {1, 2, 3, 4, 5, 6}, b[6] = {1, 2, 3, 4, 5, 6};
  float c[4] = {kSentinel, kSentinel, kSentinel, kSentinel};
  using sf::nn::Op;
  sf::nn::gemm_f32(Op::kN, Op::kN, 2, 2, 3, nullptr, 2, b, 3, c, 2, false, s);
  sf::nn::gemm_f32(Op::kN, Op::kN, 2, 2, 3, a, 2, nullptr, 3, c, 2, false, s);
  sf::nn::gemm_f32(Op::kN, Op::kN, 2, 2, 3, a, 1, b, 3, c, 2, false, s);  // lda < m
  sf::nn::gemm_f32(Op::kN, Op::kN, 2, 2, 3, a, 2, b, 2, c, 2, false, s);  // ldb < k
  sf::nn::gemm_f32(Op::kN, Op::kN, 2, 2, 3, a, 2, b, 3, c, 1, false, s);  // ldc < m
  sf::nn::gemm_f32(Op::kT, Op::kN, 2, 2, 3, a, 2, b, 3, c, 2, false, s);  // op(A) = A^T: lda >= k
  EXPECT_TRUE(all_equal(c, 4, kSentinel));
  sf::nn::gemm_f32(Op::kN, Op::kN, 2, 2, 3, a, 2, b, 3, nullptr, 2, false, s);  // no crash
}

sf::nn::Conv2dDims tiny_conv() { return sf::nn::Conv2dDims{1, 1, 1, 4, 4, 3, 2, 1}; }

void im2col_f32() {
  std::vector<float> in(16, 1.0f), col(9 * 4, kSentinel);
  sf::nn::Conv2dDims d = tiny_conv();
  sf::nn::im2col_f32(d, in.data(), 1, 1, col.data(), 4);  // sample 1 of a batch of 1
  sf::nn::im2col_f32(d, in.data(), 0, 1, col.data(), 3);  // ld < count * OH * OW
  sf::nn::im2col_f32(d, nullptr, 0, 1, col.data(), 4);
  d.stride = 0;  // out_h() would divide by zero
  sf::nn::im2col_f32(d, in.data(), 0, 1, col.data(), 4);
  d = tiny_conv();
  d.kernel = 7;  // larger than the padded input
  sf::nn::im2col_f32(d, in.data(), 0, 1, col.data(), 4);
  EXPECT_TRUE(all_equal(col.data(), col.size(), kSentinel));
}

void col2im_f32() {
  std::vector<float> col(9 * 4, 1.0f), din(16, kSentinel);
  sf::nn::Conv2dDims d = tiny_conv();
  sf::nn::col2im_f32(d, col.data(), 0, 2, din.data());  // two samples of a batch of 1
  sf::nn::col2im_f32(d, nullptr, 0, 1, din.data());
  d.stride = 0;
  sf::nn::col2im_f32(d, col.data(), 0, 1, din.data());
  EXPECT_TRUE(all_equal(din.data(), din.size(), kSentinel));
}

void conv2d_f32_forward() {
  sf::nn::GemmScratch s;
  std::vector<float> in(16, 1.0f), w(9, 0.5f), b(1, 0.0f), block(9 * 4), out(4, kSentinel);
  sf::nn::Conv2dDims d = tiny_conv();
  sf::nn::conv2d_f32_forward(d, nullptr, w.data(), b.data(), nullptr, block.data(), out.data(), s);
  sf::nn::conv2d_f32_forward(d, in.data(), w.data(), b.data(), nullptr, nullptr, out.data(), s);  // no scratch
  d.stride = 0;
  sf::nn::conv2d_f32_forward(d, in.data(), w.data(), b.data(), nullptr, block.data(), out.data(), s);
  EXPECT_TRUE(all_equal(out.data(), out.size(), kSentinel));
}

void conv2d_f32_backward() {
  sf::nn::GemmScratch s;
  std::vector<float> in(16, 1.0f), w(9, 0.5f), dout(4, 1.0f), block(9 * 4), dw(9, kSentinel), db(1, kSentinel),
      din(16, kSentinel);
  sf::nn::Conv2dDims d = tiny_conv();
  sf::nn::conv2d_f32_backward(d, nullptr, nullptr, w.data(), dout.data(), dw.data(), db.data(), block.data(),
                              din.data(), s);  // neither input nor its im2col
  sf::nn::conv2d_f32_backward(d, in.data(), nullptr, w.data(), nullptr, dw.data(), db.data(), block.data(),
                              din.data(), s);
  d.kernel = 0;
  sf::nn::conv2d_f32_backward(d, in.data(), nullptr, w.data(), dout.data(), dw.data(), db.data(), block.data(),
                              din.data(), s);
  EXPECT_TRUE(all_equal(dw.data(), dw.size(), kSentinel));
  EXPECT_TRUE(all_equal(db.data(), db.size(), kSentinel));
  EXPECT_TRUE(all_equal(din.data(), din.size(), kSentinel));
}

void linear_f32_forward() {
  sf::nn::GemmScratch s;
  float x[6] = {1, 2, 3, 4, 5, 6}, w[6] = {1, 1, 1, 1, 1, 1}, b[2] = {0, 0};
  float y[4] = {kSentinel, kSentinel, kSentinel, kSentinel};
  sf::nn::linear_f32_forward(sf::nn::LinearDims{2, 3, 2, 2, 0}, x, w, b, y, s);  // ldx < in
  sf::nn::linear_f32_forward(sf::nn::LinearDims{2, 3, 2, 0, 1}, x, w, b, y, s);  // ldy < out
  sf::nn::linear_f32_forward(sf::nn::LinearDims{2, 3, 2}, x, nullptr, b, y, s);
  sf::nn::linear_f32_forward(sf::nn::LinearDims{2, 3, 2}, x, w, nullptr, y, s);
  EXPECT_TRUE(all_equal(y, 4, kSentinel));
}

void linear_f32_backward() {
  sf::nn::GemmScratch s;
  float x[6] = {1, 2, 3, 4, 5, 6}, w[6] = {1, 1, 1, 1, 1, 1}, dy[4] = {1, 1, 1, 1};
  float dw[6], db[2], dx[6];
  for (float* p : {dw, dx})
    for (int i = 0; i < 6; ++i) p[i] = kSentinel;
  db[0] = db[1] = kSentinel;
  sf::nn::linear_f32_backward(sf::nn::LinearDims{2, 3, 2, 2, 0}, x, w, dy, dw, db, dx, s);  // ldx < in
  sf::nn::linear_f32_backward(sf::nn::LinearDims{2, 3, 2}, x, w, nullptr, dw, db, dx, s);
  sf::nn::linear_f32_backward(sf::nn::LinearDims{2, 3, 2}, x, w, dy, nullptr, db, dx, s);
  EXPECT_TRUE(all_equal(dw, 6, kSentinel));
  EXPECT_TRUE(all_equal(db, 2, kSentinel));
  EXPECT_TRUE(all_equal(dx, 6, kSentinel));
}

void linear_f32_backward_input() {
  sf::nn::GemmScratch s;
  float w[6] = {1, 1, 1, 1, 1, 1}, dy[4] = {1, 1, 1, 1};
  float db[2] = {kSentinel, kSentinel}, dx[6];
  for (float& e : dx) e = kSentinel;
  sf::nn::linear_f32_backward_input(sf::nn::LinearDims{2, 3, 2, 2, 0}, w, dy, db, dx, s);  // ldx < in
  sf::nn::linear_f32_backward_input(sf::nn::LinearDims{2, 3, 2, 0, 1}, w, dy, db, dx, s);  // ldy < out
  sf::nn::linear_f32_backward_input(sf::nn::LinearDims{2, 3, 2}, nullptr, dy, db, dx, s);
  sf::nn::linear_f32_backward_input(sf::nn::LinearDims{2, 3, 2}, w, nullptr, db, dx, s);
  sf::nn::linear_f32_backward_input(sf::nn::LinearDims{2, 3, 2}, w, dy, nullptr, dx, s);
  EXPECT_TRUE(all_equal(db, 2, kSentinel));
  EXPECT_TRUE(all_equal(dx, 6, kSentinel));
}

// Factors of a 2-sample, 3-input, 2-output weight gradient.
sf::nn::LinearGradFactors good_factors(const float* x, const float* dy) {
  sf::nn::LinearGradFactors f;
  f.in = 3, f.out = 2, f.parts = 1;
  f.x[0] = x, f.dy[0] = dy, f.n[0] = 2;
  return f;
}

std::vector<sf::nn::LinearGradFactors> bad_factors(const float* x, const float* dy) {
  std::vector<sf::nn::LinearGradFactors> bad(6, good_factors(x, dy));
  bad[0].parts = 0;
  bad[1].parts = sf::nn::LinearGradFactors::kMaxParts + 1;
  bad[2].x[0] = nullptr;
  bad[3].dy[0] = nullptr;
  bad[4].ldx = 2;  // below in
  bad[5].in = 0;
  return bad;
}

void linear_weight_grad_sq() {
  const float x[6] = {1, 2, 3, 4, 5, 6}, dy[4] = {1, -1, 2, 0.5f};
  for (const sf::nn::LinearGradFactors& f : bad_factors(x, dy)) EXPECT_TRUE(std::isnan(sf::nn::linear_weight_grad_sq(f)));
}

void linear_adam_f32() {
  const float x[6] = {1, 2, 3, 4, 5, 6}, dy[4] = {1, -1, 2, 0.5f};
  float w[6], m[6], v[6];
  for (float* p : {w, m, v})
    for (int i = 0; i < 6; ++i) p[i] = kSentinel;
  const sf::nn::AdamCoefficients k = sf::nn::AdamCoefficients::at(sf::nn::AdamConfig{}, 1);
  for (const sf::nn::LinearGradFactors& f : bad_factors(x, dy)) sf::nn::linear_adam_f32(k, 1.0f, f, w, m, v, 0, 2);
  const sf::nn::LinearGradFactors f = good_factors(x, dy);
  sf::nn::linear_adam_f32(k, 1.0f, f, w, m, v, 0, 3);  // rows past the tensor
  sf::nn::linear_adam_f32(k, 1.0f, f, w, m, v, 2, 1);  // a range given backwards
  sf::nn::linear_adam_f32(k, kNaN, f, w, m, v, 0, 2);
  sf::nn::linear_adam_f32(k, 1.0f, f, nullptr, m, v, 0, 2);
  sf::nn::linear_adam_f32(k, 1.0f, f, w, m, nullptr, 0, 2);
  // The NaN coefficients of a refused config (AdamCoefficients::at, optim.h).
  sf::nn::linear_adam_f32(sf::nn::AdamCoefficients::at(sf::nn::AdamConfig{}, 0), 1.0f, f, w, m, v, 0, 2);
  for (const float* p : {w, m, v}) EXPECT_TRUE(all_equal(p, 6, kSentinel));
}

void relu_f32_forward() { sf::nn::relu_f32_forward(nullptr, 10); }  // no crash
void relu_f32_backward() {
  float dy[2] = {kSentinel, kSentinel};
  sf::nn::relu_f32_backward(nullptr, dy, 2);
  EXPECT_TRUE(all_equal(dy, 2, kSentinel));
}

void huber_f32_forward() {
  const float p[2] = {1, 2}, t[2] = {0, 0};
  EXPECT_TRUE(std::isnan(sf::nn::huber_f32_forward(nullptr, t, 2, 1.0f)));
  EXPECT_TRUE(std::isnan(sf::nn::huber_f32_forward(p, t, 2, 0.0f)));
  EXPECT_TRUE(std::isnan(sf::nn::huber_f32_forward(p, t, 2, kNaN)));
}

void huber_f32_backward() {
  const float p[2] = {1, 2}, t[2] = {0, 0};
  float d[2] = {kSentinel, kSentinel};
  sf::nn::huber_f32_backward(p, t, 2, -1.0f, d);
  sf::nn::huber_f32_backward(p, nullptr, 2, 1.0f, d);
  EXPECT_TRUE(all_equal(d, 2, kSentinel));
  sf::nn::huber_f32_backward(p, t, 2, 1.0f, nullptr);  // no crash
}

template <typename Step>
void adam_rejects(Step step) {
  float params[4] = {kSentinel, kSentinel, kSentinel, kSentinel}, grads[4] = {1, 1, 1, 1};
  float m[4] = {kSentinel, kSentinel, kSentinel, kSentinel}, v[4] = {kSentinel, kSentinel, kSentinel, kSentinel};
  sf::nn::AdamConfig c;
  step(c, 0, 1.0f, params, grads, m, v, 4);  // t = 0: 1 - beta^0 = 0, no bias correction
  step(c, 1, kNaN, params, grads, m, v, 4);
  step(c, 1, 1.0f, params, grads, nullptr, v, 4);
  c.beta2 = 1.0f;
  step(c, 1, 1.0f, params, grads, m, v, 4);
  c = sf::nn::AdamConfig{};
  c.lr = kInf;
  step(c, 1, 1.0f, params, grads, m, v, 4);
  c = sf::nn::AdamConfig{};
  c.eps = kNaN;
  step(c, 1, 1.0f, params, grads, m, v, 4);
  EXPECT_TRUE(all_equal(params, 4, kSentinel));
  EXPECT_TRUE(all_equal(m, 4, kSentinel));
  EXPECT_TRUE(all_equal(v, 4, kSentinel));
}

void adam_f32_step() {
  adam_rejects([](const sf::nn::AdamConfig& c, uint64_t t, float s, float* p, float* g, float* m, float* v, size_t n) {
    sf::nn::adam_f32_step(c, t, s, p, g, m, v, n);
  });
}
void adam_f32_step_and_clear() {
  adam_rejects([](const sf::nn::AdamConfig& c, uint64_t t, float s, float* p, float* g, float* m, float* v, size_t n) {
    sf::nn::adam_f32_step_and_clear(c, t, s, p, g, m, v, n);
  });
}

void grad_norm_f32() { EXPECT_TRUE(std::isnan(sf::nn::grad_norm_f32(nullptr, 4))); }

void serial_for_run() {
  sf::nn::SerialFor serial;
  serial.run(nullptr, nullptr, 3);  // no crash
}

// The steps between the layers (cnn.h): raw pointers, sizes trusted from cnn_check_call; a
// null buffer (or null extra with s.extra > 0) does nothing.
void cnn_flatten() {
  std::vector<float> act3(2 * kTiny.flat(), 1.0f), flat(2 * kTiny.flat(), kSentinel);
  sf::nn::cnn_flatten(kTiny, 2, nullptr, flat.data());
  EXPECT_TRUE(all_equal(flat.data(), flat.size(), kSentinel));
  sf::nn::cnn_flatten(kTiny, 2, act3.data(), nullptr);  // no crash
}

void cnn_unflatten() {
  std::vector<float> dflat(2 * kTiny.flat(), 1.0f), dact3(2 * kTiny.flat(), kSentinel);
  sf::nn::cnn_unflatten(kTiny, 2, nullptr, dact3.data());
  EXPECT_TRUE(all_equal(dact3.data(), dact3.size(), kSentinel));
  sf::nn::cnn_unflatten(kTiny, 2, dflat.data(), nullptr);  // no crash
}

void cnn_hidden_forward() {
  std::vector<float> z(2 * kTiny.head_in(), kSentinel);
  sf::nn::cnn_hidden_forward(kTiny, 2, nullptr, z.data());  // extra = 2 needs its features
  EXPECT_TRUE(all_equal(z.data(), z.size(), kSentinel));
  const float extra[4] = {1, 2, 3, 4};
  sf::nn::cnn_hidden_forward(kTiny, 2, extra, nullptr);  // no crash
}

void cnn_hidden_backward() {
  std::vector<float> z(2 * kTiny.head_in(), 1.0f), dz(2 * kTiny.head_in(), kSentinel);
  sf::nn::cnn_hidden_backward(kTiny, 2, nullptr, dz.data());
  EXPECT_TRUE(all_equal(dz.data(), dz.size(), kSentinel));
  sf::nn::cnn_hidden_backward(kTiny, 2, z.data(), nullptr);  // no crash
}

// The coefficients of t = 0 (no bias correction exists) or of a config adam_f32_step refuses
// are NaN, so that every function taking coefficients refuses them (optim.h).
void adam_coefficients_at() {
  const auto all_nan = [](const sf::nn::AdamCoefficients& k) {
    return std::isnan(k.step) && std::isnan(k.inv_sqrt_bc2) && std::isnan(k.b1) && std::isnan(k.b2) &&
           std::isnan(k.a1) && std::isnan(k.a2) && std::isnan(k.eps);
  };
  sf::nn::AdamConfig c;
  EXPECT_TRUE(all_nan(sf::nn::AdamCoefficients::at(c, 0)));
  c.beta1 = 1.0f;
  EXPECT_TRUE(all_nan(sf::nn::AdamCoefficients::at(c, 1)));
  c = sf::nn::AdamConfig{};
  c.beta2 = -0.5f;
  EXPECT_TRUE(all_nan(sf::nn::AdamCoefficients::at(c, 1)));
  c = sf::nn::AdamConfig{};
  c.lr = kInf;
  EXPECT_TRUE(all_nan(sf::nn::AdamCoefficients::at(c, 1)));
  c = sf::nn::AdamConfig{};
  c.eps = kNaN;
  EXPECT_TRUE(all_nan(sf::nn::AdamCoefficients::at(c, 1)));
  const sf::nn::AdamCoefficients k = sf::nn::AdamCoefficients::at(sf::nn::AdamConfig{}, 1);  // and a valid one
  EXPECT_TRUE(std::isfinite(k.step) && std::isfinite(k.inv_sqrt_bc2));
}

void adam_f32_apply() {
  float params[4] = {kSentinel, kSentinel, kSentinel, kSentinel}, grads[4] = {1, 1, 1, 1};
  float m[4] = {kSentinel, kSentinel, kSentinel, kSentinel}, v[4] = {kSentinel, kSentinel, kSentinel, kSentinel};
  const sf::nn::AdamCoefficients k = sf::nn::AdamCoefficients::at(sf::nn::AdamConfig{}, 1);
  sf::nn::adam_f32_apply(k, kNaN, params, grads, m, v, 4, true);
  sf::nn::adam_f32_apply(k, kInf, params, grads, m, v, 4, true);
  sf::nn::adam_f32_apply(k, 1.0f, params, grads, nullptr, v, 4, true);
  sf::nn::adam_f32_apply(k, 1.0f, nullptr, grads, m, v, 4, true);
  sf::nn::adam_f32_apply(sf::nn::AdamCoefficients::at(sf::nn::AdamConfig{}, 0), 1.0f, params, grads, m, v, 4, true);
  EXPECT_TRUE(all_equal(params, 4, kSentinel));
  EXPECT_TRUE(all_equal(m, 4, kSentinel));
  EXPECT_TRUE(all_equal(v, 4, kSentinel));
  EXPECT_TRUE(all_equal(grads, 4, 1.0f));  // not cleared either
}

const EntryPointCase kCases[] = {
    {"sf::nn::check_cnn_shape", check_cnn_shape},
    {"sf::nn::CnnWorkspace::init", cnn_workspace_init},
    {"sf::nn::GemmScratch::init", gemm_scratch_init},
    {"sf::nn::cnn_check_call", cnn_check_call},
    {"sf::nn::cnn_forward", cnn_forward},
    {"sf::nn::cnn_backward", cnn_backward},
    {"sf::nn::cnn_load_frames", cnn_load_frames},
    {"sf::nn::cnn_init_params", cnn_init_params},
    {"sf::nn::cnn_tensor_name", cnn_tensor_name},
    {"sf::nn::gemm_f32", gemm_f32},
    {"sf::nn::im2col_f32", im2col_f32},
    {"sf::nn::col2im_f32", col2im_f32},
    {"sf::nn::conv2d_f32_forward", conv2d_f32_forward},
    {"sf::nn::conv2d_f32_backward", conv2d_f32_backward},
    {"sf::nn::linear_f32_forward", linear_f32_forward},
    {"sf::nn::linear_f32_backward", linear_f32_backward},
    {"sf::nn::linear_f32_backward_input", linear_f32_backward_input},
    {"sf::nn::linear_weight_grad_sq", linear_weight_grad_sq},
    {"sf::nn::linear_adam_f32", linear_adam_f32},
    {"sf::nn::relu_f32_forward", relu_f32_forward},
    {"sf::nn::relu_f32_backward", relu_f32_backward},
    {"sf::nn::huber_f32_forward", huber_f32_forward},
    {"sf::nn::huber_f32_backward", huber_f32_backward},
    {"sf::nn::adam_f32_step", adam_f32_step},
    {"sf::nn::adam_f32_step_and_clear", adam_f32_step_and_clear},
    {"sf::nn::grad_norm_f32", grad_norm_f32},
    {"sf::nn::SerialFor::run", serial_for_run},  // inline: not in nm
    {"sf::nn::cnn_flatten", cnn_flatten},
    {"sf::nn::cnn_unflatten", cnn_unflatten},
    {"sf::nn::cnn_hidden_forward", cnn_hidden_forward},
    {"sf::nn::cnn_hidden_backward", cnn_hidden_backward},
    {"sf::nn::AdamCoefficients::at", adam_coefficients_at},
    {"sf::nn::adam_f32_apply", adam_f32_apply},
};

const CannotFail kCannotFail[] = {
    {"sf::nn::clip_scale", "arithmetic on two floats (optim.h says what a NaN norm gives)"},
    {"sf::nn::float_kernels_isa", "no arguments (a constant of the -march src/nn is compiled for)"},
};

}  // namespace

ModuleTables nn_entry_points() { return ModuleTables{"nn", kCases, {}, kCannotFail}; }

}  // namespace sf_entry_points
