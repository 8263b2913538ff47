// The int8 policy end to end on the host: the arena plan (fits the budgets; no two live tensors
// overlap except a convolution over its own input inside the row-safe window), the runner in the
// planned arena against a plan without overlap, every host kernel path bit-identical, int8 vs
// float on frames of the twin (plain and transfer), quantisation corner cases, the model blob,
// the run-directory resolution, and no heap in run().
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "alloc_counter.h"
#include "slowfeat/core/rng.h"
#include "slowfeat/deploy/frame_recorder.h"
#include "slowfeat/deploy/quant_policy.h"
#include "slowfeat/host/files.h"
#include "slowfeat/nn/cnn.h"
#include "slowfeat/quant/arena_plan.h"
#include "slowfeat/quant/policy_runner.h"

namespace sf {
namespace quant {
namespace {

using nn::kCompactCnn;
using nn::kPaperCnn;

// The controller budgets of the issue: paper <= 32 KiB, compact <= 16 KiB (batch 1, DSP path).
static_assert(inference_arena_bytes(kPaperCnn, KernelPath::kArmDsp) <= 32u * 1024u, "paper arena budget");
static_assert(inference_arena_bytes(kCompactCnn, KernelPath::kArmDsp) <= 16u * 1024u, "compact arena budget");
// Transfer runs two networks on one frame, which must outlive the source CNN (no in-place
// first convolution): 24 KiB, as firmware_core/budgets_compact_transfer.txt.
static_assert(transfer_arena_bytes(nn::with_extra(kCompactCnn, 8), kCompactCnn, KernelPath::kArmDsp) <= 24u * 1024u,
              "compact transfer arena budget");

std::string data_dir() { return std::string(SLOWFEAT_SOURCE_DIR) + "/tests/data"; }

// Independent check of a plan: tensors alive at the same step are disjoint, except a
// convolution's output over its input, which must respect the row rule directly.
struct Span2 {
  size_t lo, hi;
};
bool overlap(Span2 a, Span2 b) { return a.lo < b.hi && b.lo < a.hi; }

void check_plan(const nn::CnnShape& net, bool transfer, const nn::CnnShape& src, KernelPath path) {
  const ArenaPlan p = plan_policy(net, transfer, src, path);
  ASSERT_TRUE(p.ok);
  const int s0 = tensor_index(PlanTensor::kScratchFirst);
  // Lifetimes (first, last step) as the runner uses the tensors.
  const int net0 = transfer ? 5 : 0, end = p.steps;
  struct Life {
    int t, first, last;
  };
  std::vector<Life> lives = {{tensor_index(PlanTensor::kFrame), -1, net0},
                             {tensor_index(PlanTensor::kAct1), net0, net0 + 1},
                             {tensor_index(PlanTensor::kAct2), net0 + 1, net0 + 2},
                             {tensor_index(PlanTensor::kAct3), net0 + 2, net0 + 3},
                             {tensor_index(PlanTensor::kConcat), transfer ? 4 : net0 + 3, end},
                             {tensor_index(PlanTensor::kQAcc), net0 + 4, end}};
  if (transfer) {
    lives.push_back({tensor_index(PlanTensor::kSrcAct1), 0, 1});
    lives.push_back({tensor_index(PlanTensor::kSrcAct2), 1, 2});
    lives.push_back({tensor_index(PlanTensor::kSrcAct3), 2, 3});
    lives.push_back({tensor_index(PlanTensor::kSrcHidden), 3, end});
  }
  for (int s = 0; s < p.steps; ++s) lives.push_back({s0 + s, s, s});
  for (size_t i = 0; i < lives.size(); ++i) {
    EXPECT_LE(p.offset[lives[i].t] + p.size[lives[i].t], p.total_bytes);
    EXPECT_EQ(p.offset[lives[i].t] % 8, 0u);
  }
  for (size_t i = 0; i < lives.size(); ++i)
    for (size_t j = i + 1; j < lives.size(); ++j) {
      const Life& a = lives[i];
      const Life& b = lives[j];
      if (!(a.first <= b.last && b.first <= a.last)) continue;
      const Span2 ra{p.offset[a.t], p.offset[a.t] + p.size[a.t]}, rb{p.offset[b.t], p.offset[b.t] + p.size[b.t]};
      if (p.size[a.t] == 0 || p.size[b.t] == 0 || !overlap(ra, rb)) continue;
      // Allowed only as a convolution writing over its own dying input, inside the row-safe window.
      int layer = -1;
      const bool src_side = transfer && a.t >= tensor_index(PlanTensor::kSrcAct1) && a.t < tensor_index(PlanTensor::kSrcHidden);
      if (a.t == tensor_index(PlanTensor::kFrame) && b.t == tensor_index(PlanTensor::kAct1) && b.first == a.last) layer = 0;
      if (a.t + 1 == b.t && b.t <= tensor_index(PlanTensor::kAct3) && a.t >= tensor_index(PlanTensor::kAct1)) layer = b.t - tensor_index(PlanTensor::kAct1);
      if (src_side && a.t + 1 == b.t && b.t <= tensor_index(PlanTensor::kSrcAct3)) layer = b.t - tensor_index(PlanTensor::kSrcAct1);
      ASSERT_GE(layer, 0) << "tensors " << a.t << " [" << ra.lo << "," << ra.hi << ") and " << b.t << " [" << rb.lo << "," << rb.hi << ") overlap while both live";
      const nn::CnnShape& shp = src_side ? src : net;
      ConvS8Dims d{shp.size_before(layer), shp.size_before(layer), shp.conv_in(layer), shp.conv_out(layer), 3, 2, 1};
      const OverlapWindow w = conv_overlap_window(d);
      const long delta = static_cast<long>(p.offset[b.t]) - static_cast<long>(p.offset[a.t]);
      ASSERT_TRUE(delta <= w.asc || delta >= w.desc) << "conv " << layer << " overlap at " << delta;
      ASSERT_EQ(p.order[b.t], delta >= w.desc ? RowOrder::kDescending : RowOrder::kAscending);
    }
}

TEST(ArenaPlan, SafeAndWithinBudgetsForEveryConfiguration) {
  for (KernelPath path : kKernelPaths) {
    check_plan(kPaperCnn, false, kPaperCnn, path);
    check_plan(kCompactCnn, false, kCompactCnn, path);
    check_plan(nn::with_extra(kCompactCnn, 8), true, kCompactCnn, path);
    check_plan(nn::with_extra(kPaperCnn, 100), true, kPaperCnn, path);
  }
  // What the overlap buys: the plain liveness plan (no convolution over its input) is larger.
  EXPECT_LT(inference_arena_bytes(kCompactCnn, KernelPath::kArmDsp),
            plan_policy(kCompactCnn, false, kCompactCnn, KernelPath::kArmDsp, false).total_bytes);
  std::printf("arena (arm-dsp): paper %zu B, compact %zu B, compact transfer k=8 %zu B; without overlap: %zu, %zu\n",
              inference_arena_bytes(kPaperCnn, KernelPath::kArmDsp), inference_arena_bytes(kCompactCnn, KernelPath::kArmDsp),
              transfer_arena_bytes(nn::with_extra(kCompactCnn, 8), kCompactCnn, KernelPath::kArmDsp),
              plan_policy(kPaperCnn, false, kPaperCnn, KernelPath::kArmDsp, false).total_bytes,
              plan_policy(kCompactCnn, false, kCompactCnn, KernelPath::kArmDsp, false).total_bytes);
}

// Frames of the twin, recorded once for all tests (both tasks).
const deploy::RecordedFrames& twin_frames() {
  static const deploy::RecordedFrames f = [] {
    deploy::RecordOptions o;
    o.frames_per_task = 600;
    o.seed = 3;
    return deploy::record_frames(o);
  }();
  return f;
}

deploy::FloatPolicyHost golden_compact() {
  return deploy::load_float_policy(deploy::resolve_policy_source(data_dir() + "/cnn/compact/weights"));
}

deploy::FloatPolicyHost init_policy(const nn::CnnShape& s, uint64_t seed) {
  deploy::FloatPolicyHost f;
  f.net.shape = s;
  f.net.params.assign(s.param_floats(), 0.0f);
  Pcg32 rng(seed);
  nn::cnn_init_params(s, f.net.params.data(), rng);
  f.description = "init";
  return f;
}

TEST(PolicyRunner, AllHostPathsAndPlansAgreeBitForBit) {
  const deploy::FloatPolicyHost f = golden_compact();
  const deploy::Frames& frames = twin_frames().frames;
  const deploy::QuantPolicyHost q = deploy::QuantPolicyHost::quantize(f, deploy::calibrate(f, frames, {}));
  deploy::Frames few;
  few.frame_bytes = frames.frame_bytes;
  few.count = 40;
  few.data.assign(frames.data.begin(), frames.data.begin() + 40 * frames.frame_bytes);
  const deploy::PolicyOutputs ref = deploy::int8_forward(q.policy(), few, nullptr, KernelPath::kPortable);
  for (KernelPath path : {KernelPath::kAvx512Vnni, KernelPath::kAvx2}) {
    if (!kernel_path_available(path)) continue;
    const deploy::PolicyOutputs v = deploy::int8_forward(q.policy(), few, nullptr, path);
    EXPECT_EQ(v.q_acc, ref.q_acc) << kernel_path_name(path);
    EXPECT_EQ(v.hidden8, ref.hidden8) << kernel_path_name(path);
  }
  // The same model in an arena laid out without any convolution over its input.
  const ArenaPlan plain = plan_policy(kCompactCnn, false, kCompactCnn, KernelPath::kPortable, false);
  const ArenaPlan tight = PolicyRunner::plan_for(q.policy(), KernelPath::kPortable);
  EXPECT_LT(tight.total_bytes, plain.total_bytes);
  PolicyRunner r;
  std::vector<uint64_t> mem(plain.total_bytes / 8 + 1);
  ASSERT_TRUE(r.init_with_plan(q.policy(), Span<uint8_t>(reinterpret_cast<uint8_t*>(mem.data()), mem.size() * 8),
                               KernelPath::kPortable, plain)
                  .is_ok());
  for (size_t i = 0; i < few.count; ++i) {
    ASSERT_TRUE(r.run(few.frame(i)).is_ok());
    ASSERT_EQ(0, std::memcmp(r.q_acc(), ref.q_acc.data() + i * 9, 9 * sizeof(int32_t))) << "frame " << i;
    ASSERT_EQ(0, std::memcmp(r.backbone_hidden(), ref.hidden8.data() + i * 64, 64)) << "frame " << i;
  }
}

TEST(PolicyRunner, RunMakesNoHeapAllocation) {
  const deploy::FloatPolicyHost f = golden_compact();
  const deploy::QuantPolicyHost q = deploy::QuantPolicyHost::quantize(f, deploy::calibrate(f, twin_frames().frames, {}));
  PolicyRunner r;
  std::vector<uint64_t> mem(PolicyRunner::arena_bytes(q.policy(), best_kernel_path()) / 8 + 1);
  ASSERT_TRUE(r.init(q.policy(), Span<uint8_t>(reinterpret_cast<uint8_t*>(mem.data()), mem.size() * 8)).is_ok());
  test::AllocationScope scope;
  for (size_t i = 0; i < 8; ++i) ASSERT_TRUE(r.run(twin_frames().frames.frame(i)).is_ok());
  float q9[9];
  r.q_values(q9);
  (void)r.greedy_action();
  EXPECT_EQ(scope.allocations(), 0u);
}

TEST(PolicyRunner, RejectsBadArguments) {
  const deploy::FloatPolicyHost f = golden_compact();
  const deploy::QuantPolicyHost q = deploy::QuantPolicyHost::quantize(f, deploy::calibrate(f, twin_frames().frames, {}));
  PolicyRunner r;
  EXPECT_EQ(r.run(twin_frames().frames.frame(0)).code(), StatusCode::kInvalidArgument);  // before init
  std::vector<uint64_t> mem(PolicyRunner::arena_bytes(q.policy(), KernelPath::kPortable) / 8 + 1);
  uint8_t* base = reinterpret_cast<uint8_t*>(mem.data());
  EXPECT_EQ(r.init(q.policy(), Span<uint8_t>(base, 16), KernelPath::kPortable).code(), StatusCode::kOutOfMemory);
  EXPECT_EQ(r.init(q.policy(), Span<uint8_t>(base + 1, mem.size() * 8 - 1), KernelPath::kPortable).code(),
            StatusCode::kInvalidArgument);
  ASSERT_TRUE(r.init(q.policy(), Span<uint8_t>(base, mem.size() * 8), KernelPath::kPortable).is_ok());
  EXPECT_EQ(r.run(nullptr).code(), StatusCode::kInvalidArgument);
  const float extra[1] = {0.0f};
  EXPECT_EQ(r.run(twin_frames().frames.frame(0), extra).code(), StatusCode::kInvalidArgument);
  QuantPolicy broken = q.policy();
  broken.net.fc1.params.act_min = 200;
  EXPECT_EQ(r.init(broken, Span<uint8_t>(base, mem.size() * 8)).code(), StatusCode::kInvalidArgument);
  broken = q.policy();
  broken.net.conv[1].conv.in_c = 7;
  EXPECT_FALSE(r.init(broken, Span<uint8_t>(base, mem.size() * 8)).is_ok());
}

void expect_close_to_float(const deploy::FloatPolicyHost& f, const deploy::Frames& frames, double min_agreement,
                           const char* what) {
  const deploy::QuantPolicyHost q = deploy::QuantPolicyHost::quantize(f, deploy::calibrate(f, frames, {}));
  const deploy::Agreement a = deploy::compare(deploy::int8_forward(q.policy(), frames), deploy::float_forward(f, frames));
  std::printf("%s: %zu frames, greedy agreement %.4f, max |dQ| %.3g (mean %.3g) of max |Q| %.3g\n", what, a.frames,
              a.agreement(), a.max_abs_q_error, a.mean_abs_q_error, a.q_range);
  EXPECT_GE(a.agreement(), min_agreement) << what;
  EXPECT_LT(a.max_abs_q_error, 0.1 * a.q_range + 1e-3) << what;
}

TEST(Int8VsFloat, CompactGoldenAndPaperOnTwinFrames) {
  expect_close_to_float(golden_compact(), twin_frames().frames, 0.9, "compact (golden weights)");
  expect_close_to_float(init_policy(kPaperCnn, 5), twin_frames().frames, 0.9, "paper (init seed 5)");
}

TEST(Int8VsFloat, TransferPathWithSfaProjection) {
  // Source: the golden compact net; projection: PCA-like random orthogonal-ish rows with a mean;
  // target: a fresh compact net with k = 8 extra inputs.
  deploy::FloatPolicyHost f = init_policy(nn::with_extra(kCompactCnn, 8), 9);
  f.transfer = true;
  f.source = golden_compact().net;
  f.projection_memory.resize(features::Projection::arena_bytes(64, 8));
  Arena a(f.projection_memory.data(), f.projection_memory.size());
  f.projection = features::Projection::allocate(a, 64, 8).value();
  Pcg32 rng(4);
  for (float& v : f.projection.mean) v = 0.02f * rng.uniform();
  for (float& v : f.projection.matrix) v = rng.normal() * 3.0f;  // whitening-sized weights
  for (double& v : f.projection.values) v = 1.0;
  const deploy::Frames& frames = twin_frames().frames;
  const deploy::QuantPolicyHost q = deploy::QuantPolicyHost::quantize(f, deploy::calibrate(f, frames, {}));
  ASSERT_TRUE(q.policy().transfer);
  const deploy::PolicyOutputs i8 = deploy::int8_forward(q.policy(), frames);
  const deploy::PolicyOutputs fl = deploy::float_forward(f, frames);
  const deploy::Agreement g = deploy::compare(i8, fl);
  std::printf("transfer compact k=8: greedy agreement %.4f, max |dQ| %.3g of %.3g\n", g.agreement(), g.max_abs_q_error,
              g.q_range);
  EXPECT_GE(g.agreement(), 0.9);
  // The int8 features against the float projection of the float hidden layer.
  const ActQuant& cq = q.policy().concat();
  std::vector<float> y(8);
  double max_err = 0, max_abs = 0;
  nn::CnnWorkspace ws;
  std::vector<uint8_t> mem(nn::CnnWorkspace::arena_bytes(kCompactCnn, 1, false) + 64);
  Arena wa(mem.data(), mem.size());
  ASSERT_TRUE(ws.init(kCompactCnn, 1, false, wa).is_ok());
  for (size_t i = 0; i < 200; ++i) {
    const uint8_t* fr = frames.frame(i);
    nn::cnn_load_frames(kCompactCnn, &fr, 1, ws.x0);
    nn::cnn_forward(kCompactCnn, f.source.params.data(), 1, nullptr, ws);
    f.projection.apply(ws.z, y.data());
    for (int j = 0; j < 8; ++j) {
      max_err = std::fmax(max_err, std::fabs(dequantize_value(i8.features8[i * 8 + j], cq) - y[j]));
      max_abs = std::fmax(max_abs, std::fabs(y[j]));
    }
  }
  std::printf("transfer features: max |f_int8 - f_float| %.3g of max |f| %.3g (concat scale %.3g)\n", max_err, max_abs,
              cq.scale);
  EXPECT_LT(max_err, 0.05 * max_abs + 2 * cq.scale);
}

// A one-conv-channel network whose channel 1 of conv1 is all zeros with a bias, and inputs
// that saturate: checks quantisation corner cases through the real quantiser and runner.
TEST(Quantize, CornerCases) {
  deploy::FloatPolicyHost f = init_policy(kCompactCnn, 21);
  const nn::CnnShape& s = f.net.shape;
  float* w1 = f.net.params.data() + s.tensor_offset(0);
  for (uint32_t k = 0; k < 27; ++k) w1[1 * 27 + k] = 0.0f;  // all-zero channel
  f.net.params[s.tensor_offset(1) + 1] = 0.25f;              // with a bias
  float* w2 = f.net.params.data() + s.tensor_offset(2);
  for (uint32_t k = 0; k < 72; ++k) w2[3 * 72 + k] *= 1e-7f;  // a channel with tiny weights, no bias
  f.net.params[s.tensor_offset(3) + 3] = 0.0f;
  for (uint32_t k = 0; k < 72; ++k) w2[4 * 72 + k] *= 1e-7f;  // tiny weights and a large bias
  f.net.params[s.tensor_offset(3) + 4] = 0.5f;
  float* fc = f.net.params.data() + s.tensor_offset(6);
  for (uint32_t k = 0; k < s.flat(); ++k) fc[5 * s.flat() + k] *= 300.0f;  // a huge one
  deploy::Frames frames;
  frames.frame_bytes = s.frame_bytes();
  frames.count = 4;
  frames.data.resize(4 * frames.frame_bytes);
  std::fill(frames.data.begin(), frames.data.begin() + frames.frame_bytes, 255);  // saturating white
  std::fill(frames.data.begin() + frames.frame_bytes, frames.data.begin() + 2 * frames.frame_bytes, 0);  // black
  Pcg32 rng(2);
  for (size_t i = 2 * frames.frame_bytes; i < frames.data.size(); ++i) frames.data[i] = static_cast<uint8_t>(rng.next_u32());
  const deploy::QuantPolicyHost q = deploy::QuantPolicyHost::quantize(f, deploy::calibrate(f, frames, {}));
  const QuantLayer& c1 = q.policy().net.conv[0];
  // The zero channel: weights all 0, its bias represented (scale chosen for it), output exact.
  const float s_b = c1.input.scale * c1.weight_scale[1];
  EXPECT_NEAR(c1.bias[1] * s_b, 0.25f, 1e-6f);
  EXPECT_GT(c1.weight_scale[1], 0.0f);
  const QuantLayer& c2 = q.policy().net.conv[1];
  EXPECT_GT(c2.weight_scale[3], 0.0f);
  EXPECT_LT(c2.weight_scale[3], 1e-7f);  // the tiny scale is kept (its output rounds to the zero point)
  // The large bias over tiny weights: the scale is coarsened so that the bias is represented.
  const double b4 = static_cast<double>(c2.bias[4]) * c2.input.scale * c2.weight_scale[4];
  EXPECT_LE(std::abs(c2.bias[4]), kMaxBiasMagnitude);
  EXPECT_NEAR(b4, 0.5, 1e-3);
  for (uint32_t o = 0; o < c2.conv.out_c; ++o) {
    EXPECT_GE(c2.shift[o], -31);
    EXPECT_LE(c2.shift[o], 30);
  }
  // Zero points: after ReLU at the bottom end; an all-negative range puts it at the top.
  EXPECT_EQ(c1.output.zero_point, -128);
  EXPECT_EQ(choose_act_quant(-3.0f, -1.0f).zero_point, 127);
  const deploy::Agreement a = deploy::compare(deploy::int8_forward(q.policy(), frames), deploy::float_forward(f, frames));
  EXPECT_LT(a.max_abs_q_error, 0.1 * a.q_range + 1e-3);
  // The white frame: input q = 127 everywhere, the black one -128 (pixel 0 = real 0 = zp).
  EXPECT_EQ(quantize_value(1.0f, kFrameQuant), 127);
  EXPECT_EQ(quantize_value(0.0f, kFrameQuant), -128);
}

TEST(Quantize, PercentileClipsOutliers) {
  RangeObserver o;
  std::vector<float> v(100000);
  for (size_t i = 0; i < v.size(); ++i) v[i] = static_cast<float>(i % 1000) / 1000.0f;
  v[7] = 50.0f;  // one outlier
  o.observe(v.data(), v.size());
  EXPECT_FLOAT_EQ(o.range(CalibrationMethod::kMinMax, 0).hi, 50.0f);
  o.begin_histogram();
  o.observe(v.data(), v.size());
  const TensorRange r = o.range(CalibrationMethod::kPercentile, 99.9);
  EXPECT_LT(r.hi, 1.1f);
  EXPECT_GT(r.hi, 0.9f);
  EXPECT_GE(r.lo, 0.0f);
}

TEST(QuantBlob, RoundTripAndRejectsDamage) {
  const deploy::FloatPolicyHost f = golden_compact();
  const deploy::QuantPolicyHost q = deploy::QuantPolicyHost::quantize(f, deploy::calibrate(f, twin_frames().frames, {}));
  const std::string path = ::testing::TempDir() + "/quant_blob_test.sfb";
  q.write(path);
  const deploy::QuantPolicyHost back = deploy::QuantPolicyHost::read(path);
  deploy::Frames few;
  few.frame_bytes = twin_frames().frames.frame_bytes;
  few.count = 10;
  few.data.assign(twin_frames().frames.data.begin(), twin_frames().frames.data.begin() + 10 * few.frame_bytes);
  EXPECT_EQ(deploy::int8_forward(back.policy(), few).q_acc, deploy::int8_forward(q.policy(), few).q_acc);
  std::vector<uint8_t> bytes = q.blob();
  bytes[bytes.size() / 2] ^= 1;
  EXPECT_EQ(load_policy(Span<const uint8_t>(bytes.data(), bytes.size())).status().code(), StatusCode::kCorrupt);
  bytes = q.blob();
  EXPECT_EQ(load_policy(Span<const uint8_t>(bytes.data(), bytes.size() - 9)).status().code(), StatusCode::kTruncated);
  const std::vector<uint8_t> model = host::read_file(data_dir() + "/cnn/compact/weights/0.bias.npy");
  EXPECT_FALSE(load_policy(Span<const uint8_t>(model.data(), model.size())).is_ok());
}

void write_text(const std::string& path, const std::string& text) {
  std::ofstream o(path);
  o << text;
}

// The layout slowfeat train writes (experiment/run_dir.h): a manifest, checkpoints, the best
// one named by evaluation.json, and transfer_inputs naming the frozen parts.
TEST(ResolvePolicySource, RunDirectoryLayout) {
  const std::string run = ::testing::TempDir() + "/resolve_run";
  std::filesystem::remove_all(run);  // a previous run's files would change the first answers
  host::make_directories(run + "/checkpoints");
  const std::string manifest = "{\"format\": \"slowfeat.run\", \"version\": 1, \"stage\": \"train\", \"config\": {}";
  write_text(run + "/checkpoints/episode-000250.sfb", "x");
  write_text(run + "/checkpoints/episode-001000.sfb", "x");
  write_text(run + "/checkpoints/episode-000500.sfb", "x");
  EXPECT_THROW(deploy::resolve_policy_source(run), std::runtime_error);  // no run.json: not a run
  write_text(run + "/run.json", manifest + "}");
  EXPECT_EQ(deploy::resolve_policy_source(run).weights, run + "/checkpoints/episode-001000.sfb");
  write_text(run + "/evaluation.json", "{\"best_checkpoint\": \"checkpoints/episode-000500.sfb\"}");
  deploy::PolicySource s = deploy::resolve_policy_source(run);
  EXPECT_EQ(s.weights, run + "/checkpoints/episode-000500.sfb");
  EXPECT_FALSE(s.transfer);
  write_text(run + "/run.json", manifest + ", \"transfer_inputs\": {\"mode\": \"sfa\", \"source_model\": "
                                           "\"/abs/source.sfb\", \"projection\": \"p/proj.sfb\"}}");
  s = deploy::resolve_policy_source(run);
  EXPECT_TRUE(s.transfer);
  EXPECT_EQ(s.source_model, "/abs/source.sfb");
  EXPECT_EQ(s.projection, run + "/p/proj.sfb");
  write_text(run + "/run.json", manifest + ", \"transfer_inputs\": {\"mode\": \"none\"}}");
  EXPECT_FALSE(deploy::resolve_policy_source(run).transfer);
  write_text(run + "/run.json", manifest + ", \"transfer_inputs\": {\"mode\": \"sfa\", \"source_model\": \"s.sfb\"}}");
  EXPECT_THROW(deploy::resolve_policy_source(run), std::runtime_error);
  EXPECT_THROW(deploy::resolve_policy_source(run + "/missing"), std::runtime_error);
  const std::string empty = ::testing::TempDir() + "/resolve_empty";
  host::make_directories(empty);
  EXPECT_THROW(deploy::resolve_policy_source(empty), std::runtime_error);
}

}  // namespace
}  // namespace quant
}  // namespace sf
