// Collect: the activation dataset of SPEC section 4. The frozen source policy (epsilon 0.05)
// runs episodes on fresh configurations of its task; every decision records the source
// network's 512-d post-ReLU hidden activation and the high-level features of the same frame
// (joints 1-6, D(tip, goal), D(tip, obstacle), path_blocked, tip / goal / obstacle), kept per
// episode (episode boundaries matter to SFA's time derivative).
//
// Output (RUN_DIR/ of stage "collect"), one row per decision, episodes contiguous:
//   hidden.npy (T, 512) f32, lengths.npy (E,) i64, episode.npy / step.npy / action.npy (T,) i32,
//   joints.npy (T, 6) f64, d_tip_goal.npy / d_tip_obstacle.npy / obstacle_angle.npy (T,) f64,
//   path_blocked.npy (T,) bool, tip.npy / goal.npy / obstacle.npy (T, 2) f64,
//   reached.npy (E,) bool, collect.json (sizes, success rate, source checkpoint).
#pragma once

#include <cstdint>
#include <string>

#include "slowfeat/experiment/run_dir.h"
#include "slowfeat/host/progress.h"

namespace sf {
namespace experiment {

struct CollectSettings {
  std::string source;         // source run directory (its best checkpoint) or model file
  std::string task = "primary";
  uint32_t episodes = 100;    // SPEC section 4
  float epsilon = 0.05f;
  uint64_t seed = 1;          // configurations and exploration
  uint32_t batch = 100;       // episodes run in lockstep
};

struct CollectSummary {
  uint64_t rows = 0;
  uint32_t episodes = 0;
  double success_pct = 0.0;
  bool already_complete = false;
};

// Writes the dataset into `out` (created; refused if it holds another job).
CollectSummary collect(const CollectSettings& settings, RunDir& out, host::ProgressLine* progress = nullptr);

}  // namespace experiment
}  // namespace sf
