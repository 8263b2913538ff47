// The export stage (`slowfeat export`): a trained float policy (a run directory or weights,
// quant_policy.h) -> the int8 policy for the controller, calibrated on recorded frames, in a
// directory of stage "export" (experiment/run_dir.h):
//   OUT/run.json       the manifest (what was asked: input, calibration, names)
//   OUT/policy.sfb     the int8 model blob (quant/model.h)
//   OUT/<name>.h/.cpp  the same as const arrays for a firmware build (quant_codegen.h)
//   OUT/export.json    what was quantised: scales, sizes, arena plan, int8-vs-float agreement
// Everything is computed before anything is written.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "slowfeat/deploy/quant_policy.h"

namespace sf {
namespace deploy {

struct ExportSettings {
  std::string input;            // RUN_DIR, a model/checkpoint file or a state_dict .npy directory
  std::string calibration;      // frames.npy; empty: record frames_per_task per task from the twin
  std::string method = "minmax";  // minmax | percentile
  double percentile = 99.99;
  uint64_t seed = 1;            // of the recorded calibration frames
  size_t frames_per_task = 512;
  std::string name = "policy_model", ns = "sf_model";  // the C++ pair's file name and namespace
};

struct ExportOutcome {
  std::string description;      // what was quantised
  size_t weight_bytes = 0, macs = 0, arena_bytes_dsp = 0, frames = 0;
  double agreement = 0.0, max_abs_q_error = 0.0;
};

// Throws std::invalid_argument for bad settings (before anything is read), std::runtime_error
// naming the file otherwise.
ExportOutcome export_int8(const ExportSettings& settings, const std::string& out_dir);

}  // namespace deploy
}  // namespace sf
