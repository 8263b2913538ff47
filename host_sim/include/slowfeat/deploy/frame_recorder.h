// Recorded frames of the twin for calibration and for int8-vs-float checks: episodes of both
// tasks on freshly sampled configurations, driven by a seeded mix of a goal-seeking move and
// uniform random actions (so frames show the tip approaching goals, grazing obstacles and
// wandering), every frame kept. Deterministic for a seed.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "slowfeat/deploy/quant_policy.h"
#include "slowfeat/sim/task.h"

namespace sf {
namespace deploy {

struct RecordOptions {
  std::vector<sim::Task> tasks{sim::Task::kPrimary, sim::Task::kSecondary};
  size_t frames_per_task = 1024;
  uint64_t seed = 1;
  double random_fraction = 0.3;  // probability of a uniform random action at each step
  int max_episode_steps = 120;   // episodes end earlier when the goal is reached
};

// Per frame, as `slowfeat rollout` writes them: the step that led to the frame (action -1,
// reward 0 at a reset), and per episode its frame count (for `slowfeat features fit --lengths`).
struct RecordedFrames {
  Frames frames;
  std::vector<int32_t> task;        // 0 primary, 1 secondary
  std::vector<int32_t> episode;     // running episode index
  std::vector<int32_t> action;
  std::vector<double> reward;
  std::vector<uint8_t> terminated;  // the goal was reached by this step
  std::vector<uint8_t> truncated;   // the 200-step limit
  std::vector<int32_t> lengths;     // frames per episode
};

RecordedFrames record_frames(const RecordOptions& o);

// Writes DIR/{frames,task,episode,action,reward,terminated,truncated,lengths}.npy (creating
// DIR), the layout of `slowfeat quant record`.
void write_recorded_frames(const RecordedFrames& r, const std::string& dir);

}  // namespace deploy
}  // namespace sf
