#include "slowfeat/experiment/plan.h"

#include <sys/stat.h>

#include <filesystem>

#include <algorithm>
#include <map>
#include <sstream>
#include <stdexcept>

#include "slowfeat/host/files.h"

namespace sf {
namespace experiment {
namespace fs = std::filesystem;
namespace {

std::string quote(const std::string& s) {
  if (!s.empty() && s.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-./=,:+") ==
                        std::string::npos)
    return s;
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

}  // namespace

std::string absolute_source(const std::string& source_model) {
  return fs::absolute(source_model).lexically_normal().string();
}

std::string target_name(const std::string& mode, uint32_t n, uint32_t seed) {
  return mode + "-N" + std::to_string(n) + "-s" + std::to_string(seed);
}

// The ETA's prior for evaluating a run of `c`, in the train jobs' unit (one training episode):
// the episodes the protocol plays (every checkpoint's results on both sets), at 1/16 of a
// training episode each. Measured on the paper profile: a 2,000-episode target run takes
// 35-40 min and its evaluation (4 checkpoints x 20 results x 100 configurations) 8-12 min on
// an AVX-512 host, 72-90 and 15-20 min on an AVX2 one: 1/16-1/19 of a training episode.
double evaluation_cost(const TrainConfig& c) {
  const EvaluationSettings& e = c.evaluation;
  // Every checkpoint_every episodes and at the last one (trainer.cpp).
  const double checkpoints = c.checkpoint_every ? (c.episodes + c.checkpoint_every - 1) / c.checkpoint_every : 1.0;
  return checkpoints * (e.validation_results * e.validation_configs + e.test_results * e.test_configs) / 16.0;
}

std::vector<Job> plan_jobs(const ExperimentProfile& p, const std::string& root) {
  std::vector<Job> jobs;
  auto add = [&](Job j) { jobs.push_back(std::move(j)); };
  const bool trained_source = !p.source_model.empty();
  const std::string src = trained_source ? absolute_source(p.source_model) : root + "/source", coll = root + "/collect";
  // Without a trained source the plan trains and evaluates one; everything that reads the
  // source waits for that evaluation (it names the best checkpoint).
  const std::vector<std::string> source_deps = trained_source ? std::vector<std::string>{} : std::vector<std::string>{"evaluate-source"};
  if (!trained_source) {
    add({"train-source", "train", {"train", "--config", root + "/settings/source.json", "--out", src}, {}, src,
         static_cast<double>(p.source.episodes), {src + "/train_summary.json"}});
    add({"evaluate-source", "evaluate", {"evaluate", src}, {"train-source"}, src, evaluation_cost(p.source), {src + "/evaluation.json"}});
  }
  add({"collect", "collect",
       {"collect", src, "--out", coll, "--episodes", std::to_string(p.collect_episodes), "--task", p.source.task},
       source_deps, coll, p.collect_episodes / 10.0,
       {coll + "/collect.json", coll + "/hidden.npy", coll + "/lengths.npy"}});
  const std::vector<std::string> modes = p.mode_list();
  for (const char* method : {"pca", "sfa", "incsfa"}) {
    if (std::find(modes.begin(), modes.end(), method) == modes.end()) continue;
    const std::string out = root + "/features/" + method;
    add({std::string("fit-") + method, "fit",
         {"features", "fit", "--method", method, "--input", coll + "/hidden.npy", "--lengths", coll + "/lengths.npy",
          "-k", std::to_string(p.k), "--out", out},
         {"collect"}, out, 2.0, {out + "/projection.sfb", out + "/fit.json"}});
  }
  std::vector<std::string> evaluations;
  for (uint32_t n : p.config_list())
    for (uint32_t seed = p.first_seed; seed < p.first_seed + p.seeds; ++seed)
      for (const std::string& mode : modes) {
        const std::string name = target_name(mode, n, seed), dir = root + "/targets/" + name;
        Job t{"train-" + name, "train",
              {"train", "--config", root + "/settings/target.json", "--configs", std::to_string(n), "--seed",
               std::to_string(seed), "--transfer", mode},
              {}, dir, static_cast<double>(p.target.episodes) * (mode == "controller" ? 0.1 : 1.0),
              {dir + "/train_summary.json"}};
        if (mode != "none") {
          t.args.insert(t.args.end(), {"--source", src});
          t.deps = source_deps;
        }
        if (mode == "pca" || mode == "sfa" || mode == "incsfa") {
          t.args.insert(t.args.end(), {"--projection", root + "/features/" + mode});
          t.deps = {"fit-" + mode};
        }
        t.args.insert(t.args.end(), {"--out", dir});
        add(t);
        add({"evaluate-" + name, "evaluate", {"evaluate", dir, "--no-plot"}, {"train-" + name}, dir, evaluation_cost(p.target),
             {dir + "/evaluation.json"}});
        evaluations.push_back("evaluate-" + name);
      }
  std::vector<std::string> analysis_deps = evaluations;
  analysis_deps.push_back("collect");
  for (const Job& j : jobs)
    if (j.kind == "fit") analysis_deps.push_back(j.id);
  // Analysis and report name no result files: only their markers say they ran (a root kept
  // without markers, with more results in, analyses and reports again).
  std::vector<std::string> analyze_args = {"analyze", root};
  if (trained_source) analyze_args.insert(analyze_args.end(), {"--source", src});
  add({"analyze", "analyze", analyze_args, analysis_deps, root + "/analysis", 10.0, {}});
  add({"report", "report", {"report", root}, {"analyze"}, root, 2.0, {}});
  // Dependency levels, for stage files (GNU parallel, Slurm arrays).
  std::map<std::string, uint32_t> level;
  for (Job& j : jobs) {
    uint32_t l = 0;
    for (const std::string& d : j.deps) {
      if (!level.count(d)) throw std::logic_error("plan: " + j.id + " depends on the later job " + d);
      l = std::max(l, level[d] + 1);
    }
    j.stage = level[j.id] = l;
  }
  return jobs;
}

std::string command_line(const std::string& program, const Job& job) {
  std::string s = quote(program);
  for (const std::string& a : job.args) s += " " + quote(a);
  return s;
}

void write_plan(const ExperimentProfile& p, const std::vector<Job>& jobs, const std::string& root,
                const std::string& program) {
  host::make_directories(root + "/settings");
  host::make_directories(root + "/plan");
  host::write_text_atomic(root + "/settings/source.json", to_json(p.source).dump(2) + "\n");
  host::write_text_atomic(root + "/settings/target.json", to_json(p.target).dump(2) + "\n");
  nlohmann::json j = nlohmann::json::array();
  std::ostringstream tsv;
  tsv << "id\tstage\tdeps\tcommand\n";
  uint32_t stages = 0;
  for (const Job& job : jobs) {
    j.push_back({{"id", job.id}, {"kind", job.kind}, {"stage", job.stage}, {"deps", job.deps},
                 {"args", job.args}, {"dir", job.dir}, {"cost", job.cost}});
    std::string deps;
    for (const std::string& d : job.deps) deps += (deps.empty() ? "" : ",") + d;
    tsv << job.id << "\t" << job.stage << "\t" << (deps.empty() ? "-" : deps) << "\t" << command_line(program, job) << "\n";
    stages = std::max(stages, job.stage + 1);
  }
  host::write_text_atomic(root + "/plan/jobs.json", j.dump(1) + "\n");
  host::write_text_atomic(root + "/plan/jobs.tsv", tsv.str());
  for (uint32_t s = 0; s < stages; ++s) {
    std::string lines;
    for (const Job& job : jobs)
      if (job.stage == s) lines += command_line(program, job) + "\n";
    host::write_text_atomic(root + "/plan/stage-" + std::to_string(s) + ".txt", lines);
  }
  // GNU parallel: the stages in order, each stage's jobs in parallel.
  std::ostringstream par;
  par << "#!/usr/bin/env bash\n"
      << "# Runs the plan with GNU parallel, one stage after another (jobs of a stage are independent).\n"
      << "#   " << root << "/plan/run_parallel.sh [JOBS]   (default: the number of cores)\n"
      << "set -euo pipefail\ncd \"$(dirname \"$0\")\"\njobs=${1:-$(nproc)}\n"
      << "for s in $(seq 0 " << stages - 1 << "); do\n"
      << "  parallel --halt soon,fail=1 --jobs \"$jobs\" --joblog \"joblog-$s.txt\" < \"stage-$s.txt\"\ndone\n";
  host::write_text_atomic(root + "/plan/run_parallel.sh", par.str());
  // Slurm: one array job per stage, each stage after the previous one succeeded.
  std::ostringstream sl;
  sl << "#!/usr/bin/env bash\n"
     << "# Submits the plan to Slurm: one job array per stage, chained with afterok dependencies.\n"
     << "# Each array task runs line SLURM_ARRAY_TASK_ID + 1 of stage-K.txt. Adjust the resources below.\n"
     << "#   " << root << "/plan/slurm.sh [extra sbatch options]\n"
     << "set -euo pipefail\ncd \"$(dirname \"$0\")\"\nprev=\"\"\n"
     << "for s in $(seq 0 " << stages - 1 << "); do\n"
     << "  n=$(wc -l < \"stage-$s.txt\")\n"
     << "  dep=${prev:+--dependency=afterok:$prev}\n"
     << "  prev=$(sbatch --parsable --array=0-$((n - 1)) --cpus-per-task=1 --mem=4G --time=04:00:00 \\\n"
     << "        --job-name=\"slowfeat-stage$s\" --output=\"slurm-stage$s-%a.log\" $dep \"$@\" \\\n"
     << "        --wrap=\"bash -c \\\"\\$(sed -n \\$((SLURM_ARRAY_TASK_ID + 1))p stage-$s.txt)\\\"\")\n"
     << "  echo \"stage $s: job array $prev ($n jobs)\"\ndone\n";
  host::write_text_atomic(root + "/plan/slurm.sh", sl.str());
  ::chmod((root + "/plan/run_parallel.sh").c_str(), 0755);
  ::chmod((root + "/plan/slurm.sh").c_str(), 0755);
}

}  // namespace experiment
}  // namespace sf
