// The int8 policy on the host: where a run's float policy lives, its calibration on recorded
// frames, post-training quantisation (firmware_core/quant), model files, and batched int8 and
// float forwards for evaluation and for checking the controller bit for bit.
// Host code: errors are std::runtime_error naming the file, flag or value at fault.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "slowfeat/features/projection.h"
#include "slowfeat/host/net_io.h"
#include "slowfeat/quant/kernels.h"
#include "slowfeat/quant/model.h"
#include "slowfeat/quant/quantize.h"

namespace sf {
namespace deploy {

// Where the float policy of a weights path or a run directory lives.
struct PolicySource {
  std::string weights;       // cnn-model blob, dqn-learner checkpoint or .npy directory of the policy network
  bool transfer = false;
  std::string mode;          // transfer mode from run.json ("full", "pca", "sfa", "incsfa")
  std::string source_model;  // transfer: the frozen source network
  std::string projection;    // transfer: projection blob ("" with mode "full": identity)
  std::string how;           // how `weights` was found, for messages
};

// What to quantise:
//  - a file, or a directory holding 0.weight.npy: the weights themselves;
//  - a run directory of slowfeat train (read through experiment::RunDir): its evaluation.json
//    "best_checkpoint", else its newest checkpoint; the manifest's "transfer_inputs" (mode,
//    source_model, projection; paths relative to RUN_DIR unless absolute, as the trainer
//    writes them) make it a transfer policy.
PolicySource resolve_policy_source(const std::string& run_dir_or_weights);

// A float policy in memory.
struct FloatPolicyHost {
  host::CnnModel net;
  bool transfer = false;
  host::CnnModel source;
  std::vector<uint8_t> projection_memory;
  features::Projection projection;  // views into projection_memory
  std::string description;

  quant::FloatPolicy view() const;
};
FloatPolicyHost load_float_policy(const PolicySource& s);

// Frames: n x H x W x C uint8 (HWC), as `slowfeat rollout` and `slowfeat quant record` write.
struct Frames {
  std::vector<uint8_t> data;
  size_t count = 0;
  size_t frame_bytes = 0;
  const uint8_t* frame(size_t i) const { return data.data() + i * frame_bytes; }
};
Frames read_frames(const std::string& npy_path, const nn::CnnShape& expect);

struct CalibrationOptions {
  quant::CalibrationMethod method = quant::CalibrationMethod::kMinMax;
  double percentile = 99.99;
};
// Activation ranges of the float policy on `frames` (one pass for min/max, two for percentiles).
quant::PolicyRanges calibrate(const FloatPolicyHost& f, const Frames& frames, const CalibrationOptions& o);

// A quantised policy: owned arrays (from quantisation) or a loaded blob, and its view.
class QuantPolicyHost {
 public:
  static QuantPolicyHost quantize(const FloatPolicyHost& f, const quant::PolicyRanges& r);
  static QuantPolicyHost read(const std::string& blob_path);
  const quant::QuantPolicy& policy() const { return policy_; }
  std::vector<uint8_t> blob() const;
  void write(const std::string& blob_path) const;

 private:
  std::shared_ptr<std::vector<uint8_t>> memory_;  // arena of a quantisation, or the blob bytes
  quant::QuantPolicy policy_{};
};

// Results of a batched forward, one row per frame.
struct PolicyOutputs {
  uint32_t actions = 0, hidden = 0, features = 0;
  std::vector<float> q;            // [n][actions]
  std::vector<uint32_t> greedy;    // [n]
  std::vector<int32_t> q_acc;      // int8 only: exact head accumulators [n][actions]
  std::vector<int8_t> hidden8;     // int8 only: backbone hidden layer [n][hidden]
  std::vector<int8_t> features8;   // int8 only: transfer / extra features [n][features]
};

// The evaluator's API: Q-values of n frames through the int8 policy. `extra` (n x k floats)
// feeds a network with external features (and must be null otherwise); transfer policies
// compute their features themselves. Batch-1 kernels in a loop (the controller's code).
PolicyOutputs int8_forward(const quant::QuantPolicy& p, const Frames& frames, const float* extra = nullptr,
                           quant::KernelPath path = quant::best_kernel_path());
// The same frames through the float policy (transfer included).
PolicyOutputs float_forward(const FloatPolicyHost& f, const Frames& frames, const float* extra = nullptr);

// int8 vs float on the same frames.
struct Agreement {
  size_t frames = 0;
  size_t same_action = 0;
  double max_abs_q_error = 0.0, mean_abs_q_error = 0.0;
  double q_range = 0.0;  // max |Q| of the float policy, to put the error in proportion
  double agreement() const { return frames ? static_cast<double>(same_action) / frames : 0.0; }
};
Agreement compare(const PolicyOutputs& int8, const PolicyOutputs& flt);

// How hard an agreement test is: a policy that always picks one action agrees trivially.
// The share of the float policy's most common greedy action, and the frames whose float
// top-2 margin is below twice the largest int8 Q error (where rounding could flip the choice).
struct AgreementDifficulty {
  uint32_t common_action = 0;
  double common_share = 0.0;
  size_t close_calls = 0;
};
AgreementDifficulty agreement_difficulty(const PolicyOutputs& flt, double max_abs_q_error);

// The int8 policy against its float original on the same frames (`slowfeat quant compare`):
// over all frames, and per task when the frames' task ids are given (0 primary, 1 secondary;
// a task without frames has frames == 0).
struct Int8FloatComparison {
  Agreement all;
  AgreementDifficulty difficulty;
  Agreement per_task[2];
};
// Throws naming `model_path` unless `q` is a quantisation of `flt`, and naming `tasks_file`
// unless `tasks` (when not null) has one id per frame.
Int8FloatComparison compare_int8_with_float(const FloatPolicyHost& flt, const QuantPolicyHost& q,
                                            const std::string& model_path, const Frames& frames,
                                            const std::vector<int32_t>* tasks, const std::string& tasks_file);
// {"all": {frames, greedy_action_agreement, max_abs_q_error, mean_abs_q_error, max_abs_q},
//  "float_most_common_action", "close_calls", "primary"/"secondary" when measured}
nlohmann::json to_json(const Int8FloatComparison& c);

// The raw per-frame record the controller writes (q_acc int32[actions], hidden int8[hidden],
// features int8[features], little-endian), for bit-exact comparisons with the board.
std::vector<uint8_t> raw_outputs(const PolicyOutputs& o);

}  // namespace deploy
}  // namespace sf
