// Evaluator: one *result* of the protocol (SPEC section 6) = a policy run once on each of a
// set of configurations, with its own seed, under epsilon-greedy exploration; the result is
// the mean over the configurations of the percentage of the path covered towards the goal,
// 100 * (d_start - d_end) / d_start clipped to [0, 100] (100 when the goal is reached), with
// success rate, episode length and a "stuck" rate beside it, all split by whether the
// straight path was blocked at the start.
//
// Stuck (the loop symptom): an episode that is truncated and whose tip stays within
// kStuckRadius of where it was kStuckWindow steps before the end, for all of those last
// steps: it oscillates in a small cycle or pushes against the obstacle instead of making
// progress (a policy moving 2 cm per step leaves a 5 cm disc in three steps).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "slowfeat/experiment/policy.h"
#include "slowfeat/sim/config.h"

namespace sf {
namespace experiment {

constexpr int kStuckWindow = 50;
constexpr double kStuckRadius = 0.05;

struct EpisodeOutcome {
  bool blocked = false;   // path_blocked at the start
  bool reached = false;
  bool stuck = false;
  uint32_t steps = 0;
  double d_start = 0.0, d_end = 0.0;
  double path_pct = 0.0;
  double ret = 0.0;       // undiscounted return
};

// Means over one result's episodes; index 0 = all, 1 = blocked at start, 2 = free.
struct ResultSummary {
  uint64_t seed = 0;
  uint32_t count[3] = {};
  double path_pct[3] = {};
  double success_pct[3] = {};
  double length[3] = {};
  double stuck_pct[3] = {};
  double ret[3] = {};
};

// Runs every configuration once (lockstep, batches of policy.max_batch()). Configuration i
// uses the env seed derive_seed(result_seed, kEvalEpisode, 3i), the exploration generator
// derive_generator(result_seed, kEvalEpisode, 3i + 1) and, for the policy's own draws,
// derive_generator(result_seed, kEvalEpisode, 3i + 2).
std::vector<EpisodeOutcome> run_result(BatchPolicy& policy, const std::vector<sim::Config>& configs,
                                       uint64_t result_seed, float epsilon);
ResultSummary summarize(const std::vector<EpisodeOutcome>& outcomes, uint64_t result_seed);

}  // namespace experiment
}  // namespace sf
