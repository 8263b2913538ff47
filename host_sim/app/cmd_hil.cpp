// `slowfeat hil`: hardware in the loop (controller/hil.h, docs/controller.md). The twin runs
// here, the controller image under QEMU, connected by named pipes; the board's actions and
// final policy are checked against this host's controller agent step by step.
//   slowfeat hil --image ELF --source SOURCE --task secondary --configs N --episodes K --out DIR
//                [--seed S] [--set key=value ...] [--plugin SO | --no-icount] [--qemu PROGRAM]
//                [--timeout SECONDS]
// Exit status 0 when every action and the final policy agree, 1 when they do not (hil.json
// says where they first differ) or on an error.
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "commands.h"
#include "slowfeat/controller/hil.h"
#include "slowfeat/host/files.h"

namespace sf {
namespace app {
namespace {

struct HilCli {
  experiment::HilOptions o;
  std::string task, configs, episodes, seed, source;
  std::vector<std::string> sets;
  bool no_icount = false;
};

void run(HilCli& c, ExitStatus& exit) {
  experiment::TrainConfig& config = c.o.config;
  experiment::Settings s = experiment::settings_of(config);
  try {
    auto flag = [&](const std::string& value, const char* key, const char* name) {
      if (!value.empty()) s.apply_assignment(std::string(key) + "=" + value, name);
    };
    flag(c.task, "task", "--task");
    flag(c.episodes, "episodes", "--episodes");
    flag(c.seed, "seed", "--seed");
    flag(c.configs, "configs", "--configs");
    config.transfer.mode = "controller";
    config.transfer.source = c.source;
    for (const std::string& a : c.sets) s.apply_assignment(a, "--set");
    if (config.transfer.mode != "controller") throw UsageError("--set transfer.mode: hil runs the controller mode only");
    experiment::validate(config, "settings");
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
  c.o.icount = !c.no_icount;
  host::ProgressLine progress;
  const experiment::HilOutcome r = experiment::run_hil(c.o, &progress);
  progress.finish();
  const nlohmann::json& j = r.summary;
  std::printf("hil: %u episodes, %llu steps in %s; the board's actions and final policy %s\n", r.episodes,
              static_cast<unsigned long long>(r.steps), host::format_duration(r.wall_s).c_str(),
              r.identical ? "are identical to the host's" : ("DIFFER from the host's: " + r.divergence).c_str());
  if (j.contains("instructions")) {
    const nlohmann::json& in = j["instructions"];
    std::printf("hil: instructions per step (backbone + learning) mean %.0f, max %.0f = %.2f / %.2f ms at 600 MHz; with a "
                "gradient step mean %.0f, without %.0f; control rate at 600 MHz %.0f Hz (mean), %.0f Hz (worst step)\n",
                in["per_step"]["mean"].get<double>(), in["per_step"]["max"].get<double>(),
                in["per_step"]["mean_ms_at_600mhz"].get<double>(), in["per_step"]["max_ms_at_600mhz"].get<double>(),
                in["per_step_with_gradient_step"]["mean"].get<double>(), in["per_step_without"]["mean"].get<double>(),
                j["control_rate_hz_at_600mhz"]["mean"].get<double>(), j["control_rate_hz_at_600mhz"]["worst"].get<double>());
  }
  std::printf("hil: %s/hil.json, episodes.csv, steps.csv, actions.npy, rewards.npy, board_policy.sfb\n", c.o.out.c_str());
  if (!r.identical) exit.code = 1;
}

}  // namespace

void add_hil_command(CLI::App& app, ExitStatus& exit) {
  auto c = std::make_shared<HilCli>();
  CLI::App* cmd = app.add_subcommand("hil", "Hardware in the loop: the twin drives the controller image under QEMU");
  cmd->add_option("--image", c->o.image, "the controller image (hil_main.cpp built with the source's export)")->required();
  cmd->add_option("--source", c->source, "the backbone the image was built from (its policy.sfb, export dir or source run)")
      ->required();
  cmd->add_option("--task", c->task, "primary | secondary")->required();
  cmd->add_option("--configs", c->configs, "training configurations N");
  cmd->add_option("--episodes", c->episodes, "episodes to run")->required();
  cmd->add_option("--seed", c->seed, "run seed (default 1)");
  cmd->add_option("--out", c->o.out, "output directory")->required();
  cmd->add_option("--set", c->sets, "override a setting (as `slowfeat train --set`, controller.* and dqn.*)");
  cmd->add_option("--plugin", c->o.plugin, "QEMU instruction-count plugin (default: icount_plugin.so beside the image)");
  cmd->add_flag("--no-icount", c->no_icount, "do not count instructions");
  cmd->add_option("--qemu", c->o.qemu, "the QEMU program")->capture_default_str();
  cmd->add_option("--timeout", c->o.timeout_s, "seconds to wait for one answer of the board")->capture_default_str();
  cmd->callback([c, &exit] { run(*c, exit); });
}

}  // namespace app
}  // namespace sf
