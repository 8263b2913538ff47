// `slowfeat run`: the whole protocol of SPEC sections 4-7 (experiment/plan.h,
// experiment/job_runner.h) as one resumable command.
//   slowfeat run --profile quick|paper [--config F] [--set k=v ...] [--jobs N] [--seeds K] --out RUN_ROOT
// Re-running the same command resumes: finished jobs are skipped, unfinished ones continue
// from their last checkpoint. A RUN_ROOT made with other settings is refused.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <thread>

#include "commands.h"
#include "profile_options.h"
#include "signals.h"
#include "slowfeat/experiment/job_runner.h"
#include "slowfeat/experiment/plan.h"
#include "slowfeat/experiment/run_dir.h"

namespace sf {
namespace app {

void add_run_command(CLI::App& app, ExitStatus& exit) {
  auto o = std::make_shared<ProfileOptions>();
  auto jobs = std::make_shared<uint32_t>(std::max(1u, std::thread::hardware_concurrency()));
  CLI::App* cmd = app.add_subcommand("run", "Run the whole experiment: source, features, transfer grid, analysis, report");
  add_profile_options(cmd, *o);
  cmd->add_option("--jobs", *jobs, "jobs run at a time (default: the number of cores)")->check(CLI::Range(1u, 256u));
  cmd->callback([o, jobs, &exit] {
    const std::string program = self_program();
    PreparedPlan prepared;
    if (!prepare_plan(*o, program, &prepared)) return;
    const experiment::ExperimentProfile& p = prepared.profile;
    const std::string& root = prepared.root;
    const std::vector<experiment::Job>& plan = prepared.jobs;
    std::printf("run: profile %s, %zu jobs, %u at a time; plan: %s/plan/jobs.tsv, logs: %s/logs/\n", p.name.c_str(),
                plan.size(), *jobs, root.c_str(), root.c_str());
    experiment::RunnerOptions ro;
    ro.program = program;
    ro.jobs = *jobs;
    const experiment::RunnerResult r = experiment::run_jobs(plan, root, ro, &install_stop_signals());
    if (r.interrupted) {
      std::printf("run: interrupted; running jobs saved their state. Run the same command to continue.\n");
      exit.code = stop_signal_exit_code();
      return;
    }
    if (r.failed || r.blocked) {
      std::fprintf(stderr, "slowfeat: error: %u job(s) failed, %u skipped because of them:\n", r.failed, r.blocked);
      for (const std::string& f : r.failures) std::fprintf(stderr, "  %s\n", f.c_str());
      std::fprintf(stderr, "fix the cause and run the same command again: finished jobs are kept\n");
      exit.code = 1;
      return;
    }
    std::printf("run: all %zu jobs done (%u now, %u before). Report: %s/report.md\n", plan.size(), r.done,
                r.skipped_done, root.c_str());
  });
}

}  // namespace app
}  // namespace sf
