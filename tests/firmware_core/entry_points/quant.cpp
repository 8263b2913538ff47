// Bad-argument cases of sf::quant (quant/: the int8 kernels, the quantised model and its
// blob, the policy runner, post-training quantisation, requantisation). The valid inputs are
// built as tests/quant/ builds them, but from firmware_core alone: a tiny float network
// quantised with fixed activation ranges.
#include "entry_points.h"

#include "slowfeat/core/arena.h"
#include "slowfeat/core/rng.h"
#include "slowfeat/nn/cnn.h"
#include "slowfeat/quant/kernels.h"
#include "slowfeat/quant/model.h"
#include "slowfeat/quant/policy_runner.h"
#include "slowfeat/quant/quantize.h"
#include "slowfeat/quant/requant.h"

namespace sf_entry_points {
namespace {

namespace q = sf::quant;

constexpr q::KernelPath kNoSuchPath = static_cast<q::KernelPath>(9);
constexpr int8_t kSentinelI8 = static_cast<int8_t>(0x5A);

bool all_i8(const int8_t* p, size_t n, int8_t v) {
  for (size_t i = 0; i < n; ++i)
    if (p[i] != v) return false;
  return true;
}
bool all_i32(const int32_t* p, size_t n, int32_t v) {
  for (size_t i = 0; i < n; ++i)
    if (p[i] != v) return false;
  return true;
}

// --- kernels ---

// A valid 4 x 4 x 4 -> 2 x 2 x 2 convolution (3x3, stride 2, pad 1) with its buffers (k = 36:
// no padding weights, which the layout requires to be zero).
struct TinyConvS8 {
  q::ConvS8Dims d{4, 4, 4, 2, 3, 2, 1};
  q::S8Params p{};
  std::vector<int8_t> input, weights, output;
  std::vector<int32_t> bias, mult, shift;
  std::vector<uint64_t> scratch;
  TinyConvS8()
      : input(d.in_bytes(), 3), weights(d.weight_bytes(), 1), output(d.out_bytes(), kSentinelI8), bias(2, 10),
        mult(2, 1 << 30), shift(2, 0), scratch(q::conv2d_s8_scratch_bytes_any(d) / 8 + 1) {}
  q::PerChannel per_channel() const { return q::PerChannel{mult.data(), shift.data()}; }
  size_t scratch_bytes() const { return scratch.size() * 8; }
  Status run(q::KernelPath path, const q::ConvS8Dims& dd, const q::S8Params& pp, const q::PerChannel& pc,
             const int8_t* in, size_t sb) {
    return q::conv2d_s8_with(path, dd, pp, pc, in, weights.data(), bias.data(), output.data(), scratch.data(), sb);
  }
};

// Everything conv2d_s8_with refuses, on `path`; the output keeps its sentinels.
void conv_rejects(q::KernelPath path) {
  TinyConvS8 t;
  const size_t sb = t.scratch_bytes();
  const q::PerChannel pc = t.per_channel();
  EXPECT_STATUS(t.run(kNoSuchPath, t.d, t.p, pc, t.input.data(), sb), StatusCode::kInvalidArgument);
  EXPECT_STATUS(t.run(path, t.d, t.p, pc, nullptr, sb), StatusCode::kInvalidArgument);
  EXPECT_STATUS(q::conv2d_s8_with(path, t.d, t.p, pc, t.input.data(), t.weights.data(), t.bias.data(), nullptr,
                                  t.scratch.data(), sb),
                StatusCode::kInvalidArgument);
  q::ConvS8Dims d = t.d;
  d.in_c = 0;
  EXPECT_STATUS(t.run(path, d, t.p, pc, t.input.data(), sb), StatusCode::kInvalidArgument);
  d = t.d;
  d.stride = 0;  // out_h() would divide by zero
  EXPECT_STATUS(t.run(path, d, t.p, pc, t.input.data(), sb), StatusCode::kInvalidArgument);
  d = t.d;
  d.pad = 3;  // pad >= kernel
  EXPECT_STATUS(t.run(path, d, t.p, pc, t.input.data(), sb), StatusCode::kInvalidArgument);
  d = t.d;
  d.in_c = 8192;  // k beyond the accumulator bound
  EXPECT_STATUS(t.run(path, d, t.p, pc, t.input.data(), sb), StatusCode::kInvalidArgument);
  q::S8Params p = t.p;
  p.input_zero_point = 200;
  EXPECT_STATUS(t.run(path, t.d, p, pc, t.input.data(), sb), StatusCode::kInvalidArgument);
  p = t.p;
  p.act_min = 10;
  p.act_max = -10;
  EXPECT_STATUS(t.run(path, t.d, p, pc, t.input.data(), sb), StatusCode::kInvalidArgument);
  EXPECT_STATUS(t.run(path, t.d, t.p, q::PerChannel{}, t.input.data(), sb), StatusCode::kInvalidArgument);
  t.shift[1] = 31;
  EXPECT_STATUS(t.run(path, t.d, t.p, pc, t.input.data(), sb), StatusCode::kInvalidArgument);
  t.shift[1] = 0;
  t.mult[0] = -1;
  EXPECT_STATUS(t.run(path, t.d, t.p, pc, t.input.data(), sb), StatusCode::kInvalidArgument);
  t.mult[0] = 1 << 30;
  t.bias[1] = q::kMaxBiasMagnitude + 1;
  EXPECT_STATUS(t.run(path, t.d, t.p, pc, t.input.data(), sb), StatusCode::kInvalidArgument);
  t.bias[1] = 10;
  EXPECT_STATUS(t.run(path, t.d, t.p, pc, t.input.data(), q::conv2d_s8_scratch_bytes_for(path, t.d) - 1),
                StatusCode::kOutOfMemory);
  EXPECT_TRUE(all_i8(t.output.data(), t.output.size(), kSentinelI8));
  ASSERT_TRUE(t.run(path, t.d, t.p, pc, t.input.data(), sb).is_ok());  // and the valid call writes
  EXPECT_FALSE(all_i8(t.output.data(), t.output.size(), kSentinelI8));
}

void conv2d_s8_with() {
  for (q::KernelPath path : q::kKernelPaths)
    if (q::kernel_path_available(path)) conv_rejects(path);
}

void conv2d_s8() {
  TinyConvS8 t;
  const q::PerChannel pc = t.per_channel();
  EXPECT_STATUS(q::conv2d_s8(t.d, t.p, pc, t.input.data(), nullptr, t.bias.data(), t.output.data(), t.scratch.data(),
                             t.scratch_bytes()),
                StatusCode::kInvalidArgument);
  EXPECT_STATUS(q::conv2d_s8(t.d, t.p, pc, t.input.data(), t.weights.data(), t.bias.data(), t.output.data(), nullptr,
                             t.scratch_bytes()),
                StatusCode::kOutOfMemory);
  EXPECT_TRUE(all_i8(t.output.data(), t.output.size(), kSentinelI8));
}

// A valid 8 -> 3 fully connected layer with its buffers (no padding weights).
struct TinyFcS8 {
  q::FcS8Dims d{8, 3};
  q::S8Params p{};
  std::vector<int8_t> input, weights, output;
  std::vector<int32_t> bias, mult, shift, acc;
  std::vector<uint64_t> scratch;
  TinyFcS8()
      : input(8, 2), weights(d.weight_bytes(), 1), output(3, kSentinelI8), bias(3, 5), mult(3, 1 << 30), shift(3, 0),
        acc(3, 77), scratch(q::fully_connected_s8_scratch_bytes_any(d) / 8 + 1) {}
  q::PerChannel per_channel() const { return q::PerChannel{mult.data(), shift.data()}; }
  size_t scratch_bytes() const { return scratch.size() * 8; }
};

void fc_rejects(q::KernelPath path) {
  TinyFcS8 t;
  const size_t sb = t.scratch_bytes();
  const q::PerChannel pc = t.per_channel();
  const auto run = [&](q::KernelPath pa, const q::FcS8Dims& d, const q::S8Params& p, const q::PerChannel& c,
                       const int8_t* in, size_t bytes) {
    return q::fully_connected_s8_with(pa, d, p, c, in, t.weights.data(), t.bias.data(), t.output.data(),
                                      t.scratch.data(), bytes);
  };
  EXPECT_STATUS(run(kNoSuchPath, t.d, t.p, pc, t.input.data(), sb), StatusCode::kInvalidArgument);
  EXPECT_STATUS(run(path, t.d, t.p, pc, nullptr, sb), StatusCode::kInvalidArgument);
  EXPECT_STATUS(run(path, q::FcS8Dims{0, 3}, t.p, pc, t.input.data(), sb), StatusCode::kInvalidArgument);
  EXPECT_STATUS(run(path, q::FcS8Dims{q::kMaxAccTerms + 1, 3}, t.p, pc, t.input.data(), sb),
                StatusCode::kInvalidArgument);
  q::S8Params p = t.p;
  p.output_zero_point = -129;
  EXPECT_STATUS(run(path, t.d, p, pc, t.input.data(), sb), StatusCode::kInvalidArgument);
  EXPECT_STATUS(run(path, t.d, t.p, q::PerChannel{t.mult.data(), nullptr}, t.input.data(), sb),
                StatusCode::kInvalidArgument);
  t.shift[2] = -32;
  EXPECT_STATUS(run(path, t.d, t.p, pc, t.input.data(), sb), StatusCode::kInvalidArgument);
  t.shift[2] = 0;
  t.bias[0] = -q::kMaxBiasMagnitude - 1;
  EXPECT_STATUS(run(path, t.d, t.p, pc, t.input.data(), sb), StatusCode::kInvalidArgument);
  t.bias[0] = 5;
  const size_t need = q::fully_connected_s8_scratch_bytes_for(path, t.d);
  if (need > 0) EXPECT_STATUS(run(path, t.d, t.p, pc, t.input.data(), need - 1), StatusCode::kOutOfMemory);
  EXPECT_TRUE(all_i8(t.output.data(), t.output.size(), kSentinelI8));
  ASSERT_TRUE(run(path, t.d, t.p, pc, t.input.data(), sb).is_ok());
  EXPECT_FALSE(all_i8(t.output.data(), t.output.size(), kSentinelI8));
}

void fully_connected_s8_with() {
  for (q::KernelPath path : q::kKernelPaths)
    if (q::kernel_path_available(path)) fc_rejects(path);
}

void fully_connected_s8() {
  TinyFcS8 t;
  EXPECT_STATUS(q::fully_connected_s8(t.d, t.p, t.per_channel(), t.input.data(), t.weights.data(), nullptr,
                                      t.output.data(), t.scratch.data(), t.scratch_bytes()),
                StatusCode::kInvalidArgument);
  EXPECT_TRUE(all_i8(t.output.data(), t.output.size(), kSentinelI8));
}

void fc_s32_rejects(q::KernelPath path) {
  TinyFcS8 t;
  const size_t sb = t.scratch_bytes();
  const auto run = [&](q::KernelPath pa, const q::FcS8Dims& d, int32_t zp, const int8_t* in, int32_t* acc,
                       size_t bytes) {
    return q::fully_connected_s8_s32_with(pa, d, zp, in, t.weights.data(), t.bias.data(), acc, t.scratch.data(), bytes);
  };
  EXPECT_STATUS(run(kNoSuchPath, t.d, 0, t.input.data(), t.acc.data(), sb), StatusCode::kInvalidArgument);
  EXPECT_STATUS(run(path, t.d, 0, nullptr, t.acc.data(), sb), StatusCode::kInvalidArgument);
  EXPECT_STATUS(run(path, t.d, 0, t.input.data(), nullptr, sb), StatusCode::kInvalidArgument);
  EXPECT_STATUS(run(path, q::FcS8Dims{8, 0}, 0, t.input.data(), t.acc.data(), sb), StatusCode::kInvalidArgument);
  EXPECT_STATUS(run(path, t.d, 128, t.input.data(), t.acc.data(), sb), StatusCode::kInvalidArgument);
  t.bias[1] = q::kMaxBiasMagnitude + 1;
  EXPECT_STATUS(run(path, t.d, 0, t.input.data(), t.acc.data(), sb), StatusCode::kInvalidArgument);
  t.bias[1] = 5;
  const size_t need = q::fully_connected_s8_scratch_bytes_for(path, t.d);
  if (need > 0) EXPECT_STATUS(run(path, t.d, 0, t.input.data(), t.acc.data(), need - 1), StatusCode::kOutOfMemory);
  EXPECT_TRUE(all_i32(t.acc.data(), t.acc.size(), 77));
  ASSERT_TRUE(run(path, t.d, 0, t.input.data(), t.acc.data(), sb).is_ok());
  EXPECT_EQ(t.acc[0], 5 + 8 * 2);
}

void fully_connected_s8_s32_with() {
  for (q::KernelPath path : q::kKernelPaths)
    if (q::kernel_path_available(path)) fc_s32_rejects(path);
}

void fully_connected_s8_s32() {
  TinyFcS8 t;
  EXPECT_STATUS(q::fully_connected_s8_s32(t.d, 0, t.input.data(), nullptr, t.bias.data(), t.acc.data(),
                                          t.scratch.data(), t.scratch_bytes()),
                StatusCode::kInvalidArgument);
  EXPECT_TRUE(all_i32(t.acc.data(), t.acc.size(), 77));
}

void kernel_path_name() {
  EXPECT_STREQ(q::kernel_path_name(kNoSuchPath), "unknown");
  EXPECT_STREQ(q::kernel_path_name(q::KernelPath::kPortable), "portable");
}

void kernel_path_available() {
  EXPECT_FALSE(q::kernel_path_available(kNoSuchPath));
  EXPECT_TRUE(q::kernel_path_available(q::KernelPath::kPortable));
}

// --- quantisation, the model, its blob, the runner ---

// kTiny without extra inputs: 3 x 8 x 8 -> 2/2/2 channels -> 4 hidden -> 3 actions.
constexpr sf::nn::CnnShape kQTiny{3, 8, 2, 2, 2, 4, 0, 3};

q::PolicyRanges tiny_ranges() {
  q::PolicyRanges r;
  for (q::TensorRange& a : r.net.act) a = q::TensorRange{0.0f, 2.0f};
  r.net.hidden = q::TensorRange{0.0f, 4.0f};
  return r;
}

// A quantised kQTiny in its own memory.
struct TinyQuant {
  std::vector<float> params;
  q::FloatPolicy f;
  std::vector<uint64_t> memory;
  sf::Arena arena;
  q::QuantPolicyStorage storage;
  TinyQuant() : params(kQTiny.param_floats()), memory(q::QuantPolicyStorage::arena_bytes(float_policy()) / 8 + 1),
                arena(memory.data(), memory.size() * 8) {
    sf::Pcg32 rng(11);
    sf::nn::cnn_init_params(kQTiny, params.data(), rng);
    f = float_policy();
    EXPECT_TRUE(storage.quantize(f, tiny_ranges(), arena).is_ok());
  }
  q::FloatPolicy float_policy() const {
    q::FloatPolicy fp;
    fp.net_shape = kQTiny;
    fp.net_params = params.data();
    return fp;
  }
  const q::QuantPolicy& policy() const { return storage.policy(); }
};

void quant_storage_quantize() {
  TinyQuant t;
  std::vector<uint64_t> memory(t.memory.size());
  sf::Arena arena(memory.data(), memory.size() * 8);
  q::QuantPolicyStorage s;
  q::FloatPolicy f = t.f;
  f.net_params = nullptr;
  EXPECT_STATUS(s.quantize(f, tiny_ranges(), arena), StatusCode::kInvalidArgument);
  f = t.f;
  f.net_shape.conv1 = 0;  // check_cnn_shape refuses it, as CnnWorkspace::init does
  EXPECT_STATUS(s.quantize(f, tiny_ranges(), arena), StatusCode::kInvalidArgument);
  f = t.f;
  f.net_shape.in_size = 0x10000u;  // beyond what check_cnn_shape accepts: refused before any size is computed
  EXPECT_STATUS(s.quantize(f, tiny_ranges(), arena), StatusCode::kInvalidArgument);
  EXPECT_EQ(arena.used(), 0u);
  f = t.f;
  f.transfer = true;  // without a source or projection
  EXPECT_STATUS(s.quantize(f, tiny_ranges(), arena), StatusCode::kInvalidArgument);
  float mean[4] = {}, matrix[8] = {};
  double values[2] = {};
  sf::features::Projection pr;
  pr.input_dim = 4;
  pr.output_dim = 2;  // the new network has no extra inputs for it
  pr.mean = sf::Span<float>(mean, 4);
  pr.matrix = sf::Span<float>(matrix, 8);
  pr.values = sf::Span<double>(values, 2);
  f.source_shape = kQTiny;
  f.source_params = t.params.data();
  f.projection = &pr;
  EXPECT_STATUS(s.quantize(f, tiny_ranges(), arena), StatusCode::kShapeMismatch);
  f.net_shape.extra = 2;
  f.source_shape.in_size = 16;  // source and new network see different frames
  EXPECT_STATUS(s.quantize(f, tiny_ranges(), arena), StatusCode::kShapeMismatch);
  sf::Arena small(memory.data(), 256);
  EXPECT_STATUS(s.quantize(t.f, tiny_ranges(), small), StatusCode::kOutOfMemory);
  EXPECT_EQ(s.policy().net.shape.actions, 0u);  // policy() still the empty one
  EXPECT_EQ(s.policy().net.fc1.weights, nullptr);
}

void validate_policy() {
  TinyQuant t;
  EXPECT_TRUE(q::validate_policy(t.policy()).is_ok());
  EXPECT_STATUS(q::validate_policy(q::QuantPolicy{}), StatusCode::kInvalidArgument);
  q::QuantPolicy p = t.policy();
  p.net.conv[1].conv.in_c = 7;  // dims disagree with the shape
  EXPECT_STATUS(q::validate_policy(p), StatusCode::kInvalidArgument);
  p = t.policy();
  p.net.q_scale = nullptr;
  EXPECT_STATUS(q::validate_policy(p), StatusCode::kInvalidArgument);
  p = t.policy();
  std::vector<int32_t> shift(p.net.conv[0].out_channels(), 0);
  shift[0] = 31;
  p.net.conv[0].shift = shift.data();
  EXPECT_STATUS(q::validate_policy(p), StatusCode::kInvalidArgument);
  p = t.policy();
  p.net.fc1.params.act_min = p.net.fc1.output.zero_point + 1;  // fc1 must end in its ReLU
  EXPECT_STATUS(q::validate_policy(p), StatusCode::kInvalidArgument);
  p = t.policy();
  p.net.conv[2].input.scale = 0.5f;  // not conv2's output quantisation
  EXPECT_STATUS(q::validate_policy(p), StatusCode::kInvalidArgument);
  p = t.policy();
  p.transfer = true;  // without a source network
  EXPECT_STATUS(q::validate_policy(p), StatusCode::kInvalidArgument);
}

void save_policy() {
  TinyQuant t;
  std::vector<uint8_t> buf(q::policy_blob_bytes(t.policy()), kSentinelByte);
  EXPECT_STATUS(q::save_policy(q::QuantPolicy{}, sf::Span<uint8_t>(buf.data(), buf.size())).status(),
                StatusCode::kInvalidArgument);
  EXPECT_STATUS(q::save_policy(t.policy(), sf::Span<uint8_t>(buf.data(), buf.size() - 1)).status(),
                StatusCode::kOutOfMemory);
  EXPECT_STATUS(q::save_policy(t.policy(), sf::Span<uint8_t>(nullptr, buf.size() - 1)).status(),
                StatusCode::kOutOfMemory);
  EXPECT_TRUE(all_equal(buf.data(), buf.size(), kSentinelByte));
}

void load_policy() {
  TinyQuant t;
  std::vector<uint64_t> aligned(q::policy_blob_bytes(t.policy()) / 8 + 1);
  uint8_t* buf = reinterpret_cast<uint8_t*>(aligned.data());
  const sf::Result<size_t> n = q::save_policy(t.policy(), sf::Span<uint8_t>(buf, aligned.size() * 8));
  ASSERT_TRUE(n.is_ok());
  EXPECT_TRUE(q::load_policy(sf::Span<const uint8_t>(buf, n.value())).is_ok());
  EXPECT_STATUS(q::load_policy(sf::Span<const uint8_t>(nullptr, 0)).status(), StatusCode::kTruncated);
  EXPECT_STATUS(q::load_policy(sf::Span<const uint8_t>(buf, n.value() - 9)).status(), StatusCode::kTruncated);
  const std::vector<uint8_t> other = small_blob();
  EXPECT_STATUS(q::load_policy(sf::Span<const uint8_t>(other.data(), other.size())).status(), StatusCode::kWrongKind);
  buf[n.value() / 2] ^= 0x10;
  EXPECT_STATUS(q::load_policy(sf::Span<const uint8_t>(buf, n.value())).status(), StatusCode::kCorrupt);  // CRC
}

void layer_name() {
  EXPECT_STREQ(q::layer_name(-1), "");
  EXPECT_STREQ(q::layer_name(5), "");
  EXPECT_STREQ(q::layer_name(4), "head");
}

// An 8-byte aligned arena for the runner, filled with sentinels.
struct RunnerArena {
  std::vector<uint64_t> memory;
  explicit RunnerArena(size_t bytes) : memory(bytes / 8 + 2) {
    std::memset(memory.data(), kSentinelByte, memory.size() * 8);
  }
  uint8_t* data() { return reinterpret_cast<uint8_t*>(memory.data()); }
  sf::Span<uint8_t> span() { return sf::Span<uint8_t>(data(), memory.size() * 8); }
};

void policy_runner_plan_for() {
  TinyQuant t;
  EXPECT_TRUE(q::PolicyRunner::plan_for(t.policy(), q::KernelPath::kPortable).ok);
  EXPECT_TRUE(q::PolicyRunner::plan_for(t.policy(), q::KernelPath::kArmDsp).ok);  // any path: the controller's
  q::QuantPolicy p = t.policy();
  p.net.conv[1].conv.in_c = 7;  // no plan from dims validate_policy refuses
  const q::ArenaPlan bad = q::PolicyRunner::plan_for(p, q::KernelPath::kPortable);
  EXPECT_FALSE(bad.ok);
  EXPECT_EQ(bad.total_bytes, 0u);
  EXPECT_FALSE(q::PolicyRunner::plan_for(q::QuantPolicy{}, q::KernelPath::kPortable).ok);
}

void policy_runner_init() {
  TinyQuant t;
  const q::KernelPath path = q::KernelPath::kPortable;
  RunnerArena a(q::PolicyRunner::arena_bytes(t.policy(), path));
  q::PolicyRunner r;
  EXPECT_STATUS(r.init(t.policy(), a.span(), kNoSuchPath), StatusCode::kInvalidArgument);
  EXPECT_STATUS(r.init(q::QuantPolicy{}, a.span(), path), StatusCode::kInvalidArgument);
  EXPECT_STATUS(r.init(t.policy(), sf::Span<uint8_t>(a.data(), 16), path), StatusCode::kOutOfMemory);
  EXPECT_STATUS(r.init(t.policy(), sf::Span<uint8_t>(nullptr, a.memory.size() * 8), path), StatusCode::kOutOfMemory);
  EXPECT_STATUS(r.init(t.policy(), sf::Span<uint8_t>(a.data() + 1, a.memory.size() * 8 - 8), path),
                StatusCode::kInvalidArgument);  // not 8-byte aligned
  EXPECT_STATUS(r.run(std::vector<uint8_t>(kQTiny.frame_bytes(), 1).data()), StatusCode::kInvalidArgument);
  EXPECT_TRUE(all_equal(a.data(), a.memory.size() * 8, kSentinelByte));  // nothing written
}

void policy_runner_init_with_plan() {
  TinyQuant t;
  const q::KernelPath path = q::KernelPath::kPortable;
  RunnerArena a(q::PolicyRunner::arena_bytes(t.policy(), path));
  q::PolicyRunner r;
  q::ArenaPlan plan = q::PolicyRunner::plan_for(t.policy(), path);
  plan.scratch_bytes[0] = 0;  // smaller than conv1 needs
  EXPECT_STATUS(r.init_with_plan(t.policy(), a.span(), path, plan), StatusCode::kInvalidArgument);
  plan = q::PolicyRunner::plan_for(t.policy(), path);
  plan.ok = false;
  EXPECT_STATUS(r.init_with_plan(t.policy(), a.span(), path, plan), StatusCode::kInvalidArgument);
  EXPECT_TRUE(all_equal(a.data(), a.memory.size() * 8, kSentinelByte));
}

void policy_runner_run() {
  TinyQuant t;
  const std::vector<uint8_t> frame(kQTiny.frame_bytes(), 9);
  q::PolicyRunner never;
  EXPECT_STATUS(never.run(frame.data()), StatusCode::kInvalidArgument);  // before init
  RunnerArena a(q::PolicyRunner::arena_bytes(t.policy(), q::KernelPath::kPortable));
  q::PolicyRunner r;
  ASSERT_TRUE(r.init(t.policy(), a.span(), q::KernelPath::kPortable).is_ok());
  const float extra[1] = {0.0f};
  EXPECT_STATUS(r.run(nullptr), StatusCode::kInvalidArgument);
  EXPECT_STATUS(r.run(frame.data(), extra), StatusCode::kInvalidArgument);  // a network without extra inputs
  EXPECT_TRUE(all_equal(a.data(), a.memory.size() * 8, kSentinelByte));  // no layer ran
  ASSERT_TRUE(r.run(frame.data()).is_ok());
}

void policy_runner_q_values() {
  q::PolicyRunner never;
  float qv[3] = {kSentinel, kSentinel, kSentinel};
  never.q_values(qv);  // before init: nothing
  EXPECT_TRUE(all_equal(qv, 3, kSentinel));
  TinyQuant t;
  RunnerArena a(q::PolicyRunner::arena_bytes(t.policy(), q::KernelPath::kPortable));
  q::PolicyRunner r;
  ASSERT_TRUE(r.init(t.policy(), a.span(), q::KernelPath::kPortable).is_ok());
  r.q_values(nullptr);  // no crash
}

void policy_runner_greedy_action() {
  q::PolicyRunner never;
  EXPECT_EQ(never.greedy_action(), 0u);  // before init: 0, no read of a model that is not there
}

void range_observer_observe() {
  q::RangeObserver o;
  const float x[4] = {1, 2, 3, 4};
  o.observe(nullptr, 4);
  o.observe(x, 4, 0);  // stride 0
  EXPECT_EQ(o.count(), 0u);
  const float nan[2] = {kNaN, kNaN};
  o.observe(nan, 2);  // NaN says nothing about the range
  EXPECT_EQ(o.count(), 0u);
}

void range_observer_range() {
  q::RangeObserver o;
  const q::TensorRange empty = o.range(q::CalibrationMethod::kPercentile, 99.0);
  EXPECT_EQ(empty.lo, 0.0f);
  EXPECT_EQ(empty.hi, 0.0f);
  std::vector<float> x(1000);
  for (size_t i = 0; i < x.size(); ++i) x[i] = static_cast<float>(i);
  o.observe(x.data(), x.size());
  o.begin_histogram();
  o.observe(x.data(), x.size());
  const q::TensorRange whole = o.range(q::CalibrationMethod::kPercentile, kNaN);  // NaN: the whole range
  EXPECT_EQ(whole.lo, 0.0f);
  EXPECT_EQ(whole.hi, 999.0f);
  const q::TensorRange over = o.range(q::CalibrationMethod::kPercentile, 1e9);
  EXPECT_EQ(over.lo, 0.0f);
  EXPECT_EQ(over.hi, 999.0f);
  const q::TensorRange under = o.range(q::CalibrationMethod::kPercentile, -5.0);  // clamped to 50: the median
  EXPECT_EQ(under.lo, under.hi);
}

void quantize_channels() {
  const float w[6] = {1, -2, kNaN, 0.5f, kInf, 0}, b[2] = {0.1f, 0};
  int8_t wq[6];
  int32_t bq[2] = {77, 77};
  float scale[2] = {kSentinel, kSentinel};
  for (int8_t& v : wq) v = kSentinelI8;
  q::quantize_channels(nullptr, b, 2, 3, 0.1f, wq, bq, scale);
  q::quantize_channels(w, b, 2, 3, 0.1f, wq, bq, nullptr);
  q::quantize_channels(w, b, 2, 3, 0.1f, wq, nullptr, scale);
  EXPECT_TRUE(all_i8(wq, 6, kSentinelI8));
  EXPECT_TRUE(all_i32(bq, 2, 77));
  EXPECT_TRUE(all_equal(scale, 2, kSentinel));
  q::quantize_channels(w, b, 2, 3, 0.1f, nullptr, bq, scale);  // no crash
  // Non-finite weights quantise to 0 and leave the scale finite.
  q::quantize_channels(w, nullptr, 2, 3, 0.1f, wq, bq, scale);
  EXPECT_EQ(wq[2], 0);
  EXPECT_EQ(wq[4], 0);
  EXPECT_TRUE(std::isfinite(scale[0]) && std::isfinite(scale[1]));
}

void interleave_k4() {
  const int8_t rows[6] = {1, 2, 3, 4, 5, 6};
  int8_t out[8];
  for (int8_t& v : out) v = kSentinelI8;
  q::interleave_k4(nullptr, 2, 3, out);
  EXPECT_TRUE(all_i8(out, 8, kSentinelI8));
  q::interleave_k4(rows, 2, 3, nullptr);  // no crash
}

// --- requantisation ---

void quantize_multiplier() {
  for (double m : {0.0, -1.0, static_cast<double>(kNaN), 1e-20}) {  // output = the zero point
    const q::Multiplier r = q::quantize_multiplier(m);
    EXPECT_EQ(r.multiplier, 0) << m;
    EXPECT_EQ(r.shift, 0) << m;
  }
  EXPECT_EQ(q::quantize_multiplier(static_cast<double>(kInf)).multiplier, 0);
  const q::Multiplier big = q::quantize_multiplier(1e20);  // clamped: the output saturates anyway
  EXPECT_EQ(big.shift, 30);
  EXPECT_EQ(big.multiplier, INT32_MAX);
}

void quantize_value() {
  const q::ActQuant aq{0.1f, 0};
  EXPECT_EQ(q::quantize_value(kNaN, aq), q::kInt8Min);
  EXPECT_EQ(q::quantize_value(kInf, aq), q::kInt8Max);
  EXPECT_EQ(q::quantize_value(-kInf, aq), q::kInt8Min);
  EXPECT_EQ(q::quantize_value(1.0f, q::ActQuant{0.0f, 0}), q::kInt8Max);  // scale 0: saturates, no UB
  EXPECT_EQ(q::quantize_value(0.0f, q::ActQuant{0.0f, 0}), q::kInt8Min);  // 0 / 0
}

void choose_act_quant() {
  const q::ActQuant nan = q::choose_act_quant(kNaN, kNaN);  // nothing but NaN: the degenerate range
  EXPECT_EQ(nan.scale, 1.0f);
  const q::ActQuant inf = q::choose_act_quant(-kInf, kInf);
  EXPECT_TRUE(std::isfinite(inf.scale) && inf.scale > 0.0f);
  EXPECT_GE(inf.zero_point, q::kInt8Min);
  EXPECT_LE(inf.zero_point, q::kInt8Max);
  const q::ActQuant backwards = q::choose_act_quant(5.0f, -5.0f);  // widened to contain 0: [0, 0]
  EXPECT_EQ(backwards.scale, 1.0f);
}

const EntryPointCase kCases[] = {
    // kernels.cpp
    {"sf::quant::conv2d_s8", conv2d_s8},
    {"sf::quant::conv2d_s8_with", conv2d_s8_with},
    {"sf::quant::fully_connected_s8", fully_connected_s8},
    {"sf::quant::fully_connected_s8_with", fully_connected_s8_with},
    {"sf::quant::fully_connected_s8_s32", fully_connected_s8_s32},
    {"sf::quant::fully_connected_s8_s32_with", fully_connected_s8_s32_with},
    {"sf::quant::kernel_path_name", kernel_path_name},
    {"sf::quant::kernel_path_available", kernel_path_available},
    // model.cpp
    {"sf::quant::validate_policy", validate_policy},
    {"sf::quant::save_policy", save_policy},
    {"sf::quant::load_policy", load_policy},
    {"sf::quant::layer_name", layer_name},
    // policy_runner.cpp
    {"sf::quant::PolicyRunner::plan_for", policy_runner_plan_for},
    {"sf::quant::PolicyRunner::init", policy_runner_init},
    {"sf::quant::PolicyRunner::init_with_plan", policy_runner_init_with_plan},
    {"sf::quant::PolicyRunner::run", policy_runner_run},
    {"sf::quant::PolicyRunner::q_values", policy_runner_q_values},
    {"sf::quant::PolicyRunner::greedy_action", policy_runner_greedy_action},
    // quantize.cpp
    {"sf::quant::QuantPolicyStorage::quantize", quant_storage_quantize},
    {"sf::quant::RangeObserver::observe", range_observer_observe},
    {"sf::quant::RangeObserver::range", range_observer_range},
    {"sf::quant::quantize_channels", quantize_channels},
    {"sf::quant::interleave_k4", interleave_k4},
    // requant.cpp
    {"sf::quant::quantize_multiplier", quantize_multiplier},
    {"sf::quant::quantize_value", quantize_value},
    {"sf::quant::choose_act_quant", choose_act_quant},
};

const CannotFail kCannotFail[] = {
    {"sf::quant::best_kernel_path", "no arguments"},
    {"sf::quant::conv2d_s8_scratch_bytes", "a size query; conv2d_s8() checks the scratch it is given"},
    {"sf::quant::fully_connected_s8_scratch_bytes", "a size query; fully_connected_s8*() check the scratch"},
    {"sf::quant::QuantCnn::macs", "arithmetic over the layer dims (validate_policy() checks them)"},
    {"sf::quant::QuantCnn::weight_bytes", "arithmetic over the layer dims (validate_policy() checks them)"},
    {"sf::quant::QuantPolicy::macs", "arithmetic over the layer dims (validate_policy() checks them)"},
    {"sf::quant::QuantPolicy::weight_bytes", "arithmetic over the layer dims (validate_policy() checks them)"},
    {"sf::quant::policy_blob_bytes", "a size query; save_policy() validates the policy and checks the buffer"},
    {"sf::quant::PolicyRunner::run_backbone", "private: the layers of run()"},
    {"sf::quant::QuantPolicyStorage::arena_bytes", "a size query; quantize() refuses what would not fit"},
    {"sf::quant::RangeObserver::begin_histogram", "no arguments"},
    {"sf::quant::RangeObserver::quantile", "private helper of range()"},
};

}  // namespace

ModuleTables quant_entry_points() { return ModuleTables{"quant", kCases, {}, kCannotFail}; }

}  // namespace sf_entry_points
