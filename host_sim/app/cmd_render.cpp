// `slowfeat render`: sample frames, an episode strip (PNG) and an animation (GIF) for a task
// and configuration, with a random, toward-goal or no-op policy, so a person can look at
// what the agent sees.
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

#include "commands.h"
#include "slowfeat/host/files.h"
#include "slowfeat/host/png.h"
#include "slowfeat/sim/config_sampler.h"
#include "slowfeat/sim/env.h"
#include "slowfeat/sim/episode_writer.h"

namespace sf {
namespace app {
namespace {

struct RenderOptions {
  std::string task = "primary";
  std::string configs;
  size_t index = 0;
  uint64_t config_seed = 1;
  uint64_t seed = 0;
  std::string policy = "toward-goal";
  int steps = sim::kMaxSteps;
  int every = 1;
  int columns = 10;
  int scale = 4;
  std::string out;
};

// The action whose direction points most nearly at the goal (the scripted yardstick).
int toward_goal(const sim::Info& info) {
  const sim::Vec2 d = info.goal - info.tip;
  int best = sim::kNoOpAction;
  double best_dot = 0.0;
  for (int a = 0; a < 8; ++a) {
    const double dot = sim::dot(sim::action_direction(a), d);
    if (dot > best_dot) {
      best_dot = dot;
      best = a;
    }
  }
  return best;
}

void run(const RenderOptions& o) {
  sim::Task task;
  try {
    task = sim::parse_task(o.task, "--task");
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
  if (o.policy != "random" && o.policy != "toward-goal" && o.policy != "noop") {
    throw UsageError("--policy: unknown policy '" + o.policy + "' (random, toward-goal, noop)");
  }
  if (o.steps < 0 || o.steps > sim::kMaxSteps) throw UsageError("--steps: must be in 0..200");
  if (o.every < 1 || o.columns < 1 || o.scale < 1 || o.scale > 16) {
    throw UsageError("--every, --columns must be >= 1 and --scale in 1..16");
  }
  sim::Config config;
  if (!o.configs.empty()) {
    sim::Task file_task;
    const std::vector<sim::Config> all = sim::load_configs(o.configs, &file_task);
    if (file_task != task) {
      throw UsageError("--configs: " + o.configs + " holds " + sim::task_name(file_task) +
                       " configurations, --task is " + o.task);
    }
    if (o.index >= all.size()) {
      throw UsageError("--index: " + std::to_string(o.index) + " but " + o.configs + " holds " +
                       std::to_string(all.size()) + " configurations");
    }
    config = all[o.index];
  } else {
    Pcg32 rng(o.config_seed);
    config = sim::sample_configs(task, o.index + 1, rng)[o.index];
  }

  sim::Env env;
  Pcg32 policy_rng(o.seed, 7);
  std::vector<sim::Frame> frames;
  sim::ResetResult start = env.reset(config, o.seed);
  const sim::Frame first = start.obs;
  frames.push_back(start.obs);
  double ret = 0.0;
  int steps = 0;
  bool terminated = false, truncated = false;
  while (steps < o.steps && !env.done()) {
    int action = sim::kNoOpAction;
    if (o.policy == "random") action = static_cast<int>(policy_rng.below(sim::kNumActions));
    if (o.policy == "toward-goal") action = toward_goal(env.info());
    const sim::StepResult r = env.step(action);
    ++steps;
    ret += r.reward;
    terminated = r.terminated;
    truncated = r.truncated;
    if (steps % o.every == 0 || env.done()) frames.push_back(r.obs);
  }
  host::make_directories(o.out);
  sim::save_configs(o.out + "/config.json", task, {config});
  host::write_png_rgb(o.out + "/frame_first.png", first.data(), sim::kFrameSize, sim::kFrameSize);
  host::write_png_rgb(o.out + "/frame_first_x" + std::to_string(o.scale) + ".png",
                      host::upscale(first.data(), sim::kFrameSize, sim::kFrameSize, o.scale));
  host::write_png_rgb(o.out + "/frame_last.png", env.frame().data(), sim::kFrameSize, sim::kFrameSize);
  sim::write_episode_strip(o.out + "/episode.png", frames, o.columns, o.scale);
  sim::write_episode_gif(o.out + "/episode.gif", frames, o.scale, 10 * o.every);
  std::printf("render: %s, %d steps, return %.4f, %s; path_blocked at start %s; wrote %s/{config.json,"
              "frame_first.png,frame_last.png,episode.png,episode.gif}\n",
              sim::task_name(task), steps, ret,
              terminated ? "goal reached" : (truncated ? "truncated at 200" : "stopped"),
              sim::start_path_blocked(config) ? "yes" : "no", o.out.c_str());
}

}  // namespace

void add_render_command(CLI::App& app, ExitStatus&) {
  auto opts = std::make_shared<RenderOptions>();
  CLI::App* cmd = app.add_subcommand("render", "Render sample frames and an episode strip (PNG)");
  cmd->add_option("--task", opts->task, "primary | secondary")->capture_default_str();
  cmd->add_option("--configs", opts->configs, "configuration file (JSON); default: sample one");
  cmd->add_option("--index", opts->index, "which configuration of the file / sample")->capture_default_str();
  cmd->add_option("--config-seed", opts->config_seed, "sampler seed when no --configs")->capture_default_str();
  cmd->add_option("--seed", opts->seed, "episode seed (distractor colours, random policy)")->capture_default_str();
  cmd->add_option("--policy", opts->policy, "random | toward-goal | noop")->capture_default_str();
  cmd->add_option("--steps", opts->steps, "maximum steps (<= 200)")->capture_default_str();
  cmd->add_option("--every", opts->every, "put every k-th frame into the strip")->capture_default_str();
  cmd->add_option("--columns", opts->columns, "frames per strip row")->capture_default_str();
  cmd->add_option("--scale", opts->scale, "enlargement of the strip frames")->capture_default_str();
  cmd->add_option("--out", opts->out, "output directory")->required();
  cmd->callback([opts] { run(*opts); });
}

}  // namespace app
}  // namespace sf
