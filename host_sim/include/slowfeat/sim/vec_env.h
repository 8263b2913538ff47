// VecEnv: n twins stepped as one, every output in one batched array per quantity (structure
// of arrays), so that the Python module hands them to numpy without copying and a learner
// reads a whole batch at once.
//
// Episodes come from one EpisodeSource, taken in environment order whenever environments
// need a new one (all n at reset, in index order; during a step, the ones whose episode
// ended, in index order). The VecEnv's episode e is therefore the single Env's episode e of
// the same source: same configuration, same seed, same frames.
//
// Autoreset, Gymnasium's "next step" mode: step() on an environment whose episode ended in
// the previous step starts its next episode instead of moving the tip: its action is ignored,
// its outputs are the new episode's first frame and info, reward 0, terminated and truncated
// false.
//
// With an nn::ParallelFor (host::ThreadPool) the environments are split into contiguous
// blocks, one per worker. Each environment is stepped by exactly one worker, always in the
// caller's floating-point mode, so results do not depend on the number of workers.
#pragma once

#include <cstddef>
#include <cstdint>
#include <exception>
#include <memory>
#include <vector>

#include "slowfeat/nn/parallel.h"
#include "slowfeat/sim/env.h"
#include "slowfeat/sim/episode_source.h"

namespace sf {
namespace sim {

// Outputs of the last reset or step, environment i at row i. Allocated once.
struct VecBatch {
  std::vector<uint8_t> frames;          // n x 64 x 64 x 3
  std::vector<double> reward;           // n
  std::vector<uint8_t> terminated;      // n, 0/1
  std::vector<uint8_t> truncated;       // n, 0/1
  std::vector<int64_t> episode;         // n: EpisodeSource index of the episode being played
  std::vector<int32_t> step;            // n: steps taken in that episode
  std::vector<double> tip;              // n x 2 (m)
  std::vector<double> goal;             // n x 2
  std::vector<double> obstacle;         // n x 2, area centroid
  std::vector<double> obstacle_angle;   // n (rad)
  std::vector<double> joints;           // n x 6 (rad)
  std::vector<double> d_tip_goal;       // n (m)
  std::vector<double> d_tip_obstacle;   // n (m)
  std::vector<double> clearance;        // n (m)
  std::vector<uint8_t> path_blocked;    // n, 0/1
  std::vector<double> distractors;      // n x 3 x 2 (m)

  explicit VecBatch(size_t n);
};

class VecEnv {
 public:
  // `parallel` (may be null: serial) must outlive the VecEnv.
  VecEnv(size_t n, EpisodeSource source, nn::ParallelFor* parallel = nullptr);
  ~VecEnv();
  VecEnv(const VecEnv&) = delete;
  VecEnv& operator=(const VecEnv&) = delete;

  // Every environment starts the source's next episode.
  void reset();
  // The source restarts at episode 0 with `seed`, then reset().
  void reset(uint64_t seed);
  // n actions in 0..8 (std::invalid_argument naming the index otherwise; nothing moves).
  // std::logic_error before the first reset, or after a step that failed (reset again).
  void step(const int* actions);

  size_t size() const { return envs_.size(); }
  const VecBatch& batch() const { return batch_; }
  const Env& env(size_t i) const { return *envs_[i]; }
  const EpisodeSource& source() const { return source_; }

 private:
  static void run_block(void* context, uint32_t block);
  void run_all();
  void record(size_t i, const Frame& obs, double reward, bool terminated, bool truncated, const Info& info);

  std::vector<std::unique_ptr<Env>> envs_;
  EpisodeSource source_;
  nn::ParallelFor* parallel_;
  VecBatch batch_;
  std::vector<Episode> pending_;        // the episode environment i starts at the next run
  std::vector<uint8_t> starts_;         // 1: environment i resets at the next run, 0: steps
  std::vector<uint8_t> ended_;          // 1: environment i's episode ended at the last run
  std::vector<std::exception_ptr> errors_;  // one per block of environments (one block per worker)
  const int* actions_ = nullptr;
  uint32_t fp_mode_ = 0;
  bool ready_ = false;
};

}  // namespace sim
}  // namespace sf
