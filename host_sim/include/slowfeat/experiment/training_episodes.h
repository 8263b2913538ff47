// TrainingEpisodes: which configuration and env seed training episode e plays, random access
// (a resumed run continues the same sequence), for the trainer and for collect.
//
//   with a training set (the secondary protocol's N):  a uniform draw from the set
//   without one (the primary task):                    a fresh configuration, alternately
//                                                      blocked and free at the start, never a
//                                                      layout of the validation or test set
//   env seed (distractor colours):                     derive_seed(seed, kEpisodeEnv, e)
//
// Not sim::EpisodeSource, which replays a fixed schedule for a Gym-style env (configs[e %
// size] or the sampler stream, seed + e) so that `slowfeat rollout` and Python envs agree:
// training draws every episode from the run seed's derived generators instead, so that no
// episode depends on how many draws the previous ones took.
#pragma once

#include <cstdint>

#include "slowfeat/experiment/run_dir.h"
#include "slowfeat/experiment/train_config.h"
#include "slowfeat/sim/config.h"
#include "slowfeat/sim/config_sampler.h"

namespace sf {
namespace experiment {

struct TrainingEpisode {
  sim::Config config;
  int64_t index = -1;  // in the training set; -1: a fresh configuration
  uint64_t env_seed = 0;
};

// The task's configuration sets of a run (train, validation, test: config_seed, configs,
// evaluation.*); with a run directory they are also saved as RUN_DIR/configs/*.json (once).
sim::ConfigSets config_sets_of(const TrainConfig& c, const RunDir* dir);

class TrainingEpisodes {
 public:
  // `sets` (may be null: no training set, nothing to avoid) must outlive this object.
  TrainingEpisodes(sim::Task task, uint64_t seed, const sim::ConfigSets* sets);
  TrainingEpisode at(uint64_t e) const;

 private:
  sim::Task task_;
  uint64_t seed_;
  const sim::ConfigSets* sets_;
};

}  // namespace experiment
}  // namespace sf
