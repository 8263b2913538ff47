// The protocol (SPEC section 6) applied to a reference policy on its own: the random or the
// scripted policy on a task's validation and test sets for a configuration seed, or on a
// given set of test configurations (`slowfeat evaluate --policy`). A run's evaluation
// evaluates the same policies beside its checkpoints (protocol.h); this is the stand-alone
// form, for a yardstick on configurations of the user's own.
//
//   OUT_DIR/run.json          manifest of stage "evaluate-reference" (policy, task, sets, protocol)
//   OUT_DIR/evaluation.json   {format slowfeat.evaluation, policy, task, config_seed, test, validation}
//   OUT_DIR/results.csv       every result
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "slowfeat/experiment/policy.h"
#include "slowfeat/experiment/protocol.h"
#include "slowfeat/host/progress.h"
#include "slowfeat/sim/config.h"
#include "slowfeat/sim/task.h"

namespace sf {
namespace experiment {

struct ReferenceRequest {
  std::string policy;  // random | scripted
  sim::Task task = sim::Task::kPrimary;
  uint64_t config_seed = 0;
  uint32_t validation_configs = 100, test_configs = 100;
  // Non-empty: test results on these configurations only (no validation set), and the file
  // they came from for the record.
  std::vector<sim::Config> given_test;
  std::string given_from;
  ProtocolSettings protocol;
};

struct ReferenceEvaluation {
  PolicyResults results;
  size_t test_configs = 0;
  nlohmann::json test, validation;  // summary_json of each set ({} for no validation)
  std::string sets_from;            // "config seed S" or the given file
};

// The reference policy named `name`; throws std::invalid_argument for another name.
std::unique_ptr<BatchPolicy> make_reference_policy(const std::string& name);

// Evaluates the request's policy by the protocol; `progress` may be null.
ReferenceEvaluation evaluate_reference(const ReferenceRequest& request, host::ProgressLine* progress);

// Writes OUT_DIR as above through a run directory (refusing someone else's directory).
void write_reference_evaluation(const ReferenceRequest& request, const ReferenceEvaluation& evaluation,
                                const std::string& out_dir);

}  // namespace experiment
}  // namespace sf
