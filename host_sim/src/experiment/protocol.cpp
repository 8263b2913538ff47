#include "slowfeat/experiment/protocol.h"

#include <sys/wait.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <stdexcept>

#include "slowfeat/core/crc32.h"
#include "slowfeat/experiment/seeds.h"
#include "slowfeat/experiment/train_config.h"
#include "slowfeat/host/files.h"
#include "slowfeat/nn/precision.h"
#include "slowfeat/sim/config.h"
#include "slowfeat/sim/config_files.h"

namespace sf {
namespace experiment {
namespace {

constexpr int kCacheVersion = 1;

nlohmann::json settings_json(const ProtocolSettings& s) {
  return {{"validation_results", s.validation_results}, {"test_results", s.test_results},
          {"epsilon", static_cast<double>(s.epsilon)},  {"seed", s.seed},
          {"batch", s.batch},                           {"cache_version", kCacheVersion}};
}

uint32_t configs_crc(const std::vector<sim::Config>& v) {
  const std::string s = sim::configs_to_json(v.empty() ? sim::Task::kPrimary : v[0].task, v);
  return crc32(reinterpret_cast<const uint8_t*>(s.data()), s.size());
}

// Cached results: valid when written for the same key (settings, sets, policy bytes).
bool load_cached(const std::string& path, const nlohmann::json& key, PolicyResults* out) {
  try {
    const nlohmann::json j = read_json_file(path);
    if (j.at("key") != key) return false;
    *out = policy_results_from_json(j.at("results"));
    return true;
  } catch (const std::exception&) {
    return false;
  }
}

void store_cached(const std::string& path, const nlohmann::json& key, const PolicyResults& r) {
  host::write_text_atomic(path, nlohmann::json{{"key", key}, {"results", to_json(r)}}.dump(1) + "\n");
}

std::string tools_dir() {
  if (const char* d = std::getenv("SLOWFEAT_TOOLS_DIR")) return d;
  return std::string(SLOWFEAT_SOURCE_DIR) + "/tools";
}

}  // namespace

uint64_t validation_seed(const ProtocolSettings& s, uint32_t r) { return derive_seed(s.seed, Purpose::kValidation, r); }
uint64_t test_seed(const ProtocolSettings& s, uint32_t r) { return derive_seed(s.seed, Purpose::kTest, r); }

EvaluationMeter::EvaluationMeter(uint32_t results_total)
    : total_(results_total), started_(std::chrono::steady_clock::now()) {}

void EvaluationMeter::add_result() { ++done_; }

double EvaluationMeter::remaining_s(double elapsed_s) const {
  if (done_ == 0) return -1.0;
  return elapsed_s / done_ * (total_ > done_ ? total_ - done_ : 0);
}

std::string EvaluationMeter::eta() const {
  const double left =
      remaining_s(std::chrono::duration<double>(std::chrono::steady_clock::now() - started_).count());
  return left < 0.0 ? "?" : host::format_duration(left);
}

PolicyResults evaluate_policy(BatchPolicy& policy, const std::vector<sim::Config>& validation,
                              const std::vector<sim::Config>& test, const ProtocolSettings& settings,
                              host::ProgressLine* progress, const std::string& label, EvaluationMeter* meter) {
  PolicyResults out;
  out.policy = policy.name();
  const uint32_t total = settings.validation_results + settings.test_results;
  uint32_t done = 0;
  auto step = [&] {
    ++done;
    if (meter) meter->add_result();
    if (progress) {
      char line[200];
      std::snprintf(line, sizeof(line), "evaluate %s: result %u/%u%s%s", label.c_str(), done, total,
                    meter ? "  ETA " : "", meter ? meter->eta().c_str() : "");
      progress->update(line);
    }
  };
  for (uint32_t r = 0; r < settings.validation_results; ++r) {
    const uint64_t seed = validation_seed(settings, r);
    out.validation.push_back(summarize(run_result(policy, validation, seed, settings.epsilon), seed));
    step();
  }
  for (uint32_t r = 0; r < settings.test_results; ++r) {
    const uint64_t seed = test_seed(settings, r);
    out.test.push_back(summarize(run_result(policy, test, seed, settings.epsilon), seed));
    step();
  }
  return out;
}

Stat stat_of(const std::vector<ResultSummary>& results, const std::function<double(const ResultSummary&)>& metric) {
  Stat s;
  s.n = static_cast<uint32_t>(results.size());
  if (!s.n) return s;
  for (const ResultSummary& r : results) s.mean += metric(r);
  s.mean /= s.n;
  if (s.n > 1) {
    double ss = 0.0;
    for (const ResultSummary& r : results) ss += (metric(r) - s.mean) * (metric(r) - s.mean);
    s.std = std::sqrt(ss / (s.n - 1));
  }
  return s;
}

namespace {
const char* const kGroups[3] = {"all", "blocked", "free"};
}

nlohmann::json to_json(const ResultSummary& r) {
  nlohmann::json j;
  j["seed"] = r.seed;
  for (int g = 0; g < 3; ++g) {
    nlohmann::json x = {{"configs", r.count[g]}, {"path_pct", r.path_pct[g]}, {"success_pct", r.success_pct[g]},
                        {"length", r.length[g]},  {"stuck_pct", r.stuck_pct[g]}, {"return", r.ret[g]}};
    j[kGroups[g]] = x;
  }
  return j;
}

ResultSummary result_from_json(const nlohmann::json& j) {
  ResultSummary r;
  r.seed = j.at("seed").get<uint64_t>();
  for (int g = 0; g < 3; ++g) {
    const nlohmann::json& x = j.at(kGroups[g]);
    r.count[g] = x.at("configs").get<uint32_t>();
    r.path_pct[g] = x.at("path_pct").get<double>();
    r.success_pct[g] = x.at("success_pct").get<double>();
    r.length[g] = x.at("length").get<double>();
    r.stuck_pct[g] = x.at("stuck_pct").get<double>();
    r.ret[g] = x.at("return").get<double>();
  }
  return r;
}

nlohmann::json to_json(const PolicyResults& p) {
  nlohmann::json j = {{"policy", p.policy}, {"episode", p.episode}};
  j["validation"] = nlohmann::json::array();
  j["test"] = nlohmann::json::array();
  for (const ResultSummary& r : p.validation) j["validation"].push_back(to_json(r));
  for (const ResultSummary& r : p.test) j["test"].push_back(to_json(r));
  return j;
}

PolicyResults policy_results_from_json(const nlohmann::json& j) {
  PolicyResults p;
  p.policy = j.at("policy").get<std::string>();
  p.episode = j.at("episode").get<uint32_t>();
  for (const nlohmann::json& r : j.at("validation")) p.validation.push_back(result_from_json(r));
  for (const nlohmann::json& r : j.at("test")) p.test.push_back(result_from_json(r));
  return p;
}

nlohmann::json summary_json(const std::vector<ResultSummary>& results) {
  nlohmann::json j;
  j["results"] = results.size();
  for (int g = 0; g < 3; ++g) {
    nlohmann::json x;
    auto put = [&](const char* name, const std::function<double(const ResultSummary&)>& f) {
      const Stat s = stat_of(results, f);
      x[name] = {{"mean", s.mean}, {"std", s.std}};
    };
    put("path_pct", [g](const ResultSummary& r) { return r.path_pct[g]; });
    put("success_pct", [g](const ResultSummary& r) { return r.success_pct[g]; });
    put("length", [g](const ResultSummary& r) { return r.length[g]; });
    put("stuck_pct", [g](const ResultSummary& r) { return r.stuck_pct[g]; });
    x["configs"] = results.empty() ? 0u : results[0].count[g];
    j[kGroups[g]] = x;
  }
  return j;
}

void write_results_csv(const std::string& path, const std::vector<const PolicyResults*>& policies) {
  std::ostringstream s;
  s << "policy,checkpoint_episode,split,result,seed";
  for (const char* g : kGroups) s << ",configs_" << g;
  for (const char* m : {"path_pct", "success_pct", "length", "stuck_pct", "return"})
    for (const char* g : kGroups) s << "," << m << "_" << g;
  s << "\n";
  s.precision(10);
  for (const PolicyResults* p : policies) {
    for (int split = 0; split < 2; ++split) {
      const std::vector<ResultSummary>& rs = split ? p->test : p->validation;
      for (size_t i = 0; i < rs.size(); ++i) {
        const ResultSummary& r = rs[i];
        s << p->policy << "," << p->episode << "," << (split ? "test" : "validation") << "," << i << "," << r.seed;
        for (int g = 0; g < 3; ++g) s << "," << r.count[g];
        for (const double* m : {r.path_pct, r.success_pct, r.length, r.stuck_pct, r.ret})
          for (int g = 0; g < 3; ++g) s << "," << m[g];
        s << "\n";
      }
    }
  }
  host::write_text_atomic(path, s.str());
}

bool run_plot_script(const std::string& script, const std::vector<std::string>& args, std::string* error) {
  const char* py = std::getenv("SLOWFEAT_PYTHON");
  std::string cmd = std::string(py ? py : "/usr/bin/python3") + " '" + tools_dir() + "/plot/" + script + "'";
  for (const std::string& a : args) cmd += " '" + a + "'";
  cmd += " 2>&1";
  std::FILE* p = ::popen(cmd.c_str(), "r");
  if (!p) {
    *error = "cannot start " + cmd;
    return false;
  }
  std::string text;
  char buf[512];
  while (std::fgets(buf, sizeof(buf), p)) text += buf;
  const int status = ::pclose(p);
  if (status != 0) {
    *error = cmd + " failed:\n" + text;
    return false;
  }
  return true;
}

RunEvaluation evaluate_run(RunDir& dir, const ProtocolSettings& settings, const PolicyFactory& make_policy,
                           host::ProgressLine* progress) {
  const nlohmann::json manifest = dir.read_manifest();
  if (manifest.value("stage", "") != "train")
    throw std::runtime_error(dir.path() + " is not a training run (stage '" + manifest.value("stage", "") + "')");
  sim::Task task_v, task_t;
  const std::vector<sim::Config> validation = sim::load_configs(dir.file("configs/validation.json"), &task_v);
  const std::vector<sim::Config> test = sim::load_configs(dir.file("configs/test.json"), &task_t);
  const std::vector<CheckpointFile> files = dir.checkpoints();
  if (files.empty())
    throw std::runtime_error(dir.path() + ": no model checkpoints yet (checkpoints/episode-*.sfb); train first");
  // Both places the evaluation writes, proven writable before minutes of computing.
  host::check_writable_directory(dir.path());
  host::check_writable_directory(dir.file("evaluation"));
  const nlohmann::json sets_key = {{"validation", configs_crc(validation)}, {"test", configs_crc(test)}};

  RunEvaluation ev;
  ev.checkpoints.resize(files.size());
  std::vector<size_t> to_do;  // the checkpoints without valid cached results
  std::vector<nlohmann::json> keys;
  for (size_t i = 0; i < files.size(); ++i) {
    // A float checkpoint's results are those of the kernels that computed them (run.json's
    // float_kernels): a run directory carried to a machine with others recomputes them. The
    // factory does not say whether a checkpoint is float, so a controller run (int8 backbone,
    // fixed-order learner: the same bits everywhere) is evaluated anew too, at minutes' cost.
    keys.push_back({{"settings", settings_json(settings)},
                    {"sets", sets_key},
                    {"model_id", host::file_content_id(files[i].path)},
                    {"float_kernels", nn::float_kernels_isa()}});
    if (!load_cached(dir.file(RunDir::evaluation_name(files[i].episode)), keys[i], &ev.checkpoints[i])) to_do.push_back(i);
  }
  EvaluationMeter meter(static_cast<uint32_t>(to_do.size()) * (settings.validation_results + settings.test_results));
  for (size_t n = 0; n < to_do.size(); ++n) {
    const CheckpointFile& f = files[to_do[n]];
    std::unique_ptr<BatchPolicy> policy = make_policy(f);
    const std::string label = "episode " + std::to_string(f.episode) + " (checkpoint " + std::to_string(n + 1) +
                              " of " + std::to_string(to_do.size()) + ")";
    PolicyResults& r = ev.checkpoints[to_do[n]];
    r = evaluate_policy(*policy, validation, test, settings, progress, label, &meter);
    r.episode = f.episode;
    store_cached(dir.file(RunDir::evaluation_name(f.episode)), keys[to_do[n]], r);
  }
  for (int which = 0; which < 2; ++which) {
    RandomPolicy random;
    ScriptedPolicy scripted;
    BatchPolicy& policy = which ? static_cast<BatchPolicy&>(scripted) : random;
    const std::string name = dir.file("evaluation/reference-" + policy.name() + ".json");
    const nlohmann::json key = {{"settings", settings_json(settings)}, {"sets", sets_key}};
    PolicyResults& r = which ? ev.scripted : ev.random;
    if (!load_cached(name, key, &r)) {
      r = evaluate_policy(policy, validation, test, settings, progress, policy.name());
      store_cached(name, key, r);
    }
  }
  // Best checkpoint: highest mean validation % path covered (the earliest on ties).
  double best = -1.0;
  for (size_t i = 0; i < ev.checkpoints.size(); ++i) {
    const double v = stat_of(ev.checkpoints[i].validation, [](const ResultSummary& r) { return r.path_pct[0]; }).mean;
    if (v > best) best = v, ev.best = i;
  }

  std::vector<const PolicyResults*> all;
  for (const PolicyResults& p : ev.checkpoints) all.push_back(&p);
  all.push_back(&ev.random);
  all.push_back(&ev.scripted);
  write_results_csv(dir.file("evaluation/results.csv"), all);

  const PolicyResults& b = ev.checkpoints[ev.best];
  nlohmann::json j;
  j["format"] = "slowfeat.evaluation";
  j["version"] = 1;
  j["task"] = sim::task_name(task_t);
  j["protocol"] = settings_json(settings);
  j["protocol"].erase("cache_version");
  j["selection"] = "checkpoint with the highest mean validation % path covered";
  // Float results are reproducible bit for bit on builds whose kernels share this ISA.
  j["float_kernels"] = nn::float_kernels_isa();
  j["best_checkpoint"] = RunDir::checkpoint_name(b.episode);
  j["best_episode"] = b.episode;
  j["test"] = summary_json(b.test);
  j["validation"] = summary_json(b.validation);
  j["checkpoints"] = nlohmann::json::array();
  for (const PolicyResults& p : ev.checkpoints)
    j["checkpoints"].push_back({{"episode", p.episode},
                                {"file", RunDir::checkpoint_name(p.episode)},
                                {"validation", summary_json(p.validation)},
                                {"test", summary_json(p.test)}});
  j["reference"]["random"] = {{"validation", summary_json(ev.random.validation)}, {"test", summary_json(ev.random.test)}};
  j["reference"]["scripted"] = {{"validation", summary_json(ev.scripted.validation)},
                                {"test", summary_json(ev.scripted.test)}};
  host::write_text_atomic(dir.file("evaluation.json"), j.dump(2) + "\n");
  return ev;
}

}  // namespace experiment
}  // namespace sf
