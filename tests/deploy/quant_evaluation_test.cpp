// The int8 policy under the evaluation protocol: the adapter acts as the batched int8 forward
// does, agrees with the float policy's greedy choices but for close calls, and draws its
// exploration from the protocol's per-configuration generators exactly as the float policy
// does; a model that is not a quantisation of the run's network is refused, naming it.
#include <gtest/gtest.h>

#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

#include "slowfeat/core/rng.h"
#include "slowfeat/deploy/frame_recorder.h"
#include "slowfeat/deploy/quant_evaluation.h"
#include "slowfeat/deploy/quant_policy.h"
#include "slowfeat/experiment/policy.h"
#include "slowfeat/experiment/protocol.h"
#include "slowfeat/nn/cnn_shape.h"
#include "slowfeat/sim/config_sampler.h"

namespace sf {
namespace deploy {
namespace {

std::string data_dir() { return std::string(SLOWFEAT_SOURCE_DIR) + "/tests/data"; }

FloatPolicyHost golden_compact() { return load_float_policy(resolve_policy_source(data_dir() + "/cnn/compact/weights")); }

const Frames& calibration_frames() {
  static const Frames f = [] {
    RecordOptions o;
    o.frames_per_task = 128;
    o.seed = 5;
    return record_frames(o).frames;
  }();
  return f;
}

QuantPolicyHost quantised(const FloatPolicyHost& f) { return QuantPolicyHost::quantize(f, calibrate(f, calibration_frames(), {})); }

// The golden compact network with its head biases shifted so that every action's mean Q on
// the twin's frames is zero: as trained it picks one action on nearly every frame, which would
// make the comparison trivial; centred, its choice follows the frame.
FloatPolicyHost centred_compact() {
  FloatPolicyHost f = golden_compact();
  const PolicyOutputs o = float_forward(f, calibration_frames());
  float* bias = f.net.params.data() + f.net.shape.tensor_offset(9);
  for (uint32_t a = 0; a < o.actions; ++a) {
    double sum = 0.0;
    for (size_t i = 0; i < o.greedy.size(); ++i) sum += o.q[i * o.actions + a];
    bias[a] -= static_cast<float>(sum / static_cast<double>(o.greedy.size()));
  }
  f.description = "golden compact, centred head";
  return f;
}

// Acts as `a` and counts the frames on which `b` would have chosen otherwise.
class DisagreementCounter final : public experiment::BatchPolicy {
 public:
  DisagreementCounter(experiment::BatchPolicy& a, experiment::BatchPolicy& b) : a_(a), b_(b) {}
  std::string name() const override { return a_.name(); }
  uint32_t max_batch() const override { return a_.max_batch(); }
  void act(uint32_t n, const uint8_t* const* frames, const sim::Info* const* infos, Pcg32* rngs,
           uint32_t* actions) override {
    other_.resize(n);
    a_.act(n, frames, infos, rngs, actions);
    b_.act(n, frames, infos, rngs, other_.data());
    for (uint32_t i = 0; i < n; ++i) {
      differ += actions[i] != other_[i] ? 1 : 0;
      ++frames_seen;
      if (actions[i] < count.size()) ++count[actions[i]];
    }
  }
  size_t differ = 0, frames_seen = 0;
  std::vector<size_t> count = std::vector<size_t>(sim::kNumActions, 0);

 private:
  experiment::BatchPolicy &a_, &b_;
  std::vector<uint32_t> other_;
};

// The int8 policy through the batched host API (deploy::int8_forward), an independent route to
// the same greedy actions.
class Int8ForwardPolicy final : public experiment::BatchPolicy {
 public:
  explicit Int8ForwardPolicy(const quant::QuantPolicy& p) : p_(p) {}
  std::string name() const override { return "int8-forward"; }
  uint32_t max_batch() const override { return UINT32_MAX; }
  void act(uint32_t n, const uint8_t* const* frames, const sim::Info* const*, Pcg32*, uint32_t* actions) override {
    Frames f;
    f.frame_bytes = static_cast<size_t>(p_.net.shape.in_size) * p_.net.shape.in_size * p_.net.shape.in_channels;
    f.count = n;
    for (uint32_t i = 0; i < n; ++i) f.data.insert(f.data.end(), frames[i], frames[i] + f.frame_bytes);
    const PolicyOutputs o = int8_forward(p_, f);
    for (uint32_t i = 0; i < n; ++i) actions[i] = o.greedy[i];
  }

 private:
  const quant::QuantPolicy& p_;
};

void expect_same(const std::vector<experiment::ResultSummary>& a, const std::vector<experiment::ResultSummary>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (size_t r = 0; r < a.size(); ++r) {
    EXPECT_EQ(a[r].seed, b[r].seed);
    for (int g = 0; g < 3; ++g) {
      EXPECT_EQ(a[r].count[g], b[r].count[g]);
      EXPECT_EQ(a[r].path_pct[g], b[r].path_pct[g]) << "result " << r << " group " << g;
      EXPECT_EQ(a[r].success_pct[g], b[r].success_pct[g]);
      EXPECT_EQ(a[r].length[g], b[r].length[g]);
      EXPECT_EQ(a[r].stuck_pct[g], b[r].stuck_pct[g]);
    }
  }
}

// Within the protocol the adapter acts exactly as the int8 forward does, and as the float
// policy on all but the close calls; exploration is the protocol's (the same draws for every
// policy: with epsilon 1 the int8 and float results are identical).
TEST(Int8BatchPolicy, ActsAsTheInt8ForwardUnderTheProtocol) {
  const FloatPolicyHost f = centred_compact();
  const QuantPolicyHost q = quantised(f);
  Pcg32 rng(41);
  const std::vector<sim::Config> configs = sim::sample_configs(sim::Task::kPrimary, 6, rng);
  experiment::ProtocolSettings s;
  s.validation_results = 0;
  s.test_results = 2;
  s.epsilon = 0.05f;
  s.seed = 77;

  experiment::QNetworkPolicy flt(f.net.shape, f.net.params, 16);
  Int8BatchPolicy i8(q.policy());
  Int8ForwardPolicy reference(q.policy());
  DisagreementCounter check(i8, flt);
  const experiment::PolicyResults a = experiment::evaluate_policy(check, {}, configs, s);
  const experiment::PolicyResults b = experiment::evaluate_policy(reference, {}, configs, s);
  expect_same(a.test, b.test);
  std::printf("int8 vs float: %zu of %zu frames differ; int8 actions", check.differ, check.frames_seen);
  for (size_t n : check.count) std::printf(" %zu", n);
  std::printf("\n");
  ASSERT_GT(check.frames_seen, 1000u);
  // >= 90 % greedy agreement. The golden compact network learned on frames with the 3 cm goal
  // marker; on today's (5 cm, docs/twin.md) its Q-values are flatter and 3.8-9.3 % of the greedy
  // choices are close calls (configuration seeds 41-46; 6.6 % on this one; it was < 5 % before
  // the marker changed). A broken quantisation disagrees on most frames.
  EXPECT_LT(check.differ, check.frames_seen / 10);
  // The choice follows the frame (not one action throughout), so the comparison means something.
  size_t most = 0;
  for (size_t n : check.count) most = n > most ? n : most;
  EXPECT_LT(most, check.frames_seen * 9 / 10);

  s.epsilon = 1.0f;
  expect_same(experiment::evaluate_policy(i8, {}, configs, s).test, experiment::evaluate_policy(flt, {}, configs, s).test);
}

TEST(Int8BatchPolicy, RefusesAModelOfAnotherNetwork) {
  const FloatPolicyHost f = golden_compact();
  const QuantPolicyHost q = quantised(f);
  EXPECT_NO_THROW(check_quantisation_of(q.policy(), "compact.sfb", f));
  FloatPolicyHost paper;
  paper.net.shape = nn::kPaperCnn;
  paper.description = "the paper network";
  try {
    check_quantisation_of(q.policy(), "compact.sfb", paper);
    FAIL() << "a compact model passed for the paper network";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("'compact.sfb' is not a quantisation of the paper network"), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("hidden 64"), std::string::npos) << e.what();
  }
  FloatPolicyHost transfer = f;
  transfer.transfer = true;
  EXPECT_THROW(check_quantisation_of(q.policy(), "compact.sfb", transfer), std::runtime_error);
}

}  // namespace
}  // namespace deploy
}  // namespace sf
