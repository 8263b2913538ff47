// Bad-argument cases of the bf16 half of sf::nn (nn/*bf16*.cpp, precision.cpp). The bf16
// functions must refuse what their float32 twins refuse (layers.h, gemm.h, optim.h, cnn.h):
// the bf16 branch landed with none of those checks (issue "one way to do each thing").
//
// The kernels run AVX512-BF16 instructions (a target pragma, whatever -march), so their cases
// are hardware_cases: the runner runs them where precision_supported(kBf16) is ok and reports
// them as skipped, with that Status's reason, elsewhere (a build without SF_NN_BF16 has no-op
// stubs, a CPU without AVX512-BF16 would fault). Each such case ends with a valid call that
// must write its output, so that "untouched" is not the stub's doing. The arena-only parts
// (CnnBf16Weights/Scratch::init) and precision.cpp run everywhere.
#include "entry_points.h"

#include "slowfeat/core/arena.h"
#include "slowfeat/core/rng.h"
#include "slowfeat/nn/bf16.h"
#include "slowfeat/nn/cnn.h"
#include "slowfeat/nn/cnn_bf16.h"
#include "slowfeat/nn/gemm_bf16.h"
#include "slowfeat/nn/layers_bf16.h"
#include "slowfeat/nn/optim_bf16.h"
#include "slowfeat/nn/precision.h"

namespace sf_entry_points {
namespace {

constexpr uint32_t kSentinelWord = 0xA5A5A5A5u;

bool all_words(const uint32_t* p, size_t n, uint32_t v) {
  for (size_t i = 0; i < n; ++i)
    if (p[i] != v) return false;
  return true;
}

// --- everywhere: the arena side and precision.cpp ---

void cnn_bf16_weights_init() {
  std::vector<uint8_t> memory(sf::nn::CnnBf16Weights::arena_bytes(kTiny, true));
  sf::nn::CnnBf16Weights w;
  sf::nn::CnnShape bad = kTiny;
  bad.conv2 = 0;
  sf::Arena arena(memory.data(), memory.size());
  EXPECT_STATUS(w.init(bad, true, arena), StatusCode::kInvalidArgument);  // as CnnWorkspace::init
  EXPECT_EQ(arena.used(), 0u);
  sf::Arena small(memory.data(), memory.size() / 2);
  EXPECT_STATUS(w.init(kTiny, true, small), StatusCode::kOutOfMemory);
  EXPECT_FALSE(w.ready_for(kTiny, false));  // nothing half set up: cnn_check_call refuses it
  EXPECT_EQ(w.fc1, nullptr);
  EXPECT_TRUE(w.init(kTiny, true, arena).is_ok());  // and the valid call
  EXPECT_TRUE(w.ready_for(kTiny, true));
  sf::nn::CnnShape other = kTiny;
  other.hidden = 5;
  EXPECT_FALSE(w.ready_for(other, false));
}

void cnn_bf16_scratch_init() {
  std::vector<uint8_t> memory(sf::nn::CnnBf16Scratch::arena_bytes(kTiny, 2, true));
  sf::nn::CnnBf16Scratch s;
  sf::Arena arena(memory.data(), memory.size());
  sf::nn::CnnShape bad = kTiny;
  bad.actions = 0;
  EXPECT_STATUS(s.init(bad, 2, true, arena), StatusCode::kInvalidArgument);
  EXPECT_STATUS(s.init(kTiny, 0, true, arena), StatusCode::kInvalidArgument);  // batch 0, as CnnWorkspace::init
  sf::Arena small(memory.data(), 16);
  EXPECT_STATUS(s.init(kTiny, 2, true, small), StatusCode::kOutOfMemory);
  EXPECT_EQ(s.words, nullptr);
  EXPECT_EQ(s.capacity, 0u);  // cnn_check_call sees an empty scratch, not a capacity without words
  EXPECT_TRUE(s.init(kTiny, 2, true, arena).is_ok());
}

void precision_name() {
  EXPECT_STREQ(sf::nn::precision_name(static_cast<sf::nn::Precision>(7)), "unknown");
  EXPECT_STREQ(sf::nn::precision_name(sf::nn::Precision::kBf16), "bf16");
}

void parse_precision() {
  sf::nn::Precision p = sf::nn::Precision::kBf16;
  EXPECT_FALSE(sf::nn::parse_precision(nullptr, p));
  EXPECT_FALSE(sf::nn::parse_precision("", p));
  EXPECT_FALSE(sf::nn::parse_precision("FP32", p));
  EXPECT_FALSE(sf::nn::parse_precision("fp32 ", p));
  EXPECT_EQ(p, sf::nn::Precision::kBf16);  // untouched
}

void precision_supported() {
  sf::nn::CpuFeatures all;
  all.avx512f = all.avx512bw = all.avx512vl = all.avx512dq = all.avx512bf16 = all.os_saves_zmm = true;
  EXPECT_STATUS(sf::nn::precision_supported(static_cast<sf::nn::Precision>(7), all), StatusCode::kInvalidArgument);
  EXPECT_STATUS(sf::nn::precision_supported(static_cast<sf::nn::Precision>(7)), StatusCode::kInvalidArgument);
  EXPECT_STATUS(sf::nn::precision_supported(sf::nn::Precision::kBf16, sf::nn::CpuFeatures{}),
                StatusCode::kInvalidArgument);
  sf::nn::CpuFeatures no_bf16 = all;
  no_bf16.avx512bf16 = false;
  EXPECT_STATUS(sf::nn::precision_supported(sf::nn::Precision::kBf16, no_bf16), StatusCode::kInvalidArgument);
  sf::nn::CpuFeatures no_zmm = all;
  no_zmm.os_saves_zmm = false;  // the OS does not save the 512-bit state
  EXPECT_STATUS(sf::nn::precision_supported(sf::nn::Precision::kBf16, no_zmm), StatusCode::kInvalidArgument);
  EXPECT_TRUE(sf::nn::precision_supported(sf::nn::Precision::kF32, sf::nn::CpuFeatures{}).is_ok());
}

// --- bf16 hardware: the kernels ---

void bf16_pack_rows() {
  const float x[8] = {1, 2, 3, 4, 5, 6, 7, 8};
  uint32_t out[4];
  for (uint32_t& w : out) w = kSentinelWord;
  sf::nn::bf16_pack_rows(nullptr, 4, 2, 4, out, 2);
  sf::nn::bf16_pack_rows(x, 3, 2, 4, out, 2);  // ld < n
  sf::nn::bf16_pack_rows(x, 4, 2, 4, out, 1);  // ld_out below a row's 2 words
  EXPECT_TRUE(all_words(out, 4, kSentinelWord));
  sf::nn::bf16_pack_rows(x, 4, 2, 4, nullptr, 2);  // no crash
  sf::nn::bf16_pack_rows(x, 4, 2, 4, out, 2);  // and the valid call writes
  EXPECT_FALSE(all_words(out, 4, kSentinelWord));
}

void bf16_pack_row_pairs() {
  const float x[12] = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12};
  uint32_t out[8];
  for (uint32_t& w : out) w = kSentinelWord;
  sf::nn::bf16_pack_row_pairs(nullptr, 4, 3, 4, out, 4);
  sf::nn::bf16_pack_row_pairs(x, 2, 3, 4, out, 4);  // ld < n
  sf::nn::bf16_pack_row_pairs(x, 4, 3, 4, out, 3);  // two output rows, ld_out < n
  EXPECT_TRUE(all_words(out, 8, kSentinelWord));
  sf::nn::bf16_pack_row_pairs(x, 4, 3, 4, out, 4);
  EXPECT_FALSE(all_words(out, 8, kSentinelWord));
}

void gemm_bf16_bcast() {
  // C [2][3] = A [2][2 steps] . B [2 steps][3], words of ones.
  const uint32_t one = 0x3f803f80u;  // (1.0, 1.0) as bf16
  const uint32_t a[4] = {one, one, one, one}, b[6] = {one, one, one, one, one, one};
  float c[6];
  for (float& v : c) v = kSentinel;
  const sf::nn::Bf16Bcast good{2, 3, 2, a, 2, 1, b, 3, c, 3};
  sf::nn::Bf16Bcast g = good;
  g.a = nullptr;
  sf::nn::gemm_bf16_bcast(g);
  g = good;
  g.b = nullptr;
  sf::nn::gemm_bf16_bcast(g);
  g = good;
  g.ldb = 2;  // below the 3 columns of B
  sf::nn::gemm_bf16_bcast(g);
  g = good;
  g.ldc = 2;  // below the 3 columns of C
  sf::nn::gemm_bf16_bcast(g);
  EXPECT_TRUE(all_equal(c, 6, kSentinel));
  g = good;
  g.c = nullptr;
  sf::nn::gemm_bf16_bcast(g);  // no crash
  sf::nn::gemm_bf16_bcast(good);
  EXPECT_EQ(c[0], 4.0f);  // 2 steps x 2 products of 1
}

void gemm_bf16_dot() {
  const uint32_t one = 0x3f803f80u;
  const uint32_t a[6] = {one, one, one, one, one, one}, b[6] = {one, one, one, one, one, one};
  float c[4];
  for (float& v : c) v = kSentinel;
  // C [2][2] += A [2][3 words] . B [2][3 words]^T
  sf::nn::gemm_bf16_dot(2, 2, 3, nullptr, 3, b, 3, c, 2);
  sf::nn::gemm_bf16_dot(2, 2, 3, a, 3, nullptr, 3, c, 2);
  sf::nn::gemm_bf16_dot(2, 2, 3, a, 2, b, 3, c, 2);  // lda < words
  sf::nn::gemm_bf16_dot(2, 2, 3, a, 3, b, 2, c, 2);  // ldb < words
  sf::nn::gemm_bf16_dot(2, 2, 3, a, 3, b, 3, c, 1);  // ldc < cols
  EXPECT_TRUE(all_equal(c, 4, kSentinel));
  sf::nn::gemm_bf16_dot(2, 2, 3, a, 3, b, 3, nullptr, 2);  // no crash
  for (float& v : c) v = 0.0f;
  sf::nn::gemm_bf16_dot(2, 2, 3, a, 3, b, 3, c, 2);
  EXPECT_EQ(c[3], 6.0f);
}

sf::nn::Conv2dDims tiny_conv() { return sf::nn::Conv2dDims{1, 1, 1, 4, 4, 3, 2, 1}; }

// W [1][9] as row words and pair words.
struct TinyConvWeights {
  std::vector<uint32_t> rows, pairs;
  TinyConvWeights() : rows(sf::nn::bf16_words(9)), pairs(9) {
    const std::vector<float> w(9, 0.5f);
    sf::nn::bf16_pack_rows(w.data(), 9, 1, 9, rows.data(), rows.size());
    sf::nn::bf16_pack_row_pairs(w.data(), 9, 1, 9, pairs.data(), 9);
  }
};

void conv2d_bf16_forward() {
  const sf::nn::Conv2dDims d = tiny_conv();
  TinyConvWeights w;
  std::vector<float> in(16, 1.0f), b(1, 0.0f), block(sf::nn::conv_block_floats(d)), out(4, kSentinel);
  std::vector<uint32_t> scratch(sf::nn::conv_bf16_scratch_words(d, false));
  sf::nn::conv2d_bf16_forward(d, nullptr, w.rows.data(), b.data(), block.data(), scratch.data(), out.data(), false);
  sf::nn::conv2d_bf16_forward(d, in.data(), nullptr, b.data(), block.data(), scratch.data(), out.data(), false);
  sf::nn::conv2d_bf16_forward(d, in.data(), w.rows.data(), nullptr, block.data(), scratch.data(), out.data(), false);
  sf::nn::conv2d_bf16_forward(d, in.data(), w.rows.data(), b.data(), block.data(), nullptr, out.data(), false);
  sf::nn::Conv2dDims bad = d;
  bad.stride = 0;  // out_h() would divide by zero
  sf::nn::conv2d_bf16_forward(bad, in.data(), w.rows.data(), b.data(), block.data(), scratch.data(), out.data(), false);
  bad = d;
  bad.kernel = 7;  // larger than the padded input
  sf::nn::conv2d_bf16_forward(bad, in.data(), w.rows.data(), b.data(), block.data(), scratch.data(), out.data(), false);
  EXPECT_TRUE(all_equal(out.data(), out.size(), kSentinel));
  sf::nn::conv2d_bf16_forward(d, in.data(), w.rows.data(), b.data(), block.data(), scratch.data(), out.data(), false);
  EXPECT_FALSE(all_equal(out.data(), out.size(), kSentinel));
}

void conv2d_bf16_backward() {
  const sf::nn::Conv2dDims d = tiny_conv();
  TinyConvWeights w;
  std::vector<float> in(16, 1.0f), dout(4, 1.0f), block(sf::nn::conv_block_floats(d)), dw(9, kSentinel),
      db(1, kSentinel), din(16, kSentinel), dw_scratch(9);
  std::vector<uint32_t> scratch(sf::nn::conv_bf16_scratch_words(d, true));
  const auto call = [&](const sf::nn::Conv2dDims& dd, const float* i, const float* o, uint32_t* s, bool acc,
                        float* dws) {
    sf::nn::conv2d_bf16_backward(dd, i, w.pairs.data(), o, dw.data(), db.data(), block.data(), s, din.data(), acc,
                                 nullptr, dws);
  };
  call(d, nullptr, dout.data(), scratch.data(), false, dw_scratch.data());
  call(d, in.data(), nullptr, scratch.data(), false, dw_scratch.data());
  call(d, in.data(), dout.data(), nullptr, false, dw_scratch.data());
  call(d, in.data(), dout.data(), scratch.data(), true, nullptr);  // accumulating needs dw_scratch
  sf::nn::Conv2dDims bad = d;
  bad.kernel = 0;
  call(bad, in.data(), dout.data(), scratch.data(), false, dw_scratch.data());
  sf::nn::conv2d_bf16_backward(d, in.data(), nullptr, dout.data(), dw.data(), db.data(), block.data(), scratch.data(),
                               din.data(), false, nullptr, dw_scratch.data());  // null W pairs
  EXPECT_TRUE(all_equal(dw.data(), dw.size(), kSentinel));
  EXPECT_TRUE(all_equal(db.data(), db.size(), kSentinel));
  EXPECT_TRUE(all_equal(din.data(), din.size(), kSentinel));
  call(d, in.data(), dout.data(), scratch.data(), false, dw_scratch.data());
  EXPECT_FALSE(all_equal(dw.data(), dw.size(), kSentinel));
}

// W [2 out][3 in]: row words [2][2] and pair words [1][3].
struct TinyLinearWeights {
  std::vector<uint32_t> rows, pairs;
  TinyLinearWeights() : rows(2 * sf::nn::bf16_words(3)), pairs(3) {
    const float w[6] = {1, 1, 1, 1, 1, 1};
    sf::nn::bf16_pack_rows(w, 3, 2, 3, rows.data(), sf::nn::bf16_words(3));
    sf::nn::bf16_pack_row_pairs(w, 3, 2, 3, pairs.data(), 3);
  }
};

void linear_bf16_forward() {
  TinyLinearWeights w;
  const sf::nn::LinearDims d{2, 3, 2};
  float x[6] = {1, 2, 3, 4, 5, 6}, b[2] = {0, 0};
  float y[4] = {kSentinel, kSentinel, kSentinel, kSentinel};
  std::vector<uint32_t> scratch(sf::nn::linear_bf16_scratch_words(d, false));
  sf::nn::linear_bf16_forward(sf::nn::LinearDims{2, 3, 2, 2, 0}, x, w.rows.data(), b, y, scratch.data());  // ldx < in
  sf::nn::linear_bf16_forward(sf::nn::LinearDims{2, 3, 2, 0, 1}, x, w.rows.data(), b, y, scratch.data());  // ldy < out
  sf::nn::linear_bf16_forward(d, x, nullptr, b, y, scratch.data());
  sf::nn::linear_bf16_forward(d, x, w.rows.data(), nullptr, y, scratch.data());
  sf::nn::linear_bf16_forward(d, x, w.rows.data(), b, y, nullptr);
  EXPECT_TRUE(all_equal(y, 4, kSentinel));
  sf::nn::linear_bf16_forward(d, x, w.rows.data(), b, y, scratch.data());
  EXPECT_EQ(y[0], 6.0f);
}

void linear_bf16_backward() {
  TinyLinearWeights w;
  const sf::nn::LinearDims d{2, 3, 2};
  float x[6] = {1, 2, 3, 4, 5, 6}, dy[4] = {1, 1, 1, 1};
  float dw[6], db[2], dx[6];
  for (float* p : {dw, dx})
    for (int i = 0; i < 6; ++i) p[i] = kSentinel;
  db[0] = db[1] = kSentinel;
  std::vector<uint32_t> scratch(sf::nn::linear_bf16_scratch_words(d, true));
  uint32_t* s = scratch.data();
  const uint32_t* wp = w.pairs.data();
  sf::nn::linear_bf16_backward(sf::nn::LinearDims{2, 3, 2, 2, 0}, x, wp, dy, dw, db, dx, s, false, nullptr);  // ldx < in
  sf::nn::linear_bf16_backward(d, x, wp, nullptr, dw, db, dx, s, false, nullptr);
  sf::nn::linear_bf16_backward(d, x, wp, dy, nullptr, db, dx, s, false, nullptr);
  sf::nn::linear_bf16_backward(d, x, wp, dy, dw, nullptr, dx, s, false, nullptr);
  sf::nn::linear_bf16_backward(d, x, nullptr, dy, dw, db, dx, s, false, nullptr);
  sf::nn::linear_bf16_backward(d, x, wp, dy, dw, db, dx, nullptr, false, nullptr);
  EXPECT_TRUE(all_equal(dw, 6, kSentinel));
  EXPECT_TRUE(all_equal(db, 2, kSentinel));
  EXPECT_TRUE(all_equal(dx, 6, kSentinel));
  sf::nn::linear_bf16_backward(d, x, wp, dy, dw, db, dx, s, false, nullptr);
  EXPECT_EQ(db[0], 2.0f);
}

// bf16 weights of kTiny (with the backward copies) in their own arena, every word a sentinel.
struct TinyBf16 {
  std::vector<uint8_t> memory;
  sf::nn::CnnBf16Weights w;
  std::vector<float> params;
  TinyBf16() : memory(sf::nn::CnnBf16Weights::arena_bytes(kTiny, true)), params(kTiny.param_floats()) {
    sf::Arena arena(memory.data(), memory.size());
    EXPECT_TRUE(w.init(kTiny, true, arena).is_ok());
    std::memset(memory.data(), kSentinelByte, memory.size());
    sf::Pcg32 rng(5);
    sf::nn::cnn_init_params(kTiny, params.data(), rng);
  }
  bool untouched() const { return all_equal(memory.data(), memory.size(), kSentinelByte); }
};

void cnn_bf16_convert() {
  TinyBf16 t;
  sf::nn::CnnShape other = kTiny;
  other.hidden = 8;  // more fc1 rows than the copies hold
  sf::nn::cnn_bf16_convert(other, t.params.data(), t.w);
  sf::nn::cnn_bf16_convert(kTiny, nullptr, t.w);
  EXPECT_TRUE(t.untouched());
  sf::nn::CnnBf16Weights never;
  sf::nn::cnn_bf16_convert(kTiny, t.params.data(), never);  // never initialised: no crash
  sf::nn::cnn_bf16_convert(kTiny, t.params.data(), t.w);
  EXPECT_FALSE(t.untouched());
}

void cnn_bf16_copy() {
  TinyBf16 from, to;
  sf::nn::cnn_bf16_convert(kTiny, from.params.data(), from.w);
  sf::nn::CnnBf16Weights never;
  sf::nn::cnn_bf16_copy(kTiny, never, to.w);
  sf::nn::CnnShape other = kTiny;
  other.conv3 = 4;
  sf::nn::cnn_bf16_copy(other, from.w, to.w);
  EXPECT_TRUE(to.untouched());
  sf::nn::cnn_bf16_copy(kTiny, from.w, never);  // no crash
  sf::nn::cnn_bf16_copy(kTiny, from.w, to.w);
  EXPECT_FALSE(to.untouched());
}

void adam_f32_step_bf16() {
  TinyBf16 t;
  const size_t n = kTiny.param_floats();
  std::vector<float> p(n, kSentinel), g(n, 1.0f), m(n, kSentinel), v(n, kSentinel);
  const sf::nn::AdamCoefficients k = sf::nn::AdamCoefficients::at(sf::nn::AdamConfig{}, 1);
  const auto step = [&](const sf::nn::AdamCoefficients& kk, float scale, const sf::nn::CnnShape& s, float* mm,
                        uint32_t task, uint32_t tasks) {
    sf::nn::adam_f32_step_bf16(kk, scale, s, p.data(), g.data(), mm, v.data(), t.w, task, tasks);
  };
  step(k, kNaN, kTiny, m.data(), 0, 1);
  step(k, 1.0f, kTiny, nullptr, 0, 1);
  step(sf::nn::AdamCoefficients::at(sf::nn::AdamConfig{}, 0), 1.0f, kTiny, m.data(), 0, 1);  // t = 0
  sf::nn::CnnShape other = kTiny;
  other.hidden = 8;
  step(k, 1.0f, other, m.data(), 0, 1);  // weights made for kTiny
  step(k, 1.0f, kTiny, m.data(), 1, 1);  // task outside 0..tasks-1
  step(k, 1.0f, kTiny, m.data(), 0, 0);  // no tasks (a division by zero)
  EXPECT_TRUE(all_equal(p.data(), n, kSentinel));
  EXPECT_TRUE(all_equal(m.data(), n, kSentinel));
  EXPECT_TRUE(all_equal(v.data(), n, kSentinel));
  EXPECT_TRUE(all_equal(g.data(), n, 1.0f));
  EXPECT_TRUE(t.untouched());
  std::fill(m.begin(), m.end(), 0.0f);
  std::fill(v.begin(), v.end(), 0.0f);
  step(k, 1.0f, kTiny, m.data(), 0, 1);
  EXPECT_FALSE(t.untouched());
}

const EntryPointCase kCases[] = {
    {"sf::nn::CnnBf16Weights::init", cnn_bf16_weights_init},
    {"sf::nn::CnnBf16Scratch::init", cnn_bf16_scratch_init},
    {"sf::nn::precision_name", precision_name},
    {"sf::nn::parse_precision", parse_precision},
    {"sf::nn::precision_supported", precision_supported},  // both overloads
};

const EntryPointCase kBf16HardwareCases[] = {
    {"sf::nn::bf16_pack_rows", bf16_pack_rows},
    {"sf::nn::bf16_pack_row_pairs", bf16_pack_row_pairs},
    {"sf::nn::gemm_bf16_bcast", gemm_bf16_bcast},
    {"sf::nn::gemm_bf16_dot", gemm_bf16_dot},
    {"sf::nn::conv2d_bf16_forward", conv2d_bf16_forward},
    {"sf::nn::conv2d_bf16_backward", conv2d_bf16_backward},
    {"sf::nn::linear_bf16_forward", linear_bf16_forward},
    {"sf::nn::linear_bf16_backward", linear_bf16_backward},
    {"sf::nn::cnn_bf16_convert", cnn_bf16_convert},
    {"sf::nn::cnn_bf16_copy", cnn_bf16_copy},
    {"sf::nn::adam_f32_step_bf16", adam_f32_step_bf16},
};

const CannotFail kCannotFail[] = {
    {"sf::nn::detect_cpu_features", "no arguments (CPUID / XGETBV of the calling host)"},
    {"sf::nn::CnnBf16Weights::ready_for", "inline query (not in nm): the check the functions above make"},
};

}  // namespace

ModuleTables nn_bf16_entry_points() { return ModuleTables{"nn_bf16", kCases, kBf16HardwareCases, kCannotFail}; }

}  // namespace sf_entry_points
