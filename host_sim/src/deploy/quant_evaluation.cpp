#include "slowfeat/deploy/quant_evaluation.h"

#include <cstdio>
#include <stdexcept>

#include "slowfeat/experiment/run_dir.h"
#include "slowfeat/sim/config.h"
#include "slowfeat/sim/config_files.h"

namespace sf {
namespace deploy {
namespace {

bool same_shape(const nn::CnnShape& a, const nn::CnnShape& b) {
  return a.in_channels == b.in_channels && a.in_size == b.in_size && a.conv1 == b.conv1 && a.conv2 == b.conv2 &&
         a.conv3 == b.conv3 && a.hidden == b.hidden && a.extra == b.extra && a.actions == b.actions;
}

std::string shape_text(const nn::CnnShape& s) {
  char buf[128];
  std::snprintf(buf, sizeof(buf), "%ux%ux%u conv %u/%u/%u hidden %u extra %u actions %u", s.in_size, s.in_size,
                s.in_channels, s.conv1, s.conv2, s.conv3, s.hidden, s.extra, s.actions);
  return buf;
}

// "episode-002000" or "checkpoints/episode-002000.sfb" -> the episode; throws otherwise.
uint32_t parse_checkpoint(const std::string& name) {
  std::string s = name;
  if (s.rfind("checkpoints/", 0) == 0) s = s.substr(12);
  if (s.size() > 4 && s.compare(s.size() - 4, 4, ".sfb") == 0) s.resize(s.size() - 4);
  unsigned episode = 0;
  char tail = 0;
  if (s.rfind("episode-", 0) != 0 || std::sscanf(s.c_str() + 8, "%u%c", &episode, &tail) != 1)
    throw std::runtime_error("--checkpoint: '" + name + "' is not a checkpoint name (episode-NNNNNN)");
  return episode;
}

}  // namespace

Int8BatchPolicy::Int8BatchPolicy(const quant::QuantPolicy& p, quant::KernelPath path) {
  if (!p.transfer && p.net.shape.extra > 0)
    throw std::runtime_error("int8 evaluation: the network takes " + std::to_string(p.net.shape.extra) +
                             " external features, which the protocol does not provide");
  arena_.resize((quant::PolicyRunner::arena_bytes(p, path) + 7) / 8);
  const Status st = runner_.init(p, Span<uint8_t>(reinterpret_cast<uint8_t*>(arena_.data()), arena_.size() * 8), path);
  if (!st.is_ok()) throw std::runtime_error(std::string("int8 evaluation: ") + st.message());
}

void Int8BatchPolicy::act(uint32_t n, const uint8_t* const* frames, const sim::Info* const*, Pcg32*,
                          uint32_t* actions) {
  for (uint32_t i = 0; i < n; ++i) {
    const Status st = runner_.run(frames[i]);
    if (!st.is_ok()) throw std::runtime_error(std::string("int8 evaluation: ") + st.message());
    actions[i] = runner_.greedy_action();
  }
}

void check_quantisation_of(const quant::QuantPolicy& q, const std::string& model_path, const FloatPolicyHost& f) {
  const std::string head = "--model '" + model_path + "' is not a quantisation of " + f.description + ": ";
  if (q.transfer != f.transfer)
    throw std::runtime_error(head + (q.transfer ? "it is a transfer policy, the run's is not"
                                                : "the run's is a transfer policy, it is not"));
  if (!same_shape(q.net.shape, f.net.shape))
    throw std::runtime_error(head + "network " + shape_text(q.net.shape) + ", the run's " + shape_text(f.net.shape));
  if (f.transfer && !same_shape(q.source.shape, f.source.shape))
    throw std::runtime_error(head + "source network " + shape_text(q.source.shape) + ", the run's " +
                             shape_text(f.source.shape));
}

Int8RunEvaluation evaluate_int8_on_run(const std::string& run_dir, const std::string& model_path,
                                       const std::string& checkpoint, host::ProgressLine* progress) {
  experiment::RunDir dir(run_dir);
  const std::string eval_path = dir.file("evaluation.json");
  const nlohmann::json ev = experiment::read_json_file(eval_path);
  Int8RunEvaluation out;
  out.run_dir = run_dir;
  out.model = model_path;
  out.episode = checkpoint.empty() ? ev.at("best_episode").get<uint32_t>() : parse_checkpoint(checkpoint);
  out.checkpoint = experiment::RunDir::checkpoint_name(out.episode);
  // The float figures: the run's own test results for that checkpoint.
  for (const nlohmann::json& c : ev.at("checkpoints"))
    if (c.at("episode").get<uint32_t>() == out.episode) out.float_test = c.at("test");
  if (out.float_test.is_null())
    throw std::runtime_error(eval_path + ": no results for " + out.checkpoint + " (run `slowfeat evaluate " + run_dir +
                             "` first)");
  // The run's protocol exactly: its seeds and epsilon, its test set, no validation results
  // (the checkpoint is already chosen).
  const nlohmann::json& p = ev.at("protocol");
  out.settings.validation_results = 0;
  out.settings.test_results = p.at("test_results").get<uint32_t>();
  out.settings.epsilon = p.at("epsilon").get<float>();
  out.settings.seed = p.at("seed").get<uint64_t>();
  out.settings.batch = p.at("batch").get<uint32_t>();

  PolicySource src = resolve_policy_source(run_dir);
  src.weights = dir.file(out.checkpoint);
  src.how = "checkpoint of " + run_dir;
  const FloatPolicyHost flt = load_float_policy(src);
  const QuantPolicyHost q = QuantPolicyHost::read(model_path);
  check_quantisation_of(q.policy(), model_path, flt);

  sim::Task task;
  const std::vector<sim::Config> test = sim::load_configs(dir.file("configs/test.json"), &task);
  Int8BatchPolicy policy(q.policy());
  out.int8 = experiment::evaluate_policy(policy, {}, test, out.settings, progress, "int8 " + out.checkpoint);
  out.int8.episode = out.episode;
  return out;
}

nlohmann::json to_json(const Int8RunEvaluation& e) {
  const nlohmann::json i8 = experiment::summary_json(e.int8.test);
  nlohmann::json diff;
  for (const char* g : {"all", "blocked", "free"})
    for (const char* m : {"path_pct", "success_pct", "stuck_pct"})
      diff[g][m] = i8[g][m]["mean"].get<double>() - e.float_test.at(g).at(m).at("mean").get<double>();
  return {{"format", "slowfeat.int8-evaluation"},
          {"version", 1},
          {"run", e.run_dir},
          {"model", e.model},
          {"checkpoint", e.checkpoint},
          {"episode", e.episode},
          {"protocol",
           {{"test_results", e.settings.test_results},
            {"epsilon", static_cast<double>(e.settings.epsilon)},
            {"seed", e.settings.seed}}},
          {"float", {{"test", e.float_test}}},
          {"int8", {{"test", i8}, {"results", experiment::to_json(e.int8)}}},
          {"int8_minus_float", diff}};
}

}  // namespace deploy
}  // namespace sf
