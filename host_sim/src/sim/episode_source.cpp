#include "slowfeat/sim/episode_source.h"

#include <stdexcept>
#include <string>
#include <utility>

#include "slowfeat/sim/config_sampler.h"

namespace sf {
namespace sim {

EpisodeSource::EpisodeSource(Task task, std::vector<Config> configs, uint64_t seed)
    : task_(task), configs_(std::move(configs)), seed_(seed), sampler_(seed) {
  for (size_t i = 0; i < configs_.size(); ++i) {
    const std::string what = "configs[" + std::to_string(i) + "]";
    if (configs_[i].task != task_)
      throw std::invalid_argument(what + ".task: " + task_name(configs_[i].task) + " configuration for a " +
                                  task_name(task_) + " environment");
    validate_config(configs_[i], what);
  }
}

Episode EpisodeSource::next() {
  Episode e;
  e.index = next_++;
  e.seed = seed_ + e.index;
  // sample_configs() alternates blocked (even) and free (odd) draws from one stream.
  e.config = configs_.empty() ? sample_config(task_, e.index % 2 == 0, sampler_)
                              : configs_[static_cast<size_t>(e.index % configs_.size())];
  return e;
}

void EpisodeSource::restart(uint64_t seed) {
  seed_ = seed;
  next_ = 0;
  sampler_ = Pcg32(seed);
}

}  // namespace sim
}  // namespace sf
