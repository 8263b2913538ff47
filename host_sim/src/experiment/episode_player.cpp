#include "slowfeat/experiment/episode_player.h"

#include <algorithm>
#include <filesystem>
#include <stdexcept>

#include "slowfeat/experiment/run_dir.h"
#include "slowfeat/experiment/transfer.h"
#include "slowfeat/host/net_io.h"

namespace sf {
namespace experiment {
namespace fs = std::filesystem;

double PlayedEpisode::path_pct() const {
  if (terminated) return 100.0;
  return d_start > 0.0 ? std::clamp(100.0 * (d_start - d_end) / d_start, 0.0, 100.0) : 0.0;
}

PlayablePolicy load_playable_policy(const std::string& spec, float model_epsilon) {
  PlayablePolicy p;
  p.description = spec;
  if (spec == "random") {
    p.policy = std::make_unique<RandomPolicy>();
    return p;
  }
  if (spec == "scripted" || spec == "toward-goal") {
    p.policy = std::make_unique<ScriptedPolicy>();
    p.description = "scripted";
    return p;
  }
  if (spec == "noop") {
    p.policy = std::make_unique<NoOpPolicy>();
    return p;
  }
  std::error_code ec;
  if (!fs::exists(spec, ec))
    throw std::invalid_argument("policy '" + spec +
                                "' is neither random, scripted, toward-goal, noop nor an existing run directory or model file");
  p.learned = true;
  if (!fs::is_directory(spec, ec)) {
    host::CnnModel model = host::read_cnn_model(spec);  // throws naming the file when it is not a model
    if (model.shape.extra != 0)
      throw std::invalid_argument("policy '" + spec + "' takes " + std::to_string(model.shape.extra) +
                                  " transfer features: play its run directory, which names the source");
    p.policy = std::make_unique<QNetworkPolicy>(model.shape, std::move(model.params), 1);
    p.epsilon = model_epsilon;
    p.model = fs::absolute(spec).string();
    return p;
  }
  const RunDir dir(spec);
  if (!dir.has_manifest() || dir.read_manifest().value("stage", "") != "train")
    throw std::invalid_argument("policy '" + spec + "' is a directory but not a training run (no run.json of stage train)");
  if (!dir.exists("evaluation.json"))
    throw std::invalid_argument("policy '" + spec + "' has no evaluation.json: evaluate it first (slowfeat evaluate " +
                                spec + "); the best checkpoint by validation is what gets played");
  const nlohmann::json ev = read_json_file(dir.file("evaluation.json"));
  const std::string best = ev.value("best_checkpoint", "");
  if (best.empty() || !dir.exists(best))
    throw std::invalid_argument("policy '" + spec + "': the best checkpoint '" + best + "' named by evaluation.json is missing");
  RunPolicies run = run_policies(dir, 1);
  p.features = std::move(run.features);
  p.policy = run.factory(CheckpointFile{0, dir.file(best)});
  const nlohmann::json config = dir.read_manifest().value("config", nlohmann::json::object());
  p.epsilon = config.contains("dqn") ? config["dqn"].value("eval_epsilon", 0.05f) : 0.05f;
  p.description = spec + " (best checkpoint " + best + ")";
  p.model = dir.file(best);
  return p;
}

PlayedEpisode play_episode(BatchPolicy& policy, const sim::Config& config, uint64_t seed, float epsilon,
                           Pcg32 explore, Pcg32 own, int max_steps) {
  if (max_steps < 0 || max_steps > sim::kMaxSteps)
    throw std::invalid_argument("play_episode: max_steps must be in 0.." + std::to_string(sim::kMaxSteps));
  PlayedEpisode out;
  sim::Env env;
  const sim::ResetResult start = env.reset(config, seed);
  out.frames.push_back(start.obs);
  out.blocked_at_start = start.info.path_blocked;
  out.d_start = out.d_end = start.info.d_tip_goal;
  for (int step = 0; step < max_steps && !env.done(); ++step) {
    const uint8_t* frame = env.frame().data();
    const sim::Info* info = &env.info();
    uint32_t a = 0;
    policy.act(1, &frame, &info, &own, &a);
    // One uniform draw per decision whatever the outcome (the evaluator's order of draws).
    if (explore.uniform() < epsilon) a = explore.below(sim::kNumActions);
    const sim::StepResult r = env.step(static_cast<int>(a));
    out.actions.push_back(a);
    out.frames.push_back(r.obs);
    out.ret += r.reward;
    out.terminated = r.terminated;
    out.truncated = r.truncated;
    out.d_end = r.info.d_tip_goal;
  }
  return out;
}

}  // namespace experiment
}  // namespace sf
