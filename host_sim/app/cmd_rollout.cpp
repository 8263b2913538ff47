// `slowfeat rollout`: replays given action sequences on given configurations and writes
// everything the twin produced as .npy, so that the twin can be checked from outside.
//
// actions.npy: integer array (N, T) for N configurations (or (T,) for one): values 0..8,
// and -1 as padding after the end of a shorter episode. Every row is replayed until its
// episode terminates, is truncated at 200 steps, or the row runs out; entries after the end
// of an episode must be -1. Episode i runs with seed (--seed + i).
//
// Output, one entry per frame (the reset frame of each episode, then one per step):
//   frames.npy (F, 64, 64, 3) uint8; episode.npy, step.npy, action.npy (int32, -1 at reset);
//   reward.npy (float64, 0 at reset); terminated.npy, truncated.npy, path_blocked.npy (bool);
//   tip.npy, goal.npy, obstacle.npy, distractors.npy (F, 3, 2) (float64, m);
//   obstacle_angle.npy, d_tip_goal.npy, d_tip_obstacle.npy, clearance.npy (float64);
//   joints.npy (F, 6) float64 (rad).
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

#include "commands.h"
#include "slowfeat/host/files.h"
#include "slowfeat/host/npy.h"
#include "slowfeat/sim/config_files.h"
#include "slowfeat/sim/env.h"

namespace sf {
namespace app {
namespace {

struct RolloutOptions {
  std::string task;
  std::string configs;
  std::string actions;
  std::string out;
  uint64_t seed = 0;
};

struct Record {
  std::vector<uint8_t> frames;
  std::vector<int32_t> episode, step, action;
  std::vector<double> reward, tip, goal, obstacle, distractors, obstacle_angle, d_tip_goal,
      d_tip_obstacle, clearance, joints;
  std::vector<uint8_t> terminated, truncated, path_blocked;

  static void push(std::vector<double>* v, sim::Vec2 p) {
    v->push_back(p.x);
    v->push_back(p.y);
  }

  void add(int32_t ep, int32_t a, double r, bool term, bool trunc, const sim::Frame& f,
           const sim::Info& info) {
    frames.insert(frames.end(), f.begin(), f.end());
    episode.push_back(ep);
    step.push_back(info.step);
    action.push_back(a);
    reward.push_back(r);
    terminated.push_back(term ? 1 : 0);
    truncated.push_back(trunc ? 1 : 0);
    path_blocked.push_back(info.path_blocked ? 1 : 0);
    push(&tip, info.tip);
    push(&goal, info.goal);
    push(&obstacle, info.obstacle);
    for (const sim::Vec2& p : info.distractors) push(&distractors, p);
    obstacle_angle.push_back(info.obstacle_angle);
    d_tip_goal.push_back(info.d_tip_goal);
    d_tip_obstacle.push_back(info.d_tip_obstacle);
    clearance.push_back(info.clearance);
    joints.insert(joints.end(), info.joints.begin(), info.joints.end());
  }
};

void run(const RolloutOptions& o) {
  sim::Task task;
  try {
    task = sim::parse_task(o.task, "--task");
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
  sim::Task file_task;
  const std::vector<sim::Config> configs = sim::load_configs(o.configs, &file_task);
  if (file_task != task) {
    throw UsageError("--configs: " + o.configs + " holds " + sim::task_name(file_task) +
                     " configurations, --task is " + o.task);
  }
  if (configs.empty()) throw std::runtime_error(o.configs + ": no configurations");
  const host::NpyArray actions = host::read_npy(o.actions);
  size_t rows = 0, cols = 0;
  if (actions.shape.size() == 2) {
    rows = actions.shape[0];
    cols = actions.shape[1];
  } else if (actions.shape.size() == 1) {
    rows = 1;
    cols = actions.shape[0];
  } else {
    throw std::runtime_error(o.actions + ": expected shape (N, T) or (T,)");
  }
  if (rows != configs.size()) {
    throw std::runtime_error(o.actions + ": " + std::to_string(rows) + " action rows for " +
                             std::to_string(configs.size()) + " configurations in " + o.configs);
  }
  if (actions.descr.find('f') != std::string::npos || actions.descr == "|b1") {
    throw std::runtime_error(o.actions + ": actions must be integers, not " + actions.descr);
  }
  const std::vector<double> a = actions.to_double(o.actions);
  for (size_t i = 0; i < a.size(); ++i) {
    if (!(a[i] >= -1 && a[i] <= 8) || a[i] != std::floor(a[i])) {
      throw std::runtime_error(o.actions + ": entry [" + std::to_string(i / cols) + ", " +
                               std::to_string(i % cols) + "] = " + std::to_string(a[i]) +
                               " is not an action 0..8 or the padding -1");
    }
  }

  // Replay everything in memory first: bad input fails before any file is written.
  Record rec;
  sim::Env env;
  for (size_t ep = 0; ep < rows; ++ep) {
    const sim::ResetResult start = env.reset(configs[ep], o.seed + ep);
    rec.add(static_cast<int32_t>(ep), -1, 0.0, false, false, start.obs, start.info);
    for (size_t t = 0; t < cols; ++t) {
      const int action = static_cast<int>(a[ep * cols + t]);
      if (env.done() || action == -1) {
        for (size_t rest = t; rest < cols; ++rest) {
          if (a[ep * cols + rest] != -1) {
            throw std::runtime_error(o.actions + ": entry [" + std::to_string(ep) + ", " +
                                     std::to_string(rest) + "] follows the end of the episode (" +
                                     (env.done() ? "it ended" : "padding -1 came first") +
                                     "): expected -1");
          }
        }
        break;
      }
      const sim::StepResult r = env.step(action);
      rec.add(static_cast<int32_t>(ep), action, r.reward, r.terminated, r.truncated, r.obs, r.info);
    }
  }

  const size_t f = rec.episode.size();
  const std::string& d = o.out;
  host::make_directories(d);
  using host::write_npy;
  write_npy<uint8_t>(d + "/frames.npy", {f, 64, 64, 3}, rec.frames.data());
  write_npy<int32_t>(d + "/episode.npy", {f}, rec.episode.data());
  write_npy<int32_t>(d + "/step.npy", {f}, rec.step.data());
  write_npy<int32_t>(d + "/action.npy", {f}, rec.action.data());
  write_npy<double>(d + "/reward.npy", {f}, rec.reward.data());
  write_npy(d + "/terminated.npy", "|b1", {f}, rec.terminated.data(), f);
  write_npy(d + "/truncated.npy", "|b1", {f}, rec.truncated.data(), f);
  write_npy(d + "/path_blocked.npy", "|b1", {f}, rec.path_blocked.data(), f);
  write_npy<double>(d + "/tip.npy", {f, 2}, rec.tip.data());
  write_npy<double>(d + "/goal.npy", {f, 2}, rec.goal.data());
  write_npy<double>(d + "/obstacle.npy", {f, 2}, rec.obstacle.data());
  write_npy<double>(d + "/distractors.npy", {f, 3, 2}, rec.distractors.data());
  write_npy<double>(d + "/obstacle_angle.npy", {f}, rec.obstacle_angle.data());
  write_npy<double>(d + "/d_tip_goal.npy", {f}, rec.d_tip_goal.data());
  write_npy<double>(d + "/d_tip_obstacle.npy", {f}, rec.d_tip_obstacle.data());
  write_npy<double>(d + "/clearance.npy", {f}, rec.clearance.data());
  write_npy<double>(d + "/joints.npy", {f, 6}, rec.joints.data());
  std::printf("rollout: %zu episodes, %zu frames written to %s\n", rows, f, d.c_str());
}

}  // namespace

void add_rollout_command(CLI::App& app, ExitStatus&) {
  auto opts = std::make_shared<RolloutOptions>();
  CLI::App* cmd = app.add_subcommand("rollout", "Replay action sequences on configurations, write .npy");
  cmd->add_option("--task", opts->task, "primary | secondary")->required();
  cmd->add_option("--configs", opts->configs, "configuration file (JSON)")->required();
  cmd->add_option("--actions", opts->actions, "actions .npy, integer (N, T), -1 = padding")->required();
  cmd->add_option("--out", opts->out, "output directory")->required();
  cmd->add_option("--seed", opts->seed, "seed of episode 0 (episode i uses seed + i)")->capture_default_str();
  cmd->callback([opts] { run(*opts); });
}

}  // namespace app
}  // namespace sf
