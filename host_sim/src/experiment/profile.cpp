#include "slowfeat/experiment/profile.h"

#include <algorithm>
#include <sstream>
#include <stdexcept>

namespace sf {
namespace experiment {
namespace {

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream in(s);
  for (std::string item; std::getline(in, item, ',');) {
    item.erase(0, item.find_first_not_of(' '));
    item.erase(item.find_last_not_of(' ') + 1);
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

}  // namespace

std::vector<std::string> ExperimentProfile::mode_list() const { return split(modes); }

std::vector<uint32_t> ExperimentProfile::config_list() const {
  std::vector<uint32_t> out;
  for (const std::string& s : split(configs)) out.push_back(static_cast<uint32_t>(std::stoul(s)));
  return out;
}

ExperimentProfile named_profile(const std::string& name) {
  ExperimentProfile p;
  p.name = name;
  p.source.task = "primary";
  p.source.configs = 0;
  p.target.task = "secondary";
  p.target.configs = 20;  // replaced per job
  // Transfer from the shipped source, so that neither profile spends its first hours (or, in
  // the quick one, a 300-episode source that covers a quarter of the path) on the source;
  // `source_model=` (empty) trains one by source.* instead.
  p.source_model = kShippedSource;
  if (name == "paper") return p;
  if (name != "quick") throw std::invalid_argument("profile: unknown profile '" + name + "' (quick, paper)");
  // The whole pipeline with every figure in at most 30 minutes on a 2-core machine
  // (docs/experiment.md explains the numbers and what they can show): N in {20, 50}, one
  // seed, short target runs evaluated with fewer results; a source trained by the profile
  // (source_model=) is a short run on both cores (it runs alone; the grid fills the cores).
  // The compact network throughout (the controller's, 69,897 parameters): its train step is
  // ~4x cheaper than the paper network's, which on an AVX2-only host is what decides whether
  // the profile fits (42 minutes with the paper network there, docs/experiment.md); k = 20 of
  // its 64 hidden units, enough for the report's 20 PCA / SFA heatmaps.
  p.source_model = kShippedCompactSource;
  p.source.network = "compact";
  p.target.network = "compact";
  p.k = 20;
  p.source.episodes = 300;
  p.source.checkpoint_every = 100;
  p.source.threads = 2;
  p.target.episodes = 150;
  p.target.checkpoint_every = 50;
  for (TrainConfig* c : {&p.source, &p.target}) {
    c->evaluation.validation_results = 2;
    c->evaluation.test_results = 3;
    c->evaluation.validation_configs = 50;
    c->evaluation.test_configs = 50;
  }
  p.collect_episodes = 60;
  p.configs = "20,50";
  p.seeds = 1;
  p.heatmap_grid = 16;
  p.heatmap_layouts = 32;
  return p;
}

Settings settings_of(ExperimentProfile& p) {
  Settings s;
  s.add("profile", &p.name, {"quick", "paper"}, "the named profile these settings start from");
  s.add("source_model", &p.source_model, {},
        "trained source (models/<name> or an evaluated run directory); empty: train one by source.*");
  s.append(settings_of(p.source, "source."));
  s.append(settings_of(p.target, "target."));
  s.add("collect.episodes", &p.collect_episodes, 1, 100000, "episodes of the activation dataset");
  s.add("features.k", &p.k, 1, 4096, "transferred PCA / SFA / IncSFA components");
  s.add("grid.modes", &p.modes, {}, "transfer modes, comma-separated (none, full, pca, sfa, incsfa, controller)");
  s.add("grid.configs", &p.configs, {}, "training-set sizes N of the secondary task, comma-separated");
  s.add("grid.seeds", &p.seeds, 1, 1000, "training seeds per (mode, N)");
  s.add("grid.first_seed", &p.first_seed, 0, 1000000000, "the first of them (seeds first_seed .. first_seed + seeds - 1)");
  s.add("analysis.heatmap_grid", &p.heatmap_grid, 2, 256, "heatmap cells per side");
  s.add("analysis.heatmap_layouts", &p.heatmap_layouts, 1, 10000, "layouts averaged per heatmap cell");
  return s;
}

void validate(const ExperimentProfile& p, const std::string& what) {
  validate(p.source, what + " (source.*)");
  validate(p.target, what + " (target.*)");
  if (p.source.transfer.mode != "none" || p.target.transfer.mode != "none")
    throw std::invalid_argument(what + ": transfer is set per job by grid.modes, not in source.* / target.*");
  const std::vector<std::string> modes = p.mode_list();
  if (modes.empty()) throw std::invalid_argument(what + ": grid.modes is empty");
  for (const std::string& m : modes)
    if (m != "none" && m != "full" && m != "pca" && m != "sfa" && m != "incsfa" && m != "controller")
      throw std::invalid_argument(what + ": grid.modes: unknown mode '" + m + "' (none, full, pca, sfa, incsfa, controller)");
  std::vector<uint32_t> n;
  try {
    n = p.config_list();
  } catch (const std::exception&) {
    throw std::invalid_argument(what + ": grid.configs '" + p.configs + "' is not a comma-separated list of integers");
  }
  if (n.empty()) throw std::invalid_argument(what + ": grid.configs is empty");
  for (uint32_t x : n)
    if (x < 1 || x > 100000) throw std::invalid_argument(what + ": grid.configs: N = " + std::to_string(x) + " is outside 1..100000");
  if (p.k > p.source.shape().hidden)
    throw std::invalid_argument(what + ": features.k = " + std::to_string(p.k) + " exceeds the source's " +
                                std::to_string(p.source.shape().hidden) + " hidden units");
}

nlohmann::json to_json(const ExperimentProfile& p) {
  ExperimentProfile c = p;
  c.source.dqn.epsilon_decay_steps = p.source.epsilon_decay_steps();
  c.target.dqn.epsilon_decay_steps = p.target.epsilon_decay_steps();
  return settings_of(c).to_json();
}

ExperimentProfile profile_from_json(const nlohmann::json& value, const std::string& what) {
  if (!value.is_object() || !value.contains("profile") || !value["profile"].is_string())
    throw std::invalid_argument(what + ": needs \"profile\": \"quick\" or \"paper\"");
  ExperimentProfile p;
  try {
    p = named_profile(value["profile"].get<std::string>());
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(what + ": " + e.what());  // name the file it came from
  }
  settings_of(p).apply(value, what);
  validate(p, what);
  return p;
}

}  // namespace experiment
}  // namespace sf
