// `slowfeat export`: a trained policy (a run directory or weights) -> the int8 policy for the
// controller: post-training quantisation calibrated on recorded frames, written as a model
// blob and as a C++ header/source pair of const arrays for firmware builds.
//   slowfeat export RUN_DIR|WEIGHTS --quantize int8 [--calibration frames.npy]
//                   [--calibration-method minmax|percentile] [--percentile P]
//                   [--name policy_model] [--namespace sf_model] --out DIR
// Writes DIR/policy.sfb, DIR/<name>.h, DIR/<name>.cpp and DIR/export.json (what was quantised,
// the scales, sizes, arena plan, and int8-vs-float agreement on the calibration frames).
// Without --calibration, 512 frames per task are recorded from the twin (seed --seed).
#include <cstdio>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "commands.h"
#include "slowfeat/host/files.h"
#include "slowfeat/host/frame_recorder.h"
#include "slowfeat/host/quant_codegen.h"
#include "slowfeat/host/quant_policy.h"
#include "slowfeat/quant/policy_runner.h"

namespace sf {
namespace app {

namespace {

struct ExportOptions {
  std::string input, quantize, calibration, method = "minmax", name = "policy_model", ns = "sf_model", out;
  double percentile = 99.99;
  uint64_t seed = 1;
};

nlohmann::json act_json(const quant::ActQuant& q) { return {{"scale", q.scale}, {"zero_point", q.zero_point}}; }

nlohmann::json cnn_json(const quant::QuantCnn& n) {
  nlohmann::json layers = nlohmann::json::array();
  const quant::QuantLayer* all[5] = {&n.conv[0], &n.conv[1], &n.conv[2], &n.fc1, &n.head};
  for (int l = 0; l < (n.has_head ? 5 : 4); ++l)
    layers.push_back({{"name", quant::layer_name(l)}, {"weight_bytes", all[l]->weight_bytes()}, {"macs", all[l]->macs()},
                      {"input", act_json(all[l]->input)}, {"output", l == 4 ? nlohmann::json() : act_json(all[l]->output)}});
  return {{"layers", layers}, {"weight_bytes", n.weight_bytes()}};
}

void run(const ExportOptions& o) {
  if (o.quantize != "int8") throw UsageError("--quantize: only 'int8' is supported, got '" + o.quantize + "'");
  host::CalibrationOptions cal;
  if (o.method == "minmax") {
    cal.method = quant::CalibrationMethod::kMinMax;
  } else if (o.method == "percentile") {
    cal.method = quant::CalibrationMethod::kPercentile;
    if (!(o.percentile > 50.0 && o.percentile <= 100.0))
      throw UsageError("--percentile: must be in (50, 100], got " + std::to_string(o.percentile));
    cal.percentile = o.percentile;
  } else {
    throw UsageError("--calibration-method: unknown method '" + o.method + "' (minmax, percentile)");
  }
  const host::PolicySource source = host::resolve_policy_source(o.input);
  const host::FloatPolicyHost flt = host::load_float_policy(source);
  host::Frames frames;
  std::string frames_from = o.calibration;
  if (!o.calibration.empty()) {
    frames = host::read_frames(o.calibration, flt.net.shape);
  } else {
    host::RecordOptions r;
    r.frames_per_task = 512;
    r.seed = o.seed;
    frames = host::record_frames(r).frames;
    frames_from = "twin, both tasks, 512 frames each, seed " + std::to_string(o.seed);
  }
  const quant::PolicyRanges ranges = host::calibrate(flt, frames, cal);
  const host::QuantPolicyHost q = host::QuantPolicyHost::quantize(flt, ranges);
  const quant::QuantPolicy& p = q.policy();
  // Everything is computed before anything is written.
  const host::Agreement agree = host::compare(host::int8_forward(p, frames), host::float_forward(flt, frames));
  const std::vector<uint8_t> blob = q.blob();
  host::make_directories(o.out);
  host::write_file_atomic(o.out + "/policy.sfb", blob.data(), blob.size());
  host::CodegenOptions cg;
  cg.name = o.name;
  cg.ns = o.ns;
  cg.provenance = "from " + flt.description + "; calibration " + o.method + " on " + frames_from;
  host::write_policy_cpp(o.out, p, cg);
  nlohmann::json j;
  j["source"] = flt.description;
  j["calibration"] = {{"frames", frames.count}, {"from", frames_from}, {"method", o.method}};
  if (cal.method == quant::CalibrationMethod::kPercentile) j["calibration"]["percentile"] = cal.percentile;
  j["net"] = cnn_json(p.net);
  j["transfer"] = p.transfer;
  if (p.transfer) {
    j["source_backbone"] = cnn_json(p.source);
    j["projection"] = {{"k", p.projection.fc.out}, {"input", act_json(p.projection.input)},
                       {"output", act_json(p.projection.output)}, {"weight_bytes", p.projection.weight_bytes()}};
  }
  j["weight_bytes"] = p.weight_bytes();
  j["blob_bytes"] = blob.size();
  j["macs_per_frame"] = p.macs();
  j["arena_bytes"] = {{"arm-dsp", quant::PolicyRunner::arena_bytes(p, quant::KernelPath::kArmDsp)},
                      {"portable", quant::PolicyRunner::arena_bytes(p, quant::KernelPath::kPortable)},
                      {"avx512-vnni", quant::PolicyRunner::arena_bytes(p, quant::KernelPath::kAvx512Vnni)}};
  j["agreement_on_calibration_frames"] = {{"frames", agree.frames},
                                          {"greedy_action_agreement", agree.agreement()},
                                          {"max_abs_q_error", agree.max_abs_q_error},
                                          {"mean_abs_q_error", agree.mean_abs_q_error},
                                          {"max_abs_q", agree.q_range}};
  host::write_text_atomic(o.out + "/export.json", j.dump(1) + "\n");
  std::printf("export: %s -> int8, %zu weight bytes, %zu MACs/frame, arena %zu B (arm-dsp); calibration %s on %zu "
              "frames; greedy agreement %.4f, max |dQ| %.3g; wrote %s/{policy.sfb,%s.h,%s.cpp,export.json}\n",
              flt.description.c_str(), p.weight_bytes(), p.macs(),
              quant::PolicyRunner::arena_bytes(p, quant::KernelPath::kArmDsp), o.method.c_str(), frames.count,
              agree.agreement(), agree.max_abs_q_error, o.out.c_str(), o.name.c_str(), o.name.c_str());
}

}  // namespace

void add_export_command(CLI::App& app, ExitStatus& /*exit*/) {
  auto o = std::make_shared<ExportOptions>();
  CLI::App* cmd = app.add_subcommand("export", "Quantise a policy (run directory or weights) to int8 for the controller");
  cmd->add_option("input", o->input, "RUN_DIR, a cnn-model/checkpoint file, or a directory of state_dict .npy")->required();
  cmd->add_option("--quantize", o->quantize, "int8")->required();
  cmd->add_option("--calibration", o->calibration, "frames.npy (N x 64 x 64 x 3 uint8); default: record from the twin");
  cmd->add_option("--calibration-method", o->method, "minmax | percentile")->capture_default_str();
  cmd->add_option("--percentile", o->percentile, "percentile of --calibration-method percentile")->capture_default_str();
  cmd->add_option("--seed", o->seed, "seed of the recorded calibration frames")->capture_default_str();
  cmd->add_option("--name", o->name, "file name of the C++ pair")->capture_default_str();
  cmd->add_option("--namespace", o->ns, "C++ namespace of kPolicy")->capture_default_str();
  cmd->add_option("--out", o->out, "output directory")->required();
  cmd->callback([o] { run(*o); });
}

}  // namespace app
}  // namespace sf
