// Seeds: every generator of an experiment derived from one seed, by purpose and index, in
// one place. Derivation is stateless (a hash of seed, purpose and index), so the seed of
// episode 1234 or of test result 7 never depends on how many draws came before: a resumed
// run and an uninterrupted one see the same configurations and distractor colours.
#pragma once

#include <cstdint>

#include "slowfeat/core/rng.h"

namespace sf {
namespace experiment {

enum class Purpose : uint64_t {
  kWeights = 1,        // initial network weights
  kAgent = 2,          // exploration and replay sampling (the learner's generator)
  kEpisodeConfig = 3,  // a fresh configuration, or the pick from the fixed set, per episode
  kEpisodeEnv = 4,     // the env reset seed (distractor colour stream) per episode
  kValidation = 5,     // evaluation result seeds on the validation set
  kTest = 6,           // evaluation result seeds on the test set
  kEvalEpisode = 7,    // per-configuration stream inside one evaluation result
  kActing = 8,         // exploration of the controller mode (its replay sampling is kAgent)
};

// splitmix64-style mix of (seed, purpose, index).
uint64_t derive_seed(uint64_t seed, Purpose purpose, uint64_t index = 0);
inline Pcg32 derive_generator(uint64_t seed, Purpose purpose, uint64_t index = 0) {
  return Pcg32(derive_seed(seed, purpose, index), static_cast<uint64_t>(purpose));
}

}  // namespace experiment
}  // namespace sf
