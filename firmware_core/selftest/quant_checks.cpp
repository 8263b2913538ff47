// Self-test suite for slowfeat/quant: every kernel path this build has (arm-dsp on the
// controller, avx512-vnni on a host built for it) gives the portable path's results bit for
// bit on random layers of the networks' shapes and on awkward ones (odd sizes and channel
// counts, zero points at both ends, clamps, an all-zero channel), including convolutions that
// write over their own input at the arena plan's overlap windows; bad arguments are refused.
#include <cstring>

#include "check.h"
#include "slowfeat/core/rng.h"
#include "slowfeat/quant/arena_plan.h"
#include "slowfeat/quant/kernels.h"
#include "slowfeat/quant/requant.h"
#include "suites.h"

#if defined(__arm__) && !defined(__linux__)
#define SF_QUANT_SCRATCH_SECTION __attribute__((section(".psram")))
#else
#define SF_QUANT_SCRATCH_SECTION
#endif

namespace sf {
namespace selftest {

namespace {

using quant::ConvS8Dims;
using quant::FcS8Dims;
using quant::KernelPath;
using quant::PerChannel;
using quant::RowOrder;
using quant::S8Params;

// Room for the largest case below (paper conv1 input + output, fc weights), in PSRAM on the board.
constexpr size_t kPool = 160u * 1024u;
alignas(16) uint8_t g_pool[kPool] SF_QUANT_SCRATCH_SECTION;

struct Pool {
  size_t used = 0;
  template <typename T>
  T* take(size_t n) {
    used = (used + 15u) & ~static_cast<size_t>(15u);
    if (used + n * sizeof(T) > kPool) return nullptr;
    T* p = reinterpret_cast<T*>(g_pool + used);
    used += n * sizeof(T);
    return p;
  }
};

void fill(Pcg32& rng, int8_t* p, size_t n, int lo, int hi) {
  for (size_t i = 0; i < n; ++i) p[i] = static_cast<int8_t>(lo + static_cast<int>(rng.below(static_cast<uint32_t>(hi - lo + 1))));
}

// Shifts in [min_shift, min_shift + span): the DSP path's fast requantisation takes [-24, -1],
// anything else (0, left shifts, right shifts beyond 24) the general one.
void fill_requant(Pcg32& rng, int32_t* bias, int32_t* mult, int32_t* shift, uint32_t n, int min_shift, int span = 6) {
  for (uint32_t o = 0; o < n; ++o) {
    bias[o] = static_cast<int32_t>(rng.below(100001)) - 50000;
    mult[o] = static_cast<int32_t>((1u << 30) + (rng.next_u32() >> 2));
    shift[o] = min_shift + static_cast<int32_t>(rng.below(static_cast<uint32_t>(span)));
  }
}

bool same(const int8_t* a, const int8_t* b, size_t n) { return std::memcmp(a, b, n) == 0; }

void check_conv(Checker& c, KernelPath path, const ConvS8Dims& d, const S8Params& p, uint64_t seed,
                int min_shift = -14, int span = 6) {
  Pool pool;
  Pcg32 rng(seed);
  int8_t* in = pool.take<int8_t>(d.in_bytes());
  int8_t* w = pool.take<int8_t>(d.weight_bytes());
  int32_t* bias = pool.take<int32_t>(d.out_c);
  int32_t* mult = pool.take<int32_t>(d.out_c);
  int32_t* shift = pool.take<int32_t>(d.out_c);
  int8_t* ref = pool.take<int8_t>(d.out_bytes());
  int8_t* out = pool.take<int8_t>(d.out_bytes());
  const size_t scratch_bytes = quant::conv2d_s8_scratch_bytes_any(d);
  uint8_t* scratch = pool.take<uint8_t>(scratch_bytes);
  if (!SF_CHECK(c, scratch != nullptr)) return;
  fill(rng, in, d.in_bytes(), -128, 127);
  fill(rng, w, d.weight_bytes(), -127, 127);
  for (uint32_t g = 0; g < d.k_padded() / 4; ++g)  // weights of the padded inputs are 0
    for (uint32_t o = 0; o < d.out_c; ++o)
      for (uint32_t j = 0; j < 4; ++j)
        if (4 * g + j >= d.k()) w[(g * d.out_c + o) * 4 + j] = 0;
  if (d.out_c > 1)  // an all-zero channel
    for (uint32_t g = 0; g < d.k_padded() / 4; ++g) std::memset(w + (g * d.out_c + 1) * 4, 0, 4);
  fill_requant(rng, bias, mult, shift, d.out_c, min_shift, span);
  const PerChannel q{mult, shift};
  SF_CHECK(c, quant::conv2d_s8_with(KernelPath::kPortable, d, p, q, in, w, bias, ref, scratch, scratch_bytes).is_ok());
  std::memset(out, 0x5a, d.out_bytes());
  SF_CHECK(c, quant::conv2d_s8_with(path, d, p, q, in, w, bias, out, scratch, scratch_bytes).is_ok());
  SF_CHECK(c, same(ref, out, d.out_bytes()));
  // Over its own input, at the tightest offsets of both row orders.
  const quant::OverlapWindow win = quant::conv_overlap_window(d);
  for (int side = 0; side < 2; ++side) {
    const long delta = side == 0 ? win.asc : win.desc;
    const long lo = delta < 0 ? delta : 0;
    const long in_end = static_cast<long>(d.in_bytes()), out_end = delta + static_cast<long>(d.out_bytes());
    const long hi = in_end > out_end ? in_end : out_end;
    int8_t* buf = pool.take<int8_t>(static_cast<size_t>(hi - lo));
    if (!SF_CHECK(c, buf != nullptr)) return;
    int8_t* in_p = buf - lo;
    std::memcpy(in_p, in, d.in_bytes());
    SF_CHECK(c, quant::conv2d_s8_with(path, d, p, q, in_p, w, bias, in_p + delta, scratch, scratch_bytes,
                                      side == 0 ? RowOrder::kAscending : RowOrder::kDescending)
                    .is_ok());
    SF_CHECK(c, same(ref, in_p + delta, d.out_bytes()));
  }
}

void check_fc(Checker& c, KernelPath path, uint32_t n_in, uint32_t n_out, const S8Params& p, uint64_t seed,
              int min_shift = -18, int span = 6) {
  Pool pool;
  Pcg32 rng(seed);
  const FcS8Dims d{n_in, n_out};
  int8_t* in = pool.take<int8_t>(n_in);
  int8_t* w = pool.take<int8_t>(d.weight_bytes());
  int32_t* bias = pool.take<int32_t>(n_out);
  int32_t* mult = pool.take<int32_t>(n_out);
  int32_t* shift = pool.take<int32_t>(n_out);
  int8_t* ref = pool.take<int8_t>(n_out);
  int8_t* out = pool.take<int8_t>(n_out);
  int32_t* acc_ref = pool.take<int32_t>(n_out);
  int32_t* acc = pool.take<int32_t>(n_out);
  const size_t scratch_bytes = quant::fully_connected_s8_scratch_bytes_any(d);
  uint8_t* scratch = pool.take<uint8_t>(scratch_bytes);
  if (!SF_CHECK(c, scratch != nullptr)) return;
  fill(rng, in, n_in, -128, 127);
  fill(rng, w, d.weight_bytes(), -127, 127);
  for (uint32_t g = 0; g < d.in_padded() / 4; ++g)
    for (uint32_t o = 0; o < n_out; ++o)
      for (uint32_t j = 0; j < 4; ++j)
        if (4 * g + j >= n_in) w[(g * n_out + o) * 4 + j] = 0;
  fill_requant(rng, bias, mult, shift, n_out, min_shift, span);
  const PerChannel q{mult, shift};
  SF_CHECK(c, quant::fully_connected_s8_with(KernelPath::kPortable, d, p, q, in, w, bias, ref, scratch, scratch_bytes).is_ok());
  SF_CHECK(c, quant::fully_connected_s8_with(path, d, p, q, in, w, bias, out, scratch, scratch_bytes).is_ok());
  SF_CHECK(c, same(ref, out, n_out));
  SF_CHECK(c, quant::fully_connected_s8_s32_with(KernelPath::kPortable, d, p.input_zero_point, in, w, bias, acc_ref,
                                                 scratch, scratch_bytes)
                  .is_ok());
  SF_CHECK(c, quant::fully_connected_s8_s32_with(path, d, p.input_zero_point, in, w, bias, acc, scratch, scratch_bytes).is_ok());
  SF_CHECK(c, std::memcmp(acc_ref, acc, n_out * sizeof(int32_t)) == 0);
}

}  // namespace

void run_quant_checks(Checker& c) {
  c.begin_suite("quant.requantize");
  // Spot values of the rounding rule (CMSIS-NN's double rounding), the same on every target.
  SF_CHECK(c, quant::requantize(1, 1 << 30, 0) == 1);
  SF_CHECK(c, quant::requantize(-1, 1 << 30, 0) == 0);
  SF_CHECK(c, quant::requantize(6, 1 << 30, -1) == 2);
  SF_CHECK(c, quant::requantize(-6, 1 << 30, -1) == -2);
  SF_CHECK(c, quant::requantize(1 << 30, 0x7fffffff, 2) == 0x7ffffffe);
  SF_CHECK(c, quant::requantize(-1000000, 1518500250, -31) == 0);
  c.begin_suite("quant.kernel_paths");
  uint64_t seed = 1;
  for (KernelPath path : quant::kKernelPaths) {
    if (path == KernelPath::kPortable || !quant::kernel_path_available(path)) continue;
    c.print("  quant: checking the ");
    c.print(quant::kernel_path_name(path));
    c.print(" path against the portable one\n");
    check_conv(c, path, ConvS8Dims{64, 64, 3, 16, 3, 2, 1}, S8Params{-128, -128, -128, 127}, seed++);
    check_conv(c, path, ConvS8Dims{64, 64, 3, 8, 3, 2, 1}, S8Params{-128, -128, -128, 127}, seed++);
    check_conv(c, path, ConvS8Dims{32, 32, 16, 32, 3, 2, 1}, S8Params{-128, -128, -128, 127}, seed++);
    check_conv(c, path, ConvS8Dims{16, 16, 32, 64, 3, 2, 1}, S8Params{-128, -128, -128, 127}, seed++);
    check_conv(c, path, ConvS8Dims{32, 32, 8, 16, 3, 2, 1}, S8Params{-128, -128, -128, 127}, seed++);
    check_conv(c, path, ConvS8Dims{9, 7, 3, 5, 3, 2, 1}, S8Params{17, 3, 3, 127}, seed++);
    check_conv(c, path, ConvS8Dims{8, 8, 8, 24, 3, 2, 1}, S8Params{127, -128, -128, 127}, seed++);
    check_conv(c, path, ConvS8Dims{7, 11, 5, 70, 3, 1, 1}, S8Params{-5, 100, -20, 110}, seed++);
    check_conv(c, path, ConvS8Dims{8, 8, 12, 6, 3, 2, 1}, S8Params{-128, -128, -128, 127}, seed++);  // stride 24
    check_fc(c, path, 4096, 22, S8Params{-128, -128, -128, 127}, seed++);
    check_fc(c, path, 612, 9, S8Params{5, 0, -128, 127}, seed++);
    check_fc(c, path, 517, 9, S8Params{-128, 0, -128, 127}, seed++);
    check_fc(c, path, 64, 131, S8Params{127, -7, -7, 127}, seed++);
    check_fc(c, path, 3, 1, S8Params{0, 0, -128, 127}, seed++);
    // Shifts from -31 to 8 (the general requantisation), with and without a ReLU at -128.
    check_conv(c, path, ConvS8Dims{16, 16, 16, 32, 3, 2, 1}, S8Params{-128, -128, -128, 127}, seed++, -31, 40);
    check_conv(c, path, ConvS8Dims{16, 16, 8, 16, 3, 2, 1}, S8Params{3, 9, -50, 100}, seed++, -31, 40);
    check_fc(c, path, 256, 64, S8Params{-128, -128, -128, 127}, seed++, -31, 40);
  }
  c.begin_suite("quant.arguments");
  {
    const ConvS8Dims d{8, 8, 4, 4, 3, 2, 1};
    Pool pool;
    int8_t* buf = pool.take<int8_t>(1024);
    int32_t* i32 = pool.take<int32_t>(16);
    if (SF_CHECK(c, buf && i32)) {
      for (int i = 0; i < 4; ++i) i32[i] = 1 << 30, i32[4 + i] = -1, i32[8 + i] = 0;
      const PerChannel q{i32, i32 + 4};
      SF_CHECK(c, quant::conv2d_s8(d, S8Params{}, q, nullptr, buf, i32 + 8, buf, buf + 512, 512).code() ==
                      StatusCode::kInvalidArgument);
      SF_CHECK(c, quant::conv2d_s8(d, S8Params{300, 0, -128, 127}, q, buf, buf, i32 + 8, buf, buf + 512, 512).code() ==
                      StatusCode::kInvalidArgument);
      SF_CHECK(c, quant::fully_connected_s8(FcS8Dims{0, 4}, S8Params{}, q, buf, buf, i32 + 8, buf, buf + 512, 512).code() ==
                      StatusCode::kInvalidArgument);
      SF_CHECK(c, quant::fully_connected_s8(FcS8Dims{16, 4}, S8Params{}, q, buf, buf, i32 + 8, buf, buf + 512, 0).code() !=
                      StatusCode::kOk ||
                      quant::fully_connected_s8_scratch_bytes(FcS8Dims{16, 4}) == 0);
    }
  }
}

}  // namespace selftest
}  // namespace sf
