// `slowfeat render`: sample frames, an episode strip (PNG) and an animation (GIF) for a task
// and configuration, played by a reference policy (random, toward-goal, noop) or a learned one
// (a run directory's best checkpoint, or a model file), so a person can look at what the agent
// sees and does.
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

#include "commands.h"
#include "slowfeat/experiment/episode_player.h"
#include "slowfeat/host/files.h"
#include "slowfeat/host/png.h"
#include "slowfeat/sim/config_files.h"
#include "slowfeat/sim/config_sampler.h"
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
  float epsilon = -1.0f;  // < 0: the policy's own (a run's evaluation epsilon, 0.05 for a model file, 0 otherwise)
  int steps = sim::kMaxSteps;
  int every = 1;
  int columns = 10;
  int scale = 4;
  std::string out;
};

void run(const RenderOptions& o) {
  sim::Task task;
  try {
    task = sim::parse_task(o.task, "--task");
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
  experiment::PlayablePolicy policy;
  try {
    policy = experiment::load_playable_policy(o.policy, o.epsilon < 0.0f ? 0.05f : o.epsilon);
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("--policy: ") + e.what());
  }
  if (o.epsilon >= 0.0f) policy.epsilon = o.epsilon;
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

  // The random policy's draws keep the stream they always had (Pcg32(seed, 7)); exploration
  // (learned policies: the run's evaluation epsilon) draws from its own.
  const experiment::PlayedEpisode ep =
      experiment::play_episode(*policy.policy, config, o.seed, policy.epsilon, Pcg32(o.seed, 11), Pcg32(o.seed, 7), o.steps);
  std::vector<sim::Frame> frames;
  const int steps = static_cast<int>(ep.actions.size());
  for (int t = 0; t <= steps; ++t)
    if (t == 0 || t % o.every == 0 || t == steps) frames.push_back(ep.frames[t]);
  const sim::Frame& first = ep.frames.front();
  host::make_directories(o.out);
  sim::save_configs(o.out + "/config.json", task, {config});
  host::write_png_rgb(o.out + "/frame_first.png", first.data(), sim::kFrameSize, sim::kFrameSize);
  host::write_png_rgb(o.out + "/frame_first_x" + std::to_string(o.scale) + ".png",
                      host::upscale(first.data(), sim::kFrameSize, sim::kFrameSize, o.scale));
  host::write_png_rgb(o.out + "/frame_last.png", ep.frames.back().data(), sim::kFrameSize, sim::kFrameSize);
  sim::write_episode_strip(o.out + "/episode.png", frames, o.columns, o.scale);
  sim::write_episode_gif(o.out + "/episode.gif", frames, o.scale, 10 * o.every);
  std::printf("render: %s, policy %s (epsilon %.2f), %d steps, return %.4f, %s, %.1f %% of the path; path_blocked at "
              "start %s; wrote %s/{config.json,frame_first.png,frame_last.png,episode.png,episode.gif}\n",
              sim::task_name(task), policy.description.c_str(), static_cast<double>(policy.epsilon), steps, ep.ret,
              ep.terminated ? "goal reached" : (ep.truncated ? "truncated at 200" : "stopped"), ep.path_pct(),
              ep.blocked_at_start ? "yes" : "no", o.out.c_str());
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
  cmd->add_option("--policy", opts->policy,
                  "random | toward-goal | noop | RUN_DIR (its best checkpoint) | MODEL file (a checkpoint or models/...)")
      ->capture_default_str();
  cmd->add_option("--epsilon", opts->epsilon,
                  "exploration (default: a run's evaluation epsilon, 0.05 for a model file, 0 for reference policies)")
      ->check(CLI::Range(0.0f, 1.0f));
  cmd->add_option("--steps", opts->steps, "maximum steps (<= 200)")->capture_default_str();
  cmd->add_option("--every", opts->every, "put every k-th frame into the strip")->capture_default_str();
  cmd->add_option("--columns", opts->columns, "frames per strip row")->capture_default_str();
  cmd->add_option("--scale", opts->scale, "enlargement of the strip frames")->capture_default_str();
  cmd->add_option("--out", opts->out, "output directory")->required();
  cmd->callback([opts] { run(*opts); });
}

}  // namespace app
}  // namespace sf
