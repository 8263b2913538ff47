#include "slowfeat/experiment/training_episodes.h"

#include "slowfeat/experiment/seeds.h"
#include "slowfeat/host/files.h"
#include "slowfeat/sim/config_files.h"

namespace sf {
namespace experiment {
namespace {

bool same_layout(const sim::Config& a, const sim::Config& b) {
  return a.tip_start == b.tip_start && a.goal == b.goal && a.obstacle_position == b.obstacle_position &&
         a.obstacle_angle == b.obstacle_angle;
}

}  // namespace

sim::ConfigSets config_sets_of(const TrainConfig& c, const RunDir* dir) {
  const sim::Task task = c.task_enum();
  const sim::ConfigSets sets = sim::sample_config_sets(task, c.config_seed, c.configs, c.evaluation.validation_configs,
                                                       c.evaluation.test_configs);
  if (!dir) return sets;
  host::make_directories(dir->file("configs"));
  if (!sets.train.empty() && !dir->exists("configs/train.json"))
    sim::save_configs(dir->file("configs/train.json"), task, sets.train);
  if (!dir->exists("configs/validation.json")) sim::save_configs(dir->file("configs/validation.json"), task, sets.validation);
  if (!dir->exists("configs/test.json")) sim::save_configs(dir->file("configs/test.json"), task, sets.test);
  return sets;
}

TrainingEpisodes::TrainingEpisodes(sim::Task task, uint64_t seed, const sim::ConfigSets* sets)
    : task_(task), seed_(seed), sets_(sets) {}

TrainingEpisode TrainingEpisodes::at(uint64_t e) const {
  TrainingEpisode s;
  s.env_seed = derive_seed(seed_, Purpose::kEpisodeEnv, e);
  Pcg32 rng = derive_generator(seed_, Purpose::kEpisodeConfig, e);
  if (sets_ && !sets_->train.empty()) {
    s.index = rng.below(static_cast<uint32_t>(sets_->train.size()));
    s.config = sets_->train[static_cast<size_t>(s.index)];
    return s;
  }
  for (;;) {
    s.config = sim::sample_config(task_, e % 2 == 0, rng);
    bool seen = false;
    if (sets_)
      for (const auto* set : {&sets_->validation, &sets_->test})
        for (const sim::Config& v : *set) seen = seen || same_layout(v, s.config);
    if (!seen) return s;
  }
}

}  // namespace experiment
}  // namespace sf
