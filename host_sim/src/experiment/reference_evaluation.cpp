#include "slowfeat/experiment/reference_evaluation.h"

#include <stdexcept>

#include "slowfeat/experiment/run_dir.h"
#include "slowfeat/host/files.h"
#include "slowfeat/sim/config_sampler.h"

namespace sf {
namespace experiment {

std::unique_ptr<BatchPolicy> make_reference_policy(const std::string& name) {
  if (name == "random") return std::make_unique<RandomPolicy>();
  if (name == "scripted") return std::make_unique<ScriptedPolicy>();
  throw std::invalid_argument("--policy: unknown policy '" + name + "' (random, scripted; a learned policy is a RUN_DIR)");
}

ReferenceEvaluation evaluate_reference(const ReferenceRequest& request, host::ProgressLine* progress) {
  const std::unique_ptr<BatchPolicy> policy = make_reference_policy(request.policy);
  sim::ConfigSets sets;
  ProtocolSettings protocol = request.protocol;
  ReferenceEvaluation ev;
  if (!request.given_test.empty()) {
    sets.test = request.given_test;
    protocol.validation_results = 0;
    ev.sets_from = request.given_from;
  } else {
    sets = sim::sample_config_sets(request.task, request.config_seed, 0, request.validation_configs,
                                   request.test_configs);
    ev.sets_from = "config seed " + std::to_string(request.config_seed);
  }
  ev.results = evaluate_policy(*policy, sets.validation, sets.test, protocol, progress, policy->name());
  ev.test_configs = sets.test.size();
  ev.test = summary_json(ev.results.test);
  ev.validation = summary_json(ev.results.validation);
  return ev;
}

void write_reference_evaluation(const ReferenceRequest& request, const ReferenceEvaluation& evaluation,
                                const std::string& out_dir) {
  RunDir out(out_dir);
  out.refuse_if_foreign();
  out.create_and_lock();
  const nlohmann::json config = {{"policy", request.policy},
                                 {"task", sim::task_name(request.task)},
                                 {"sets", evaluation.sets_from},
                                 {"validation_configs", request.given_test.empty() ? request.validation_configs : 0},
                                 {"test_configs", evaluation.test_configs},
                                 {"validation_results", evaluation.results.validation.empty()
                                                            ? 0u
                                                            : request.protocol.validation_results},
                                 {"test_results", request.protocol.test_results},
                                 {"epsilon", static_cast<double>(request.protocol.epsilon)}};
  out.write_manifest("evaluate-reference", config);
  write_results_csv(out.file("results.csv"), {&evaluation.results});
  const nlohmann::json j = {{"format", "slowfeat.evaluation"},      {"version", 1},
                            {"policy", evaluation.results.policy},  {"task", sim::task_name(request.task)},
                            {"config_seed", request.config_seed},   {"test", evaluation.test},
                            {"validation", evaluation.validation}};
  host::write_text_atomic(out.file("evaluation.json"), j.dump(2) + "\n");
}

}  // namespace experiment
}  // namespace sf
