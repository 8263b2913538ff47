// EpisodeSource: which configuration and which seed each episode of an environment plays, in
// one place, so that a single Env, a VecEnv and `slowfeat rollout` agree episode by episode.
//
//   with a list of configurations:  episode e plays configs[e % size]
//   without one:                    episode e plays a fresh configuration, the e-th of the
//                                   sampler stream Pcg32(seed): sample_configs(task, e + 1,
//                                   rng)[e] (alternately blocked and free, like the sampler)
//   in both cases its seed (the distractor colour stream of Env::reset) is seed + e, which is
//   what `slowfeat rollout --seed` gives episode e.
#pragma once

#include <cstdint>
#include <vector>

#include "slowfeat/core/rng.h"
#include "slowfeat/sim/config.h"

namespace sf {
namespace sim {

struct Episode {
  Config config;
  uint64_t seed = 0;   // Env::reset seed
  uint64_t index = 0;  // e, counted from the last restart
};

class EpisodeSource {
 public:
  // An empty `configs` list means fresh sampled configurations. Every configuration must be
  // valid and of `task` (std::invalid_argument naming "configs[i]" otherwise).
  EpisodeSource(Task task, std::vector<Config> configs, uint64_t seed);

  // The next episode (index 0, 1, 2, ... since construction or the last restart()).
  Episode next();
  // Starts again at episode 0 with `seed` (the sampler stream restarts too).
  void restart(uint64_t seed);

  Task task() const { return task_; }
  const std::vector<Config>& configs() const { return configs_; }  // empty: sampled
  uint64_t seed() const { return seed_; }
  uint64_t next_index() const { return next_; }

 private:
  Task task_;
  std::vector<Config> configs_;
  uint64_t seed_;
  uint64_t next_ = 0;
  Pcg32 sampler_;
};

}  // namespace sim
}  // namespace sf
