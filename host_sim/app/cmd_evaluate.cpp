// `slowfeat evaluate`: the evaluation protocol of SPEC section 6 (experiment/protocol.h).
//   slowfeat evaluate RUN_DIR [--validation-results 5] [--test-results 15] [--epsilon 0.05] [--no-plot]
//   slowfeat evaluate --policy random|scripted --task primary|secondary [--config-seed S]
//                     [--validation-configs 100] [--test-configs 100] [--configs FILE] [--out DIR]
// A run directory gets RUN_DIR/evaluation.json, evaluation/results.csv and
// evaluation/learning_curve.png; the reference policies are evaluated beside it on the same
// sets and seeds. A reference policy alone is evaluated on the task's sets for a config seed.
#include <cstdio>
#include <string>

#include "commands.h"
#include "slowfeat/controller/controller_run.h"
#include "slowfeat/core/fpu.h"
#include "slowfeat/experiment/protocol.h"
#include "slowfeat/experiment/reference_evaluation.h"
#include "slowfeat/experiment/run_dir.h"
#include "slowfeat/experiment/train_config.h"
#include "slowfeat/experiment/transfer.h"
#include "slowfeat/sim/config_files.h"

namespace sf {
namespace app {
namespace {

struct EvaluateOptions {
  std::string run_dir, policy, task, out, configs;
  uint64_t config_seed = experiment::TrainConfig().config_seed;
  uint32_t validation_results = 5, test_results = 15, validation_configs = 100, test_configs = 100;
  float epsilon = 0.05f;
  bool no_plot = false;
  bool validation_results_given = false, test_results_given = false, epsilon_given = false;
};

std::string cell(const nlohmann::json& s, const char* metric) {
  char buf[96];
  std::snprintf(buf, sizeof(buf), "%5.1f ±%4.1f (%5.1f / %5.1f)", s["all"][metric]["mean"].get<double>(),
                s["all"][metric]["std"].get<double>(), s["blocked"][metric]["mean"].get<double>(),
                s["free"][metric]["mean"].get<double>());
  return buf;
}

void print_row(const std::string& label, const nlohmann::json& test) {
  std::printf("  %-18s %s  %s  %s\n", label.c_str(), cell(test, "path_pct").c_str(), cell(test, "success_pct").c_str(),
              cell(test, "stuck_pct").c_str());
}

void print_header() {
  std::printf("  %-18s %-28s  %-28s  %-28s\n", "", "% path (blocked / free)", "success % (blocked / free)",
              "stuck % (blocked / free)");
}

experiment::ProtocolSettings protocol_of(const EvaluateOptions& o) {
  experiment::ProtocolSettings p;
  p.validation_results = o.validation_results;
  p.test_results = o.test_results;
  p.epsilon = o.epsilon;
  return p;
}

void evaluate_reference(const EvaluateOptions& o) {
  experiment::ReferenceRequest request;
  try {
    request.task = sim::parse_task(o.task, "--task");
    (void)experiment::make_reference_policy(o.policy);
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
  request.policy = o.policy;
  request.config_seed = o.config_seed;
  request.validation_configs = o.validation_configs;
  request.test_configs = o.test_configs;
  request.protocol = protocol_of(o);
  if (!o.configs.empty()) {
    sim::Task file_task;
    request.given_test = sim::load_configs(o.configs, &file_task);
    request.given_from = o.configs;
    if (file_task != request.task)
      throw UsageError("--configs: " + o.configs + " holds " + sim::task_name(file_task) + " configurations, --task is " +
                       o.task);
  }
  if (!o.out.empty()) experiment::RunDir(o.out).refuse_if_foreign();  // before the work, not after
  enable_flush_to_zero();
  host::ProgressLine progress(stderr);
  const experiment::ReferenceEvaluation ev = experiment::evaluate_reference(request, &progress);
  progress.finish();
  std::printf("evaluate: %s policy on the %s task (%s), %u test results x %zu configurations, epsilon %.2f\n",
              o.policy.c_str(), sim::task_name(request.task), ev.sets_from.c_str(), o.test_results, ev.test_configs,
              static_cast<double>(o.epsilon));
  print_header();
  print_row("test", ev.test);
  if (!ev.results.validation.empty()) print_row("validation", ev.validation);
  if (!o.out.empty()) {
    experiment::write_reference_evaluation(request, ev, o.out);
    std::printf("results: %s/evaluation.json, %s/results.csv\n", o.out.c_str(), o.out.c_str());
  }
}

void evaluate_run_dir(const EvaluateOptions& o) {
  experiment::RunDir dir(o.run_dir);
  if (!dir.has_manifest()) throw std::runtime_error(o.run_dir + ": no run.json (not a run directory)");
  enable_flush_to_zero();
  // The run's own evaluation settings unless the command line says otherwise.
  const experiment::TrainConfig config =
      experiment::train_config_from_json(dir.read_manifest()["config"], dir.file("run.json"));
  EvaluateOptions effective = o;
  if (!o.validation_results_given) effective.validation_results = config.evaluation.validation_results;
  if (!o.test_results_given) effective.test_results = config.evaluation.test_results;
  if (!o.epsilon_given) effective.epsilon = config.dqn.eval_epsilon;
  const experiment::ProtocolSettings settings = protocol_of(effective);
  const experiment::RunPolicies policies = experiment::policies_of_run(dir, settings.batch);
  host::ProgressLine progress(stderr);
  const experiment::RunEvaluation ev = experiment::evaluate_run(dir, settings, policies.factory, &progress);
  progress.finish();
  const nlohmann::json j = experiment::read_json_file(dir.file("evaluation.json"));
  std::printf("evaluate: %s (%s task), %zu checkpoints, %u validation + %u test results each, epsilon %.2f\n",
              o.run_dir.c_str(), j["task"].get<std::string>().c_str(), ev.checkpoints.size(),
              settings.validation_results, settings.test_results, static_cast<double>(settings.epsilon));
  print_header();
  for (const nlohmann::json& c : j["checkpoints"]) {
    char label[64];
    std::snprintf(label, sizeof(label), "episode %u%s", c["episode"].get<unsigned>(),
                  c["episode"] == j["best_episode"] ? " (best)" : "");
    print_row(label, c["test"]);
  }
  print_row("random", j["reference"]["random"]["test"]);
  print_row("scripted", j["reference"]["scripted"]["test"]);
  std::printf("best checkpoint by validation: %s (validation %% path %.1f)\n",
              j["best_checkpoint"].get<std::string>().c_str(),
              j["validation"]["all"]["path_pct"]["mean"].get<double>());
  std::printf("results: %s/evaluation.json, %s/evaluation/results.csv\n", o.run_dir.c_str(), o.run_dir.c_str());
  if (!o.no_plot) {
    std::string error;
    if (experiment::run_plot_script("learning_curve.py", {o.run_dir}, &error))
      std::printf("learning curve: %s/evaluation/learning_curve.png\n", o.run_dir.c_str());
    else
      std::fprintf(stderr, "slowfeat: warning: the learning curve was not drawn: %s\n", error.c_str());
  }
}

}  // namespace

void add_evaluate_command(CLI::App& app, ExitStatus&) {
  auto o = std::make_shared<EvaluateOptions>();
  CLI::App* cmd = app.add_subcommand("evaluate", "Evaluate a run's checkpoints (or a reference policy) by the protocol");
  cmd->add_option("run_dir", o->run_dir, "run directory of slowfeat train");
  cmd->add_option("--policy", o->policy, "random | scripted: evaluate a reference policy instead of a run");
  cmd->add_option("--task", o->task, "primary | secondary (with --policy)");
  cmd->add_option("--config-seed", o->config_seed, "configuration sets' seed (with --policy)")->capture_default_str();
  cmd->add_option("--validation-configs", o->validation_configs, "validation set size (with --policy)")
      ->check(CLI::Range(1u, 100000u))->capture_default_str();
  cmd->add_option("--test-configs", o->test_configs, "test set size (with --policy)")
      ->check(CLI::Range(1u, 100000u))->capture_default_str();
  CLI::Option* vr = cmd->add_option("--validation-results", o->validation_results,
                                     "validation results per checkpoint (default: the run's, else 5)")
                        ->check(CLI::Range(1u, 1000u));
  CLI::Option* tr = cmd->add_option("--test-results", o->test_results, "test results per checkpoint (default: the run's, else 15)")
                        ->check(CLI::Range(1u, 1000u));
  CLI::Option* ep = cmd->add_option("--epsilon", o->epsilon, "exploration during evaluation (default: the run's, else 0.05)")
                        ->check(CLI::Range(0.0f, 1.0f));
  cmd->add_option("--configs", o->configs, "evaluate on this configuration file (test results only; with --policy)");
  cmd->add_option("--out", o->out, "output directory (with --policy)");
  cmd->add_flag("--no-plot", o->no_plot, "do not draw the learning curve");
  cmd->callback([o, vr, tr, ep] {
    o->validation_results_given = vr->count() > 0;
    o->test_results_given = tr->count() > 0;
    o->epsilon_given = ep->count() > 0;
    if (!o->policy.empty()) {
      if (!o->run_dir.empty()) throw UsageError("give either RUN_DIR or --policy, not both");
      if (o->task.empty()) throw UsageError("--policy needs --task primary|secondary");
      evaluate_reference(*o);
    } else {
      if (o->run_dir.empty()) throw UsageError("give a RUN_DIR, or --policy random|scripted --task T");
      evaluate_run_dir(*o);
    }
  });
}

}  // namespace app
}  // namespace sf
