// `slowfeat export`: a trained policy (a run directory or weights) -> the int8 policy for the
// controller (host/quant_export.h: post-training quantisation calibrated on recorded frames,
// a model blob and a C++ header/source pair of const arrays for firmware builds).
//   slowfeat export RUN_DIR|WEIGHTS --quantize int8 [--calibration frames.npy]
//                   [--calibration-method minmax|percentile] [--percentile P]
//                   [--name policy_model] [--namespace sf_model] --out DIR
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>

#include "commands.h"
#include "slowfeat/deploy/quant_export.h"

namespace sf {
namespace app {

void add_export_command(CLI::App& app, ExitStatus& /*exit*/) {
  auto o = std::make_shared<deploy::ExportSettings>();
  auto quantize = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  CLI::App* cmd = app.add_subcommand("export", "Quantise a policy (run directory or weights) to int8 for the controller");
  cmd->add_option("input", o->input, "RUN_DIR, a cnn-model/checkpoint file, or a directory of state_dict .npy")->required();
  cmd->add_option("--quantize", *quantize, "int8")->required();
  cmd->add_option("--calibration", o->calibration, "frames.npy (N x 64 x 64 x 3 uint8); default: record from the twin");
  cmd->add_option("--calibration-method", o->method, "minmax | percentile")->capture_default_str();
  cmd->add_option("--percentile", o->percentile, "percentile of --calibration-method percentile")->capture_default_str();
  cmd->add_option("--seed", o->seed, "seed of the recorded calibration frames")->capture_default_str();
  cmd->add_option("--name", o->name, "file name of the C++ pair")->capture_default_str();
  cmd->add_option("--namespace", o->ns, "C++ namespace of kPolicy")->capture_default_str();
  cmd->add_option("--out", *out, "output directory")->required();
  cmd->callback([o, quantize, out] {
    if (*quantize != "int8") throw UsageError("--quantize: only 'int8' is supported, got '" + *quantize + "'");
    deploy::ExportOutcome r;
    try {
      r = deploy::export_int8(*o, *out);
    } catch (const std::invalid_argument& e) {
      throw UsageError(e.what());
    }
    std::printf("export: %s -> int8, %zu weight bytes, %zu MACs/frame, arena %zu B (arm-dsp); calibration %s on %zu "
                "frames; greedy agreement %.4f, max |dQ| %.3g; wrote %s/{policy.sfb,%s.h,%s.cpp,export.json}\n",
                r.description.c_str(), r.weight_bytes, r.macs, r.arena_bytes_dsp, o->method.c_str(), r.frames,
                r.agreement, r.max_abs_q_error, out->c_str(), o->name.c_str(), o->name.c_str());
  });
}

}  // namespace app
}  // namespace sf
