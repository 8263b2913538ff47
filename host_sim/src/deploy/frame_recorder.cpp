#include "slowfeat/deploy/frame_recorder.h"

#include <cmath>
#include <stdexcept>

#include "slowfeat/core/rng.h"
#include "slowfeat/host/files.h"
#include "slowfeat/host/npy.h"
#include "slowfeat/sim/config_sampler.h"
#include "slowfeat/sim/env.h"

namespace sf {
namespace deploy {


RecordedFrames record_frames(const RecordOptions& o) {
  if (o.tasks.empty() || o.frames_per_task == 0) throw std::runtime_error("record: no tasks or no frames asked for");
  if (!(o.random_fraction >= 0.0 && o.random_fraction <= 1.0))
    throw std::runtime_error("record: the random-action fraction must be in [0, 1]");
  RecordedFrames r;
  r.frames.frame_bytes = sim::kFrameBytes;
  r.frames.data.reserve(o.tasks.size() * o.frames_per_task * sim::kFrameBytes);
  sim::Env env;
  int32_t episode = 0;
  for (size_t t = 0; t < o.tasks.size(); ++t) {
    const sim::Task task = o.tasks[t];
    Pcg32 config_rng(o.seed, 2 * t + 1), policy_rng(o.seed, 2 * t + 2);
    size_t kept = 0;
    while (kept < o.frames_per_task) {
      const sim::Config config = sim::sample_configs(task, 1 + static_cast<size_t>(config_rng.below(2)), config_rng).back();
      const sim::ResetResult start = env.reset(config, o.seed + static_cast<uint64_t>(episode));
      const size_t first = kept;
      auto keep = [&](const sim::Frame& f, int action, double reward, bool term, bool trunc) {
        r.frames.data.insert(r.frames.data.end(), f.begin(), f.end());
        r.task.push_back(static_cast<int32_t>(task == sim::Task::kPrimary ? 0 : 1));
        r.episode.push_back(episode);
        r.action.push_back(action);
        r.reward.push_back(reward);
        r.terminated.push_back(term ? 1 : 0);
        r.truncated.push_back(trunc ? 1 : 0);
        ++kept;
      };
      keep(start.obs, -1, 0.0, false, false);
      for (int s = 0; s < o.max_episode_steps && !env.done() && kept < o.frames_per_task; ++s) {
        const int a = policy_rng.uniform_double() < o.random_fraction ? static_cast<int>(policy_rng.below(sim::kNumActions))
                                                                       : sim::toward_goal_action(env.info().tip, env.info().goal);
        const sim::StepResult step = env.step(a);
        keep(step.obs, a, step.reward, step.terminated, step.truncated);
      }
      r.lengths.push_back(static_cast<int32_t>(kept - first));
      ++episode;
    }
  }
  r.frames.count = r.task.size();
  return r;
}

void write_recorded_frames(const RecordedFrames& r, const std::string& dir) {
  const size_t n = r.frames.count;
  host::make_directories(dir);
  host::write_npy<uint8_t>(dir + "/frames.npy", {n, 64, 64, 3}, r.frames.data.data());
  host::write_npy<int32_t>(dir + "/task.npy", {n}, r.task.data());
  host::write_npy<int32_t>(dir + "/episode.npy", {n}, r.episode.data());
  host::write_npy<int32_t>(dir + "/action.npy", {n}, r.action.data());
  host::write_npy<double>(dir + "/reward.npy", {n}, r.reward.data());
  host::write_npy(dir + "/terminated.npy", "|b1", {n}, r.terminated.data(), n);
  host::write_npy(dir + "/truncated.npy", "|b1", {n}, r.truncated.data(), n);
  host::write_npy<int32_t>(dir + "/lengths.npy", {r.lengths.size()}, r.lengths.data());
}

}  // namespace deploy
}  // namespace sf
