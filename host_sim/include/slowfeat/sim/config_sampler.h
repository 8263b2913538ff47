// Deterministic configuration sampler (SPEC section 2): nothing overlaps at start,
// start-goal >= 30 cm, the obstacle at least ConfigLimits::kObstacleEdgeGap from the table
// edges, and a chosen path_blocked state at the start (the tip disc swept along the
// straight start-goal segment hits the obstacle, or does not).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "slowfeat/core/rng.h"
#include "slowfeat/sim/config.h"

namespace sf {
namespace sim {

// One configuration with path_blocked(start) == `blocked`. Every draw comes from `rng`.
Config sample_config(Task task, bool blocked, Pcg32& rng);

// n configurations, alternately blocked (even indices) and free (odd indices), so exactly
// half (rounded up) are blocked.
std::vector<Config> sample_configs(Task task, size_t n, Pcg32& rng);

// A training set and disjoint validation and test sets ("previously unseen").
struct ConfigSets {
  std::vector<Config> train, validation, test;
};

// Train / validation / test come from three independent streams of Pcg32(seed); a sampled
// validation or test configuration that repeats the start, goal or obstacle pose of an
// earlier one is replaced, so the three sets share no configuration.
ConfigSets sample_config_sets(Task task, uint64_t seed, size_t n_train, size_t n_validation = 100,
                              size_t n_test = 100);

// path_blocked for a configuration's start state.
bool start_path_blocked(const Config& config);

}  // namespace sim
}  // namespace sf
