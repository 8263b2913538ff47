// The int8 kernels against the independent references of quant_reference.h, on every path this
// build has (portable always; AVX-512 VNNI on a host built for it), bit for bit; requantisation
// corner cases; argument checks. (The DSP path is checked the same way on the emulated M7 by
// the quant self-test suite and the host/board comparison of firmware.controller.*.)
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <vector>

#include "quant_reference.h"
#include "slowfeat/core/rng.h"
#include "slowfeat/quant/arena_plan.h"
#include "slowfeat/quant/kernels.h"
#include "slowfeat/quant/requant.h"

namespace sf {
namespace quant {
namespace {

std::vector<KernelPath> host_paths() {
  std::vector<KernelPath> p;
  for (KernelPath k : kKernelPaths)
    if (k != KernelPath::kArmDsp && kernel_path_available(k)) p.push_back(k);
  return p;
}

TEST(Requantize, MatchesDefinitionOnEdgesAndRandomValues) {
  const int32_t accs[] = {0, 1, -1, 2, -2, 3, -3, 127, -128, 1 << 20, -(1 << 20), INT32_MAX, INT32_MIN, INT32_MIN + 1,
                          (1 << 30), -(1 << 30), 12345678, -12345678};
  const int32_t mults[] = {0, 1 << 30, (1 << 30) + 1, INT32_MAX, 1518500250, 1073741825};
  for (int32_t a : accs)
    for (int32_t m : mults)
      for (int32_t s = -31; s <= 30; ++s) ASSERT_EQ(requantize(a, m, s), testref::requantize(a, m, s)) << a << " " << m << " " << s;
  Pcg32 rng(7);
  for (int i = 0; i < 200000; ++i) {
    const int32_t a = static_cast<int32_t>(rng.next_u32());
    const int32_t m = static_cast<int32_t>((1u << 30) + (rng.next_u32() >> 2));
    const int32_t s = static_cast<int32_t>(rng.below(62)) - 31;
    ASSERT_EQ(requantize(a, m, s), testref::requantize(a, m, s)) << a << " " << m << " " << s;
  }
}

TEST(Requantize, TiesRoundAsCmsisNn) {
  // acc * M = 2^30 exactly with shift 0: the high multiply rounds the half up (to 1);
  // -2^30 rounds up to 0 (TFLite's reference would give -1 here).
  EXPECT_EQ(requantize(1, 1 << 30, 0), 1);
  EXPECT_EQ(requantize(-1, 1 << 30, 0), 0);
  // A rounding right shift rounds ties away from zero: 3/2 -> 2, -3/2 -> -2.
  EXPECT_EQ(requantize(3, 1 << 30, 0), 2);   // high = 1.5 -> 2 (half up)
  EXPECT_EQ(requantize(6, 1 << 30, -1), 2);  // high = 3, 3/2 = 1.5 -> 2
  EXPECT_EQ(requantize(-6, 1 << 30, -1), -2);
}

TEST(Requantize, LeftShiftSaturates) {
  // 2^30 << 2 leaves int32: saturates to INT32_MAX before the multiply (CMSIS-NN would wrap).
  EXPECT_EQ(requantize(1 << 30, INT32_MAX, 2), testref::requantize(1 << 30, INT32_MAX, 2));
  EXPECT_EQ(requantize(1 << 30, INT32_MAX, 2), INT32_MAX - 1);  // (2^31 - 1)^2 / 2^31, rounded
  EXPECT_EQ(requantize(INT32_MIN, INT32_MAX, 30), testref::requantize(INT32_MIN, INT32_MAX, 30));
}

TEST(QuantizeMultiplier, RepresentsTheRealValue) {
  Pcg32 rng(3);
  for (int i = 0; i < 10000; ++i) {
    const double m = std::ldexp(0.5 + 0.5 * rng.uniform_double(), static_cast<int>(rng.below(61)) - 30);
    const Multiplier q = quantize_multiplier(m);
    ASSERT_GE(q.multiplier, 1 << 30);
    const double back = std::ldexp(static_cast<double>(q.multiplier), q.shift - 31);
    ASSERT_NEAR(back / m, 1.0, 1e-9) << m;
  }
}

TEST(QuantizeMultiplier, CornerCases) {
  EXPECT_EQ(quantize_multiplier(0.0).multiplier, 0);
  EXPECT_EQ(quantize_multiplier(-1.0).multiplier, 0);
  EXPECT_EQ(quantize_multiplier(std::nan("")).multiplier, 0);
  EXPECT_EQ(quantize_multiplier(1e-12).multiplier, 0);  // below 2^-32: output is the zero point
  const Multiplier one = quantize_multiplier(1.0);
  EXPECT_EQ(one.multiplier, 1 << 30);
  EXPECT_EQ(one.shift, 1);
  // 1 - 2^-40 rounds up to 2^31, renormalised to 2^30 with the next exponent.
  const Multiplier near_one = quantize_multiplier(1.0 - std::ldexp(1.0, -40));
  EXPECT_EQ(near_one.multiplier, 1 << 30);
  EXPECT_EQ(near_one.shift, 1);
  const Multiplier huge = quantize_multiplier(1e30);  // clamped: outputs saturate anyway
  EXPECT_EQ(huge.shift, 30);
  EXPECT_EQ(huge.multiplier, INT32_MAX);
  // Every value the clamp passes still requantises inside int32 without UB.
  EXPECT_GE(requantize(1000, huge.multiplier, huge.shift), INT32_MAX - 1);
}

TEST(ChooseActQuant, ZeroIsExactAndEndsAreReachable) {
  const ActQuant relu = choose_act_quant(0.0f, 6.0f);
  EXPECT_EQ(relu.zero_point, -128);
  EXPECT_FLOAT_EQ(relu.scale, 6.0f / 255.0f);
  const ActQuant neg = choose_act_quant(-4.0f, 0.0f);  // zero point at the top end
  EXPECT_EQ(neg.zero_point, 127);
  EXPECT_EQ(quantize_value(0.0f, neg), 127);
  EXPECT_EQ(quantize_value(-4.0f, neg), -128);
  const ActQuant both = choose_act_quant(-1.0f, 3.0f);
  EXPECT_EQ(quantize_value(0.0f, both), both.zero_point);
  EXPECT_EQ(quantize_value(1e9f, both), 127);     // saturates
  EXPECT_EQ(quantize_value(-1e9f, both), -128);
  const ActQuant none = choose_act_quant(0.0f, 0.0f);  // nothing but zeros seen
  EXPECT_GT(none.scale, 0.0f);
  EXPECT_EQ(quantize_value(0.0f, none), none.zero_point);
  const ActQuant tiny = choose_act_quant(0.0f, 1e-35f);  // widened, never a denormal scale
  EXPECT_GE(tiny.scale, static_cast<float>(kMinScale));
  const ActQuant pos = choose_act_quant(2.0f, 5.0f);  // widened to contain 0
  EXPECT_EQ(pos.zero_point, -128);
}

struct ConvCase {
  ConvS8Dims d;
  int32_t in_zp, out_zp, act_min, act_max;
};

void run_conv_case(const ConvCase& c, uint64_t seed, bool saturating_input = false) {
  Pcg32 rng(seed);
  const ConvS8Dims& d = c.d;
  std::vector<int8_t> in = testref::random_i8(rng, d.in_bytes());
  if (saturating_input)
    for (size_t i = 0; i < in.size(); ++i) in[i] = (i % 3 == 0) ? -128 : 127;
  std::vector<int8_t> w = testref::random_i8(rng, static_cast<size_t>(d.out_c) * d.k(), -127, 127);
  std::vector<int32_t> bias(d.out_c), mult(d.out_c), shift(d.out_c);
  for (uint32_t o = 0; o < d.out_c; ++o) {
    bias[o] = static_cast<int32_t>(rng.below(200001)) - 100000;
    const Multiplier m = quantize_multiplier(std::ldexp(0.5 + 0.5 * rng.uniform_double(), -static_cast<int>(rng.below(12)) - 6));
    mult[o] = m.multiplier;
    shift[o] = m.shift;
  }
  if (d.out_c > 2) {  // an all-zero channel
    for (uint32_t k = 0; k < d.k(); ++k) w[k] = 0;
  }
  if (d.out_c > 9) {  // a multiplier above 1 (a left shift): the vector paths' other branch
    const Multiplier m = quantize_multiplier(1.5);
    mult[9] = m.multiplier;
    shift[9] = m.shift;
  }
  const S8Params p{c.in_zp, c.out_zp, c.act_min, c.act_max};
  const std::vector<int64_t> acc = testref::conv_acc(d, p, in, w, bias);
  std::vector<int8_t> expect(acc.size());
  for (size_t i = 0; i < acc.size(); ++i) {
    const uint32_t o = static_cast<uint32_t>(i % d.out_c);
    expect[i] = testref::output(acc[i], mult[o], shift[o], p);
  }
  const std::vector<int8_t> wi = testref::interleave(w, d.out_c, d.k());
  for (KernelPath path : host_paths()) {
    for (RowOrder order : {RowOrder::kAscending, RowOrder::kDescending}) {
      std::vector<uint8_t> scratch(conv2d_s8_scratch_bytes_for(path, d) + 8);
      std::vector<int8_t> out(d.out_bytes(), 0x55);
      const Status st = conv2d_s8_with(path, d, p, PerChannel{mult.data(), shift.data()}, in.data(), wi.data(),
                                       bias.data(), out.data(), scratch.data(), scratch.size(), order);
      ASSERT_TRUE(st.is_ok()) << st.message();
      ASSERT_EQ(out, expect) << kernel_path_name(path) << " " << d.in_h << "x" << d.in_w << "x" << d.in_c << " -> " << d.out_c;
    }
  }
}

TEST(Conv2dS8, MatchesReferenceOnEveryPath) {
  const ConvCase cases[] = {
      {{64, 64, 3, 16, 3, 2, 1}, -128, -128, -128, 127},  // the paper's conv1
      {{32, 32, 16, 32, 3, 2, 1}, -128, -128, -128, 127},
      {{16, 16, 32, 64, 3, 2, 1}, -128, -128, -128, 127},
      {{9, 7, 3, 5, 3, 2, 1}, 17, 3, 3, 127},             // odd sizes, odd channel count, ReLU at zp 3
      {{8, 8, 8, 24, 3, 2, 1}, 127, -128, -128, 127},     // input zero point at the top end
      {{7, 11, 5, 70, 3, 1, 1}, -5, 100, -20, 110},       // stride 1, > 64 channels, a clamp
      {{6, 6, 4, 1, 3, 2, 0}, 0, 0, -128, 127},           // no padding, one channel
  };
  uint64_t seed = 100;
  for (const ConvCase& c : cases) run_conv_case(c, seed++);
}

TEST(Conv2dS8, SaturatingInputs) {
  run_conv_case({{16, 16, 16, 16, 3, 2, 1}, -128, -128, -128, 127}, 5, true);
  run_conv_case({{16, 16, 3, 8, 3, 2, 1}, 127, 0, 0, 127}, 6, true);
}

void run_fc_case(uint32_t n_in, uint32_t n_out, int32_t zp, int32_t out_zp, int32_t act_min, uint64_t seed) {
  Pcg32 rng(seed);
  const FcS8Dims d{n_in, n_out};
  const std::vector<int8_t> in = testref::random_i8(rng, n_in);
  std::vector<int8_t> w = testref::random_i8(rng, static_cast<size_t>(n_out) * n_in, -127, 127);
  std::vector<int32_t> bias(n_out), mult(n_out), shift(n_out);
  for (uint32_t o = 0; o < n_out; ++o) {
    bias[o] = static_cast<int32_t>(rng.below(2000001)) - 1000000;
    const Multiplier m = quantize_multiplier(std::ldexp(0.5 + 0.5 * rng.uniform_double(), -static_cast<int>(rng.below(10)) - 10));
    mult[o] = m.multiplier;
    shift[o] = m.shift;
  }
  if (n_out > 9) {  // a multiplier above 1 (a left shift): the vector paths' other branch
    const Multiplier m = quantize_multiplier(1.5);
    mult[9] = m.multiplier;
    shift[9] = m.shift;
  }
  const S8Params p{zp, out_zp, act_min, 127};
  const std::vector<int64_t> acc = testref::fc_acc(d, zp, in, w, bias);
  const std::vector<int8_t> wi = testref::interleave(w, n_out, n_in);
  for (KernelPath path : host_paths()) {
    std::vector<uint8_t> scratch(fully_connected_s8_scratch_bytes_for(path, d));
    std::vector<int8_t> out(n_out);
    ASSERT_TRUE(fully_connected_s8_with(path, d, p, PerChannel{mult.data(), shift.data()}, in.data(), wi.data(),
                                        bias.data(), out.data(), scratch.data(), scratch.size())
                    .is_ok());
    for (uint32_t o = 0; o < n_out; ++o)
      ASSERT_EQ(out[o], testref::output(acc[o], mult[o], shift[o], p)) << kernel_path_name(path) << " output " << o;
    std::vector<int32_t> raw(n_out);
    ASSERT_TRUE(fully_connected_s8_s32_with(path, d, zp, in.data(), wi.data(), bias.data(), raw.data(), scratch.data(),
                                            scratch.size())
                    .is_ok());
    for (uint32_t o = 0; o < n_out; ++o) ASSERT_EQ(raw[o], acc[o]) << kernel_path_name(path) << " accumulator " << o;
  }
}

TEST(FullyConnectedS8, MatchesReferenceOnEveryPath) {
  run_fc_case(4096, 512, -128, -128, -128, 1);  // the paper's fc1
  run_fc_case(612, 9, 5, 0, -128, 2);           // a transfer head's shape
  run_fc_case(517, 9, -128, 0, -128, 3);        // inputs not a multiple of 4
  run_fc_case(64, 131, 127, -7, -7, 4);         // outputs beyond one 128-block, zero point 127
  run_fc_case(3, 1, 0, 0, -128, 5);
}

TEST(FullyConnectedS8, SaturatingAccumulatorStaysExact) {
  // The largest magnitudes the scheme allows: |x - zp| = 255, |w| = 127, 65536 inputs.
  const uint32_t n = kMaxAccTerms;
  const FcS8Dims d{n, 2};
  std::vector<int8_t> in(n, 127), w(2 * static_cast<size_t>(n));
  for (size_t i = 0; i < n; ++i) w[i] = 127, w[n + i] = -127;
  std::vector<int32_t> bias = {kMaxBiasMagnitude, -kMaxBiasMagnitude};
  const std::vector<int8_t> wi = testref::interleave(w, 2, n);
  for (KernelPath path : host_paths()) {
    std::vector<uint8_t> scratch(fully_connected_s8_scratch_bytes_for(path, d));
    std::vector<int32_t> raw(2);
    ASSERT_TRUE(fully_connected_s8_s32_with(path, d, -128, in.data(), wi.data(), bias.data(), raw.data(),
                                            scratch.data(), scratch.size())
                    .is_ok());
    EXPECT_EQ(raw[0], static_cast<int64_t>(n) * 255 * 127 + kMaxBiasMagnitude) << kernel_path_name(path);
    EXPECT_EQ(raw[1], -static_cast<int64_t>(n) * 255 * 127 - kMaxBiasMagnitude) << kernel_path_name(path);
  }
}

TEST(Conv2dS8, InPlaceAtThePlannedWindowMatchesOutOfPlace) {
  // Output written over the input at the tightest offsets conv_overlap_window allows.
  const ConvS8Dims dims[] = {{64, 64, 3, 16, 3, 2, 1}, {64, 64, 3, 8, 3, 2, 1}, {32, 32, 16, 32, 3, 2, 1},
                             {32, 32, 8, 16, 3, 2, 1}, {16, 16, 32, 64, 3, 2, 1}};
  uint64_t seed = 11;
  for (const ConvS8Dims& d : dims) {
    Pcg32 rng(seed++);
    const std::vector<int8_t> in = testref::random_i8(rng, d.in_bytes());
    std::vector<int8_t> w = testref::random_i8(rng, static_cast<size_t>(d.out_c) * d.k(), -127, 127);
    std::vector<int32_t> bias(d.out_c, 100), mult(d.out_c, 1 << 30), shift(d.out_c, -9);
    const std::vector<int8_t> wi = testref::interleave(w, d.out_c, d.k());
    const S8Params p{-128, -128, -128, 127};
    const OverlapWindow win = conv_overlap_window(d);
    for (KernelPath path : host_paths()) {
      std::vector<uint8_t> scratch(conv2d_s8_scratch_bytes_for(path, d));
      std::vector<int8_t> expect(d.out_bytes());
      ASSERT_TRUE(conv2d_s8_with(path, d, p, PerChannel{mult.data(), shift.data()}, in.data(), wi.data(), bias.data(),
                                 expect.data(), scratch.data(), scratch.size())
                      .is_ok());
      for (int side = 0; side < 2; ++side) {
        const long delta = side == 0 ? win.asc : win.desc;  // out - in
        const RowOrder order = side == 0 ? RowOrder::kAscending : RowOrder::kDescending;
        const long lo = delta < 0 ? delta : 0;
        const long hi = std::max<long>(static_cast<long>(d.in_bytes()), delta + static_cast<long>(d.out_bytes()));
        std::vector<int8_t> buf(static_cast<size_t>(hi - lo), 0);
        int8_t* in_p = buf.data() - lo;
        int8_t* out_p = in_p + delta;
        std::memcpy(in_p, in.data(), in.size());
        ASSERT_TRUE(conv2d_s8_with(path, d, p, PerChannel{mult.data(), shift.data()}, in_p, wi.data(), bias.data(),
                                   out_p, scratch.data(), scratch.size(), order)
                        .is_ok());
        ASSERT_EQ(0, std::memcmp(out_p, expect.data(), expect.size()))
            << kernel_path_name(path) << " side " << side << " delta " << delta;
      }
    }
  }
}

TEST(Kernels, RejectBadArguments) {
  const ConvS8Dims d{8, 8, 4, 4, 3, 2, 1};
  std::vector<int8_t> in(d.in_bytes()), w(d.weight_bytes()), out(d.out_bytes());
  std::vector<int32_t> bias(4), mult(4, 1 << 30), shift(4, -1);
  std::vector<uint8_t> scratch(conv2d_s8_scratch_bytes_any(d));
  const PerChannel q{mult.data(), shift.data()};
  const S8Params ok{};
  auto conv = [&](const ConvS8Dims& dd, const S8Params& p, const PerChannel& qq, const int8_t* i, size_t sb) {
    return conv2d_s8(dd, p, qq, i, w.data(), bias.data(), out.data(), scratch.data(), sb).code();
  };
  EXPECT_EQ(conv(d, ok, q, in.data(), scratch.size()), StatusCode::kOk);
  EXPECT_EQ(conv(d, ok, q, nullptr, scratch.size()), StatusCode::kInvalidArgument);
  EXPECT_EQ(conv(d, S8Params{200, 0, -128, 127}, q, in.data(), scratch.size()), StatusCode::kInvalidArgument);
  EXPECT_EQ(conv(d, S8Params{0, 0, 10, 5}, q, in.data(), scratch.size()), StatusCode::kInvalidArgument);
  EXPECT_EQ(conv(d, ok, PerChannel{mult.data(), nullptr}, in.data(), scratch.size()), StatusCode::kInvalidArgument);
  std::vector<int32_t> bad_shift(4, 31);
  EXPECT_EQ(conv(d, ok, PerChannel{mult.data(), bad_shift.data()}, in.data(), scratch.size()),
            StatusCode::kInvalidArgument);
  ConvS8Dims zero = d;
  zero.in_c = 0;
  EXPECT_EQ(conv(zero, ok, q, in.data(), scratch.size()), StatusCode::kInvalidArgument);
  if (conv2d_s8_scratch_bytes(d) > 0) {
    EXPECT_EQ(conv(d, ok, q, in.data(), 1), StatusCode::kOutOfMemory);
  }
  EXPECT_EQ(conv2d_s8_with(static_cast<KernelPath>(9), d, ok, q, in.data(), w.data(), bias.data(), out.data(),
                           scratch.data(), scratch.size())
                .code(),
            StatusCode::kInvalidArgument);
  const FcS8Dims f{16, 4};
  std::vector<int8_t> fw(f.weight_bytes()), fin(16), fout(4);
  std::vector<uint8_t> fs(fully_connected_s8_scratch_bytes_any(f));
  EXPECT_EQ(fully_connected_s8(f, ok, q, fin.data(), fw.data(), bias.data(), fout.data(), fs.data(), fs.size()).code(),
            StatusCode::kOk);
  EXPECT_EQ(fully_connected_s8(FcS8Dims{0, 4}, ok, q, fin.data(), fw.data(), bias.data(), fout.data(), fs.data(), fs.size())
                .code(),
            StatusCode::kInvalidArgument);
  EXPECT_EQ(fully_connected_s8(f, ok, q, fin.data(), nullptr, bias.data(), fout.data(), fs.data(), fs.size()).code(),
            StatusCode::kInvalidArgument);
  EXPECT_EQ(fully_connected_s8_s32(f, 300, fin.data(), fw.data(), bias.data(), mult.data(), fs.data(), fs.size()).code(),
            StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace quant
}  // namespace sf
