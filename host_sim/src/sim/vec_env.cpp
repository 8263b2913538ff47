#include "slowfeat/sim/vec_env.h"

#include <algorithm>
#include <stdexcept>
#include <string>
#include <utility>

#include "slowfeat/host/fp_mode.h"

namespace sf {
namespace sim {

VecBatch::VecBatch(size_t n)
    : frames(n * kFrameBytes),
      reward(n),
      terminated(n),
      truncated(n),
      episode(n),
      step(n),
      tip(2 * n),
      goal(2 * n),
      obstacle(2 * n),
      obstacle_angle(n),
      joints(6 * n),
      d_tip_goal(n),
      d_tip_obstacle(n),
      clearance(n),
      path_blocked(n),
      distractors(2 * kNumDistractors * n) {}

VecEnv::VecEnv(size_t n, EpisodeSource source, nn::ParallelFor* parallel)
    : source_(std::move(source)), parallel_(parallel), batch_(n), pending_(n), starts_(n), ended_(n) {
  if (n == 0) throw std::invalid_argument("VecEnv: the number of environments must be at least 1");
  envs_.reserve(n);
  for (size_t i = 0; i < n; ++i) envs_.push_back(std::make_unique<Env>());
  const size_t workers = parallel_ ? std::max<uint32_t>(parallel_->workers(), 1) : 1;
  errors_.resize(std::min(workers, n));
}

VecEnv::~VecEnv() = default;

void VecEnv::reset() {
  ready_ = false;
  for (size_t i = 0; i < envs_.size(); ++i) {
    pending_[i] = source_.next();
    starts_[i] = 1;
  }
  run_all();
  ready_ = true;
}

void VecEnv::reset(uint64_t seed) {
  source_.restart(seed);
  reset();
}

void VecEnv::step(const int* actions) {
  if (!ready_) throw std::logic_error("VecEnv::step: call reset() first (before the first step or after a failed one)");
  for (size_t i = 0; i < envs_.size(); ++i) {
    if (actions[i] < 0 || actions[i] >= kNumActions)
      throw std::invalid_argument("VecEnv::step: action " + std::to_string(actions[i]) + " of environment " +
                                  std::to_string(i) + " outside 0..8");
  }
  for (size_t i = 0; i < envs_.size(); ++i) {
    starts_[i] = ended_[i];
    if (starts_[i]) pending_[i] = source_.next();
  }
  actions_ = actions;
  ready_ = false;
  run_all();
  ready_ = true;
}

void VecEnv::record(size_t i, const Frame& obs, double reward, bool terminated, bool truncated, const Info& info) {
  VecBatch& b = batch_;
  std::copy(obs.begin(), obs.end(), b.frames.begin() + static_cast<std::ptrdiff_t>(i * kFrameBytes));
  b.reward[i] = reward;
  b.terminated[i] = terminated ? 1 : 0;
  b.truncated[i] = truncated ? 1 : 0;
  b.step[i] = info.step;
  b.tip[2 * i] = info.tip.x;
  b.tip[2 * i + 1] = info.tip.y;
  b.goal[2 * i] = info.goal.x;
  b.goal[2 * i + 1] = info.goal.y;
  b.obstacle[2 * i] = info.obstacle.x;
  b.obstacle[2 * i + 1] = info.obstacle.y;
  b.obstacle_angle[i] = info.obstacle_angle;
  std::copy(info.joints.begin(), info.joints.end(), b.joints.begin() + static_cast<std::ptrdiff_t>(6 * i));
  b.d_tip_goal[i] = info.d_tip_goal;
  b.d_tip_obstacle[i] = info.d_tip_obstacle;
  b.clearance[i] = info.clearance;
  b.path_blocked[i] = info.path_blocked ? 1 : 0;
  for (size_t k = 0; k < static_cast<size_t>(kNumDistractors); ++k) {
    b.distractors[(i * kNumDistractors + k) * 2] = info.distractors[k].x;
    b.distractors[(i * kNumDistractors + k) * 2 + 1] = info.distractors[k].y;
  }
}

void VecEnv::run_block(void* context, uint32_t block) {
  VecEnv& self = *static_cast<VecEnv*>(context);
  const size_t n = self.envs_.size(), blocks = self.errors_.size();
  const size_t begin = n * block / blocks, end = n * (block + 1) / blocks;
  const host::ScopedFpMode mode(self.fp_mode_);
  try {
    for (size_t i = begin; i < end; ++i) {
      Env& env = *self.envs_[i];
      if (self.starts_[i]) {
        const Episode& e = self.pending_[i];
        const ResetResult r = env.reset(e.config, e.seed);
        self.record(i, r.obs, 0.0, false, false, r.info);
        self.batch_.episode[i] = static_cast<int64_t>(e.index);
        self.ended_[i] = 0;
      } else {
        const StepResult r = env.step(self.actions_[i]);
        self.record(i, r.obs, r.reward, r.terminated, r.truncated, r.info);
        self.ended_[i] = env.done() ? 1 : 0;
      }
    }
  } catch (...) {
    self.errors_[block] = std::current_exception();
  }
}

void VecEnv::run_all() {
  fp_mode_ = host::fp_mode();
  std::fill(errors_.begin(), errors_.end(), nullptr);
  const uint32_t blocks = static_cast<uint32_t>(errors_.size());
  if (parallel_ && blocks > 1) {
    parallel_->run(&VecEnv::run_block, this, blocks);
  } else {
    for (uint32_t b = 0; b < blocks; ++b) run_block(this, b);
  }
  for (const std::exception_ptr& e : errors_)
    if (e) std::rethrow_exception(e);
}

}  // namespace sim
}  // namespace sf
