// ExperimentProfile: the whole protocol of SPEC sections 4-7 as settings: the source run,
// the activation dataset, the projections, the grid of transfer runs (mode x N x seed) and
// their evaluation, the analysis. Two named profiles (quick, paper) fill the defaults; any key
// can be overridden (--config file, --set key=value), and the resolved profile is the run
// root's identity.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "slowfeat/experiment/settings.h"
#include "slowfeat/experiment/train_config.h"

namespace sf {
namespace experiment {

// The source policies shipped in the repository (models/README.md, issue 18's study), resolved
// against the working directory like every path: tools/run.sh runs from the repository's root.
// The paper profile transfers from the paper network, the quick one from the compact network.
inline constexpr const char* kShippedSource = "models/source-primary";
inline constexpr const char* kShippedCompactSource = "models/source-primary-compact";

struct ExperimentProfile {
  std::string name = "paper";
  // A trained, evaluated source to transfer from (a models/ entry or a run directory of
  // slowfeat train + evaluate); empty: the plan trains one by `source`. The run root records
  // the model it resolves to by content id; its network must be source.network. The paper
  // profile starts from kShippedSource, the quick one from kShippedCompactSource.
  std::string source_model;
  TrainConfig source;              // the primary task, a fresh configuration every episode
  TrainConfig target;              // the secondary task; configs, seed and transfer per job
  uint32_t collect_episodes = 100; // SPEC section 4
  uint32_t k = 100;                // transferred PCA / SFA / IncSFA features
  std::string modes = "none,full,pca,sfa,incsfa,controller";  // controller: docs/controller.md
  std::string configs = "20,50,100,200";  // N of the secondary task's training sets
  uint32_t seeds = 3;              // training seeds of every (mode, N): first_seed, first_seed + 1, ...
  uint32_t first_seed = 1;         // (run other seeds on another machine, merge with slowfeat report)
  // Heatmaps (analysis.h): 24 x 24 cells averaged over 128 layouts give maps smooth enough to
  // compare with the paper's by eye (docs/experiment.md, "Heatmaps"); with few layouts a cell
  // where one layout has its goal next to the tip stands out in every unit's map.
  uint32_t heatmap_grid = 24;      // cells per side of the heatmaps
  uint32_t heatmap_layouts = 128;  // goal / obstacle layouts averaged per cell

  std::vector<std::string> mode_list() const;
  std::vector<uint32_t> config_list() const;
};

// "quick" or "paper" (throws std::invalid_argument otherwise).
ExperimentProfile named_profile(const std::string& name);
Settings settings_of(ExperimentProfile& profile);
void validate(const ExperimentProfile& profile, const std::string& what);
nlohmann::json to_json(const ExperimentProfile& profile);
ExperimentProfile profile_from_json(const nlohmann::json& value, const std::string& what);

}  // namespace experiment
}  // namespace sf
