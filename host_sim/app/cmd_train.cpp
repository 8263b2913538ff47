// `slowfeat train`: the training stage (experiment/trainer.h) on the command line.
//   slowfeat train --task primary|secondary --out RUN_DIR [--episodes 2000] [--configs N | --fresh]
//                  [--seed S] [--config run.json] [--threads 1|2] [--checkpoint-every K]
//                  [--resume-every R] [--transfer none|full|pca|sfa|incsfa|controller --source SOURCE_RUN
//                  [--projection DIR]] [--set key=value ...] [--list-settings]
// Settings resolve as: defaults <- --config file <- flags <- --set. Running the same command
// again on RUN_DIR resumes it (or says it is complete); a RUN_DIR holding another
// configuration is refused with the differing keys. SIGINT / SIGTERM finish the running
// episode, save a resume state and exit with 130 / 143.
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "commands.h"
#include "signals.h"
#include "slowfeat/controller/controller_run.h"
#include "slowfeat/experiment/trainer.h"
#include "slowfeat/host/files.h"

namespace sf {
namespace app {
namespace {

struct TrainOptions {
  std::string task, out, episodes, configs, seed, config_file, threads, checkpoint_every, resume_every;
  std::string transfer, source, projection;
  bool fresh = false;
  bool list = false;
  std::vector<std::string> sets;
};

void run(const TrainOptions& o, ExitStatus& exit) {
  experiment::TrainConfig config;
  experiment::Settings s = experiment::settings_of(config);
  if (o.list) {
    std::printf("settings of `slowfeat train` (keys of run.json, --config and --set; defaults shown):\n%s",
                s.describe().c_str());
    return;
  }
  if (o.out.empty()) throw UsageError("--out RUN_DIR is required");
  bool configs_given = false;
  try {
    if (!o.config_file.empty()) {
      const nlohmann::json j = read_config_file(o.config_file);
      // A run directory's run.json can be given too: its settings are under "config".
      const nlohmann::json& settings = j.contains("format") && j.contains("config") ? j["config"] : j;
      s.apply(settings, o.config_file);
      configs_given = settings.contains("configs");
    }
    auto flag = [&](const std::string& value, const char* key, const char* name) {
      if (!value.empty()) s.apply_assignment(std::string(key) + "=" + value, name);
    };
    flag(o.task, "task", "--task");
    flag(o.episodes, "episodes", "--episodes");
    flag(o.seed, "seed", "--seed");
    flag(o.threads, "threads", "--threads");
    flag(o.checkpoint_every, "checkpoint_every", "--checkpoint-every");
    flag(o.resume_every, "resume_every", "--resume-every");
    flag(o.transfer, "transfer.mode", "--transfer");
    if (!o.source.empty()) config.transfer.source = o.source;
    if (!o.projection.empty()) config.transfer.projection = o.projection;
    if (!o.configs.empty() && o.fresh) throw UsageError("--configs and --fresh exclude each other");
    if (!o.configs.empty()) {
      flag(o.configs, "configs", "--configs");
      if (config.configs == 0) throw UsageError("--configs must be at least 1 (use --fresh for a fresh configuration every episode)");
    }
    if (o.fresh) config.configs = 0;
    configs_given = configs_given || o.fresh || !o.configs.empty();
    for (const std::string& a : o.sets) {
      s.apply_assignment(a, "--set");
      configs_given = configs_given || a.rfind("configs=", 0) == 0;
    }
    experiment::validate(config, "settings");
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
  if (o.task.empty() && o.config_file.empty()) throw UsageError("--task primary|secondary is required");
  if (config.task == "secondary" && !configs_given)
    throw UsageError("--configs N (the paper: 20, 50, 100 or 200) or --fresh is required for the secondary task");

  // Refuse a directory that is not ours before creating anything in it.
  experiment::RunDir dir(o.out);
  dir.refuse_if_foreign();
  host::ProgressLine progress;
  experiment::TrainHooks hooks;
  hooks.stop = &install_stop_signals();
  hooks.progress = &progress;
  hooks.log = [&](const std::string& m) { progress.message("train: " + m); };
  const experiment::TrainOutcome r = experiment::train_run(config, dir, hooks);
  progress.finish();
  if (r.already_complete) {
    std::printf("train: %s is complete (%u episodes); nothing to do. Next: slowfeat evaluate %s\n", o.out.c_str(),
                config.episodes, o.out.c_str());
    return;
  }
  if (r.interrupted) {
    if (config.transfer.mode == "controller")
      std::printf("train: interrupted after episode %u of %u; the same command runs it again from episode 0.\n",
                  r.episodes_done, config.episodes);
    else
      std::printf("train: interrupted after episode %u of %u; state saved in %s/state. Run the same command to continue.\n",
                  r.episodes_done, config.episodes, o.out.c_str());
    exit.code = stop_signal_exit_code();
    return;
  }
  std::printf(
      "train: %u episodes done (%llu environment steps, %llu gradient steps) in %s this run, %s in all: %.0f env "
      "steps/s, %.1f gradient steps/s\ncheckpoints: %s/checkpoints  log: %s/episodes.csv\nnext: slowfeat evaluate %s\n",
      r.episodes_done, static_cast<unsigned long long>(r.env_steps), static_cast<unsigned long long>(r.grad_steps),
      host::format_duration(r.wall_s).c_str(), host::format_duration(r.train_wall_s).c_str(),
      r.train_wall_s > 0 ? r.env_steps / r.train_wall_s : 0.0, r.train_wall_s > 0 ? r.grad_steps / r.train_wall_s : 0.0,
      o.out.c_str(), o.out.c_str(), o.out.c_str());
}

}  // namespace

void add_train_command(CLI::App& app, ExitStatus& exit) {
  auto o = std::make_shared<TrainOptions>();
  CLI::App* cmd = app.add_subcommand("train", "Train a DQN on a task of the twin (resumable run directory)");
  cmd->add_option("--task", o->task, "primary | secondary");
  cmd->add_option("--out", o->out, "run directory (created; the same command again resumes it)");
  cmd->add_option("--episodes", o->episodes, "training episodes (default 2000)");
  cmd->add_option("--configs", o->configs, "train on a fixed set of N configurations (secondary protocol)");
  cmd->add_flag("--fresh", o->fresh, "a fresh configuration every episode (default for primary)");
  cmd->add_option("--seed", o->seed, "run seed (default 1)");
  cmd->add_option("--config", o->config_file, "settings file (JSON; a run.json works too)");
  cmd->add_option("--threads", o->threads, "threads of one train step, 1 or 2 (results depend on it)");
  cmd->add_option("--checkpoint-every", o->checkpoint_every, "episodes between model checkpoints (default 500)");
  cmd->add_option("--resume-every", o->resume_every, "episodes between resume states (default 100)");
  cmd->add_option("--transfer", o->transfer, "none | full | pca | sfa | incsfa | controller (SPEC section 5)");
  cmd->add_option("--source", o->source, "source run directory (its best checkpoint) or model file, for --transfer");
  cmd->add_option("--projection", o->projection, "projection.sfb or `features fit` directory, for pca/sfa/incsfa");
  cmd->add_option("--set", o->sets, "override any setting: key=value (see --list-settings)");
  cmd->add_flag("--list-settings", o->list, "print every setting with its default and range");
  cmd->callback([o, &exit] { run(*o, exit); });
}

}  // namespace app
}  // namespace sf
