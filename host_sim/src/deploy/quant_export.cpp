#include "slowfeat/deploy/quant_export.h"

#include <stdexcept>

#include <nlohmann/json.hpp>

#include "slowfeat/deploy/frame_recorder.h"
#include "slowfeat/deploy/quant_codegen.h"
#include "slowfeat/experiment/run_dir.h"
#include "slowfeat/host/files.h"
#include "slowfeat/quant/policy_runner.h"

namespace sf {
namespace deploy {
namespace {

nlohmann::json act_json(const quant::ActQuant& q) { return {{"scale", q.scale}, {"zero_point", q.zero_point}}; }

nlohmann::json cnn_json(const quant::QuantCnn& n) {
  nlohmann::json layers = nlohmann::json::array();
  const quant::QuantLayer* all[5] = {&n.conv[0], &n.conv[1], &n.conv[2], &n.fc1, &n.head};
  for (int l = 0; l < (n.has_head ? 5 : 4); ++l)
    layers.push_back({{"name", quant::layer_name(l)}, {"weight_bytes", all[l]->weight_bytes()}, {"macs", all[l]->macs()},
                      {"input", act_json(all[l]->input)}, {"output", l == 4 ? nlohmann::json() : act_json(all[l]->output)}});
  return {{"layers", layers}, {"weight_bytes", n.weight_bytes()}};
}

nlohmann::json settings_json(const ExportSettings& o) {
  nlohmann::json j = {{"input", o.input}, {"calibration", o.calibration}, {"method", o.method}, {"seed", o.seed},
                      {"frames_per_task", o.frames_per_task}, {"name", o.name}, {"namespace", o.ns}};
  if (o.method == "percentile") j["percentile"] = o.percentile;
  return j;
}

}  // namespace

ExportOutcome export_int8(const ExportSettings& o, const std::string& out_dir) {
  CalibrationOptions cal;
  if (o.method == "minmax") {
    cal.method = quant::CalibrationMethod::kMinMax;
  } else if (o.method == "percentile") {
    cal.method = quant::CalibrationMethod::kPercentile;
    if (!(o.percentile > 50.0 && o.percentile <= 100.0))
      throw std::invalid_argument("--percentile: must be in (50, 100], got " + std::to_string(o.percentile));
    cal.percentile = o.percentile;
  } else {
    throw std::invalid_argument("--calibration-method: unknown method '" + o.method + "' (minmax, percentile)");
  }
  experiment::RunDir out(out_dir);
  out.refuse_if_foreign();
  const PolicySource source = resolve_policy_source(o.input);
  const FloatPolicyHost flt = load_float_policy(source);
  Frames frames;
  std::string frames_from = o.calibration;
  if (!o.calibration.empty()) {
    frames = read_frames(o.calibration, flt.net.shape);
  } else {
    RecordOptions r;
    r.frames_per_task = o.frames_per_task;
    r.seed = o.seed;
    frames = record_frames(r).frames;
    frames_from = "twin, both tasks, " + std::to_string(o.frames_per_task) + " frames each, seed " + std::to_string(o.seed);
  }
  const quant::PolicyRanges ranges = calibrate(flt, frames, cal);
  const QuantPolicyHost q = QuantPolicyHost::quantize(flt, ranges);
  const quant::QuantPolicy& p = q.policy();
  const Agreement agree = compare(int8_forward(p, frames), float_forward(flt, frames));
  const std::vector<uint8_t> blob = q.blob();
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
  j["arena_bytes"] = nlohmann::json::object();
  for (quant::KernelPath path : quant::kKernelPaths)
    j["arena_bytes"][quant::kernel_path_name(path)] = quant::PolicyRunner::arena_bytes(p, path);
  j["agreement_on_calibration_frames"] = {{"frames", agree.frames},
                                          {"greedy_action_agreement", agree.agreement()},
                                          {"max_abs_q_error", agree.max_abs_q_error},
                                          {"mean_abs_q_error", agree.mean_abs_q_error},
                                          {"max_abs_q", agree.q_range}};
  // Written only now: the directory, its manifest (the same export again is the same job),
  // the blob, the C++ pair, the summary.
  out.create_and_lock();
  const nlohmann::json config = settings_json(o);
  if (out.has_manifest())
    out.check_same_job("export", config, out.read_manifest()["config"]);
  else
    out.write_manifest("export", config);
  host::write_file_atomic(out.file("policy.sfb"), blob.data(), blob.size());
  CodegenOptions cg;
  cg.name = o.name;
  cg.ns = o.ns;
  cg.provenance = "from " + flt.description + "; calibration " + o.method + " on " + frames_from;
  write_policy_cpp(out_dir, p, cg);
  host::write_text_atomic(out.file("export.json"), j.dump(1) + "\n");
  ExportOutcome r;
  r.description = flt.description;
  r.weight_bytes = p.weight_bytes();
  r.macs = p.macs();
  r.arena_bytes_dsp = quant::PolicyRunner::arena_bytes(p, quant::KernelPath::kArmDsp);
  r.frames = frames.count;
  r.agreement = agree.agreement();
  r.max_abs_q_error = agree.max_abs_q_error;
  return r;
}

}  // namespace deploy
}  // namespace sf
