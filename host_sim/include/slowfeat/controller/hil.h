// Hardware in the loop (`slowfeat hil`, docs/controller.md): the twin runs here, the controller
// image (targets/mps2_an500/hil_main.cpp: the exported int8 source in flash, the learner in
// RAM) runs under QEMU, connected by two named pipes the image opens through semihosting
// (messages: slowfeat/rl/hil_wire.h). Each step the host sends the frame and the reward and the
// board answers the action and learns.
//
// The host steps its own controller agent in lockstep with the same generators and inputs and
// checks every action, and at the end the board's policy (snapshot and head weights) against
// its own, byte for byte: a `slowfeat train --transfer controller` run with the same seed,
// configurations and settings computes the same (the same learn_episode(), controller_run.h).
// With the instruction-count plugin (tools/qemu_icount) the log gives the board's instructions
// per step and the control rate they imply at 600 MHz.
// Host code: errors are std::runtime_error naming the file, program or step.
#pragma once

#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

#include "slowfeat/experiment/train_config.h"
#include "slowfeat/host/progress.h"

namespace sf {
namespace experiment {

struct HilOptions {
  std::string image;                       // the controller image (ELF)
  std::string out;                         // output directory
  std::string qemu = "qemu-system-arm";
  std::string nm = "arm-none-eabi-nm";     // finds the plugin's mark symbols
  std::string plugin;                      // icount_plugin.so; "" = next to the image, if there
  bool icount = true;                      // count instructions (needs the plugin)
  double timeout_s = 120.0;                // longest wait for one answer of the board
  TrainConfig config;                      // task, configs, episodes, seed, transfer (controller), controller.*
};

struct HilOutcome {
  bool identical = false;          // every action and the final policy equal the host's
  std::string divergence;          // where they first differ ("" when identical)
  uint32_t episodes = 0;
  uint64_t steps = 0, grad_steps = 0;
  double wall_s = 0.0;
  nlohmann::json summary;          // what DIR/hil.json holds
};

// Runs the episodes and writes DIR: hil.json (settings, model, identical, instruction counts,
// control rate), episodes.csv (episode, config, blocked, steps, return, reached, trained),
// actions.npy (uint8) and rewards.npy (float32) over all steps, steps.csv (per step: episode,
// step, trained, backbone and learning instructions), board_policy.sfb and host_policy.sfb
// (controller-head blobs), backbone.sfb when a float source was quantised, qemu.log.
HilOutcome run_hil(const HilOptions& o, host::ProgressLine* progress);

}  // namespace experiment
}  // namespace sf
