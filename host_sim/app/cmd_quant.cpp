// `slowfeat quant`: the int8 policy on the host.
//   slowfeat quant record  --out DIR [--task primary|secondary|both] [--frames-per-task N] [--seed S]
//                          [--random-fraction F]        frames of the twin with the steps between them:
//                          DIR/{frames,task,episode,action,reward,terminated,truncated,lengths}.npy
//   slowfeat quant forward --model policy.sfb --frames frames.npy [--out q.npy] [--raw out.bin]
//                          [--path portable|avx512-vnni|avx2]  int8 Q-values (raw: the controller's record)
//   slowfeat quant compare RUN_DIR|WEIGHTS --model policy.sfb --frames frames.npy [--tasks task.npy]
//                          [--json out.json]            int8 vs float: greedy agreement, Q error
//   slowfeat quant evaluate RUN_DIR --model policy.sfb [--checkpoint episode-NNNNNN] [--out FILE.json]
//                          the int8 policy by the SPEC 6 protocol on the run's test set, seeds and
//                          epsilon, beside the run's float results (default out: beside the model)
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "commands.h"
#include "slowfeat/core/fpu.h"
#include "slowfeat/deploy/frame_recorder.h"
#include "slowfeat/deploy/quant_evaluation.h"
#include "slowfeat/deploy/quant_policy.h"
#include "slowfeat/host/files.h"
#include "slowfeat/host/npy.h"
#include "slowfeat/host/progress.h"

namespace sf {
namespace app {

namespace {

struct QuantOptions {
  std::string out, task = "both", model, frames, raw, path = "best", input, tasks, json, checkpoint;
  size_t frames_per_task = 1024;
  uint64_t seed = 1;
  double random_fraction = 0.3;
};

quant::KernelPath parse_path(const std::string& s) {
  if (s == "best") return quant::best_kernel_path();
  for (quant::KernelPath p : quant::kKernelPaths) {
    if (s == quant::kernel_path_name(p)) {
      if (!quant::kernel_path_available(p)) throw UsageError("--path: '" + s + "' is not compiled into this build");
      return p;
    }
  }
  throw UsageError("--path: unknown kernel path '" + s + "' (best, portable, arm-dsp, avx512-vnni, avx2)");
}

void run_record(const QuantOptions& o) {
  deploy::RecordOptions r;
  if (o.task == "primary") r.tasks = {sim::Task::kPrimary};
  else if (o.task == "secondary") r.tasks = {sim::Task::kSecondary};
  else if (o.task != "both") throw UsageError("--task: unknown task '" + o.task + "' (primary, secondary, both)");
  if (o.frames_per_task == 0) throw UsageError("--frames-per-task: must be >= 1");
  r.frames_per_task = o.frames_per_task;
  r.seed = o.seed;
  r.random_fraction = o.random_fraction;
  const deploy::RecordedFrames rec = deploy::record_frames(r);
  const size_t n = rec.frames.count;
  deploy::write_recorded_frames(rec, o.out);
  std::printf("quant record: %zu frames, %zu episodes (%s, %zu per task, seed %llu) -> "
              "%s/{frames,task,episode,action,reward,terminated,truncated,lengths}.npy\n", n, rec.lengths.size(),
              o.task.c_str(), o.frames_per_task, static_cast<unsigned long long>(o.seed), o.out.c_str());
}

void run_forward(const QuantOptions& o) {
  const deploy::QuantPolicyHost q = deploy::QuantPolicyHost::read(o.model);
  const quant::QuantPolicy& p = q.policy();
  const deploy::Frames frames = deploy::read_frames(o.frames, p.net.shape);
  const quant::KernelPath path = parse_path(o.path);
  const deploy::PolicyOutputs out = deploy::int8_forward(p, frames, nullptr, path);
  if (!o.out.empty()) host::write_npy<float>(o.out, {frames.count, out.actions}, out.q.data());
  if (!o.raw.empty()) {
    const std::vector<uint8_t> raw = deploy::raw_outputs(out);
    host::write_file_atomic(o.raw, raw.data(), raw.size());
  }
  std::printf("quant forward: %zu frames through %s (%s path)%s%s%s%s\n", frames.count, o.model.c_str(),
              quant::kernel_path_name(path), o.out.empty() ? "" : " -> ", o.out.c_str(), o.raw.empty() ? "" : ", raw -> ",
              o.raw.c_str());
}

void run_compare(const QuantOptions& o) {
  const deploy::FloatPolicyHost flt = deploy::load_float_policy(deploy::resolve_policy_source(o.input));
  const deploy::QuantPolicyHost q = deploy::QuantPolicyHost::read(o.model);
  const deploy::Frames frames = deploy::read_frames(o.frames, flt.net.shape);
  std::vector<int32_t> task;
  if (!o.tasks.empty()) {
    const host::NpyArray t = host::read_npy(o.tasks);
    if (!t.holds<int32_t>()) throw std::runtime_error("--tasks '" + o.tasks + "': expected int32 task ids");
    const int32_t* tp = t.data<int32_t>(o.tasks);
    task.assign(tp, tp + t.size());
  }
  const deploy::Int8FloatComparison c =
      deploy::compare_int8_with_float(flt, q, o.model, frames, o.tasks.empty() ? nullptr : &task, o.tasks);
  const deploy::Agreement& all = c.all;
  std::printf("quant compare: %zu frames, greedy agreement %.4f (%zu differ), |dQ| max %.4g mean %.4g (max |Q| %.4g)\n",
              all.frames, all.agreement(), all.frames - all.same_action, all.max_abs_q_error, all.mean_abs_q_error,
              all.q_range);
  std::printf("  float policy: action %u on %.1f%% of frames; %zu frames with a top-2 margin below 2 max |dQ|\n",
              c.difficulty.common_action, 100.0 * c.difficulty.common_share, c.difficulty.close_calls);
  for (int id = 0; id < 2; ++id) {
    const deploy::Agreement& g = c.per_task[id];
    if (g.frames == 0) continue;
    std::printf("  %-9s %zu frames, greedy agreement %.4f, |dQ| max %.4g mean %.4g\n", id == 0 ? "primary" : "secondary",
                g.frames, g.agreement(), g.max_abs_q_error, g.mean_abs_q_error);
  }
  if (!o.json.empty()) {
    nlohmann::json j = {{"policy", flt.description}, {"model", o.model}, {"frames_file", o.frames}};
    j.update(deploy::to_json(c));
    host::write_text_atomic(o.json, j.dump(1) + "\n");
  }
}

void print_eval_row(const char* label, const nlohmann::json& t) {
  std::printf("  %-6s %5.1f (%5.1f / %5.1f)   %5.1f (%5.1f / %5.1f)   %5.1f\n", label, t["all"]["path_pct"]["mean"].get<double>(),
              t["blocked"]["path_pct"]["mean"].get<double>(), t["free"]["path_pct"]["mean"].get<double>(),
              t["all"]["success_pct"]["mean"].get<double>(), t["blocked"]["success_pct"]["mean"].get<double>(),
              t["free"]["success_pct"]["mean"].get<double>(), t["all"]["stuck_pct"]["mean"].get<double>());
}

void run_evaluate(const QuantOptions& o) {
  enable_flush_to_zero();
  host::ProgressLine progress(stderr);
  const deploy::Int8RunEvaluation e = deploy::evaluate_int8_on_run(o.input, o.model, o.checkpoint, &progress);
  progress.finish();
  const nlohmann::json j = deploy::to_json(e);
  const std::string out =
      o.out.empty() ? (std::filesystem::path(o.model).parent_path() / "int8_evaluation.json").string() : o.out;
  host::write_text_atomic(out, j.dump(1) + "\n");
  std::printf("quant evaluate: %s %s, %u test results x %zu configurations, epsilon %.2f, seed %llu\n", o.input.c_str(),
              e.checkpoint.c_str(), e.settings.test_results, e.int8.test.empty() ? size_t{0} : size_t{e.int8.test[0].count[0]},
              static_cast<double>(e.settings.epsilon), static_cast<unsigned long long>(e.settings.seed));
  std::printf("  %-6s %-23s   %-23s   %s\n", "", "% path (blocked / free)", "success % (blocked/free)", "stuck %");
  print_eval_row("float", j["float"]["test"]);
  print_eval_row("int8", j["int8"]["test"]);
  const nlohmann::json& d = j["int8_minus_float"]["all"];
  std::printf("  int8 - float: %+.2f points path, %+.2f success, %+.2f stuck\n", d["path_pct"].get<double>(),
              d["success_pct"].get<double>(), d["stuck_pct"].get<double>());
  std::printf("results: %s\n", out.c_str());
}

}  // namespace

void add_quant_command(CLI::App& app, ExitStatus& /*exit*/) {
  CLI::App* quant = app.add_subcommand("quant", "The int8 policy on the host: record frames, forward, compare with float, evaluate");
  quant->require_subcommand(1);
  auto o = std::make_shared<QuantOptions>();

  CLI::App* rec = quant->add_subcommand("record", "Record frames of the twin for calibration and checks");
  rec->add_option("--out", o->out, "output directory")->required();
  rec->add_option("--task", o->task, "primary | secondary | both")->capture_default_str();
  rec->add_option("--frames-per-task", o->frames_per_task, "frames per task")->capture_default_str();
  rec->add_option("--seed", o->seed, "seed of configurations, policy and distractors")->capture_default_str();
  rec->add_option("--random-fraction", o->random_fraction, "share of uniform random actions")->capture_default_str();
  rec->callback([o] { run_record(*o); });

  CLI::App* fwd = quant->add_subcommand("forward", "int8 Q-values of frames");
  fwd->add_option("--model", o->model, "policy.sfb from `slowfeat export`")->required();
  fwd->add_option("--frames", o->frames, "frames.npy (N x 64 x 64 x 3 uint8)")->required();
  fwd->add_option("--out", o->out, "q.npy: N x actions float32 (dequantised)");
  fwd->add_option("--raw", o->raw, "the controller's binary record per frame (q accumulators, hidden, features)");
  fwd->add_option("--path", o->path, "kernel path: best | portable | avx512-vnni | avx2")->capture_default_str();
  fwd->callback([o] { run_forward(*o); });

  CLI::App* cmp = quant->add_subcommand("compare", "int8 vs float on the same frames");
  cmp->add_option("input", o->input, "RUN_DIR or weights of the float policy")->required();
  cmp->add_option("--model", o->model, "policy.sfb")->required();
  cmp->add_option("--frames", o->frames, "frames.npy")->required();
  cmp->add_option("--tasks", o->tasks, "task.npy of `quant record` (per-task numbers)");
  cmp->add_option("--json", o->json, "write the numbers here");
  cmp->callback([o] { run_compare(*o); });

  CLI::App* ev = quant->add_subcommand("evaluate", "The int8 policy by the evaluation protocol, beside the run's float results");
  ev->add_option("input", o->input, "RUN_DIR (evaluated by slowfeat evaluate)")->required();
  ev->add_option("--model", o->model, "policy.sfb of `slowfeat export RUN_DIR --quantize int8`")->required();
  ev->add_option("--checkpoint", o->checkpoint, "episode-NNNNNN (default: the run's best by validation)");
  ev->add_option("--out", o->out, "results JSON (default: int8_evaluation.json beside --model)");
  ev->callback([o] { run_evaluate(*o); });
}

}  // namespace app
}  // namespace sf
