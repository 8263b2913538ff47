// The evaluation protocol of SPEC section 6 (the paper's): for every model checkpoint of a
// run, `validation_results` results on the validation set and `test_results` on the disjoint
// test set; the checkpoint with the best mean validation result (% path covered) is the
// run's model, and its test results are the run's result. The same result seeds serve every
// checkpoint, run and policy (paired comparisons), and the two reference policies (random,
// scripted) are evaluated on the same sets with the same seeds.
//
// Results are cached per checkpoint under RUN_DIR/evaluation/, keyed by the checkpoint's
// bytes, the protocol settings and the build's float kernels (nn/precision.h), so evaluating a
// run again after more checkpoints exist only evaluates the new ones, and a run evaluated on a
// machine with other float kernels is evaluated anew.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "slowfeat/experiment/evaluator.h"
#include "slowfeat/experiment/run_dir.h"
#include "slowfeat/host/progress.h"

namespace sf {
namespace experiment {

struct ProtocolSettings {
  uint32_t validation_results = 5;
  uint32_t test_results = 15;
  float epsilon = 0.05f;        // SPEC section 6
  uint64_t seed = 0x5eed;       // base of every result seed (fixed: paired across runs)
  uint32_t batch = 100;         // environments stepped together (batched network forward)
};

// The results of one policy (a checkpoint or a reference policy) on both sets.
struct PolicyResults {
  std::string policy;           // "dqn", "random", "scripted"
  uint32_t episode = 0;         // checkpoint episode (0 for reference policies)
  std::vector<ResultSummary> validation, test;
};

uint64_t validation_seed(const ProtocolSettings& s, uint32_t r);
uint64_t test_seed(const ProtocolSettings& s, uint32_t r);

// How far an evaluation of several policies has come, for its progress line's ETA: results
// computed of the results to compute (every result of one network takes about as long).
class EvaluationMeter {
 public:
  explicit EvaluationMeter(uint32_t results_total);
  void add_result();
  // "4m05s" at the mean time per result so far; "?" before the first.
  std::string eta() const;
  // The seconds left after `elapsed_s` of the meter's life, at the mean time per result so
  // far; negative before the first result (unknown). eta()'s arithmetic, on a given clock.
  double remaining_s(double elapsed_s) const;

 private:
  uint32_t total_, done_ = 0;
  std::chrono::steady_clock::time_point started_;
};

// `meter` (optional) counts the results and puts its ETA on the progress line.
PolicyResults evaluate_policy(BatchPolicy& policy, const std::vector<sim::Config>& validation,
                              const std::vector<sim::Config>& test, const ProtocolSettings& settings,
                              host::ProgressLine* progress = nullptr, const std::string& label = "",
                              EvaluationMeter* meter = nullptr);

// Mean and sample standard deviation of one metric over results.
struct Stat {
  double mean = 0.0, std = 0.0;
  uint32_t n = 0;
};
Stat stat_of(const std::vector<ResultSummary>& results, const std::function<double(const ResultSummary&)>& metric);

nlohmann::json to_json(const ResultSummary& r);
ResultSummary result_from_json(const nlohmann::json& j);
nlohmann::json to_json(const PolicyResults& p);
PolicyResults policy_results_from_json(const nlohmann::json& j);
// Means and spreads of every metric over a set of results (the summary tables use these).
nlohmann::json summary_json(const std::vector<ResultSummary>& results);

// Builds the policy for a checkpoint of the run (float Q-network, with the run's transfer
// features when it has them).
using PolicyFactory = std::function<std::unique_ptr<BatchPolicy>(const CheckpointFile&)>;

struct RunEvaluation {
  std::vector<PolicyResults> checkpoints;  // by episode
  PolicyResults random, scripted;
  size_t best = 0;                          // index into checkpoints
};

// Evaluates every checkpoint of `dir` (a finished or running training run) and writes
// RUN_DIR/evaluation.json (best checkpoint, its test statistics, per-checkpoint means, the
// reference policies), RUN_DIR/evaluation/results.csv (every result) and the learning curve
// RUN_DIR/evaluation/learning_curve.png (tools/plot/learning_curve.py).
RunEvaluation evaluate_run(RunDir& dir, const ProtocolSettings& settings, const PolicyFactory& make_policy,
                           host::ProgressLine* progress = nullptr);

// Writes results.csv rows for `policies` to `path`.
void write_results_csv(const std::string& path, const std::vector<const PolicyResults*>& policies);

// Runs a committed plotting script with Debian's python; false (and `error` set) on failure.
bool run_plot_script(const std::string& script, const std::vector<std::string>& args, std::string* error);

}  // namespace experiment
}  // namespace sf
