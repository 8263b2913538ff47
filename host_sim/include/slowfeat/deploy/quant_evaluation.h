// The int8 policy under the evaluation protocol of SPEC section 6: a BatchPolicy over the
// controller's int8 runner (greedy on int8 Q-values; exploration stays the evaluator's, so
// the int8 policy draws epsilon from the very generators the float policy was given), and
// the evaluation of an exported model on a run's own test set, seeds and epsilon, paired
// with the run's float results for the same checkpoint.
// Host code: errors are std::runtime_error naming the file or value at fault.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "slowfeat/deploy/quant_policy.h"
#include "slowfeat/experiment/policy.h"
#include "slowfeat/experiment/protocol.h"
#include "slowfeat/quant/policy_runner.h"

namespace sf {
namespace deploy {

// Greedy actions of the int8 policy, one frame at a time through the batch-1 runner (the
// controller's code path). `p` must outlive the adapter. Networks with external features
// are refused: the protocol has none to give them (transfer policies compute theirs).
class Int8BatchPolicy final : public experiment::BatchPolicy {
 public:
  explicit Int8BatchPolicy(const quant::QuantPolicy& p, quant::KernelPath path = quant::best_kernel_path());
  std::string name() const override { return "int8"; }
  uint32_t max_batch() const override { return UINT32_MAX; }
  void act(uint32_t n, const uint8_t* const* frames, const sim::Info* const* infos, Pcg32* rngs,
           uint32_t* actions) override;

 private:
  std::vector<uint64_t> arena_;  // 8-byte aligned, as the runner requires
  quant::PolicyRunner runner_;
};

// Throws unless `q` (read from `model_path`) has the float policy's network: the same shape,
// transfer or not, and the same frozen source shape.
void check_quantisation_of(const quant::QuantPolicy& q, const std::string& model_path, const FloatPolicyHost& f);

// int8 and float test results of one checkpoint of a run.
struct Int8RunEvaluation {
  std::string run_dir, model, checkpoint;      // checkpoint: "checkpoints/episode-NNNNNN.sfb"
  uint32_t episode = 0;
  experiment::ProtocolSettings settings;       // the run's own (evaluation.json "protocol")
  experiment::PolicyResults int8;              // test results only
  nlohmann::json float_test;                   // the run's summary_json of the same checkpoint
};

// Evaluates `model_path` on RUN_DIR's test set with the settings of RUN_DIR/evaluation.json
// (`slowfeat evaluate` must have run), against `checkpoint` ("episode-NNNNNN"; "" = the best
// by validation). Writes nothing.
Int8RunEvaluation evaluate_int8_on_run(const std::string& run_dir, const std::string& model_path,
                                       const std::string& checkpoint, host::ProgressLine* progress = nullptr);

// {"run", "model", "checkpoint", "protocol", "float": {test}, "int8": {test}, "difference": ...}
nlohmann::json to_json(const Int8RunEvaluation& e);

}  // namespace deploy
}  // namespace sf
