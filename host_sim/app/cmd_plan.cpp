// `slowfeat plan`: writes the experiment's job list without running it, for GNU parallel
// (RUN_ROOT/plan/run_parallel.sh) or a Slurm cluster (RUN_ROOT/plan/slurm.sh).
//   slowfeat plan --profile quick|paper [--config F] [--set k=v ...] [--seeds K] --out RUN_ROOT
#include <cstdio>
#include <filesystem>
#include <memory>

#include "commands.h"
#include "profile_options.h"
#include "slowfeat/experiment/plan.h"
#include "slowfeat/experiment/run_dir.h"

namespace sf {
namespace app {

void add_plan_command(CLI::App& app, ExitStatus&) {
  auto o = std::make_shared<ProfileOptions>();
  auto program = std::make_shared<std::string>();
  CLI::App* cmd = app.add_subcommand("plan", "Write the experiment's job list (GNU parallel, Slurm) without running it");
  add_profile_options(cmd, *o);
  cmd->add_option("--program", *program, "slowfeat executable the job lines call (default: this one)");
  cmd->callback([o, program] {
    PreparedPlan prepared;
    if (!prepare_plan(*o, program->empty() ? self_program() : *program, &prepared)) return;
    const experiment::ExperimentProfile& p = prepared.profile;
    const std::string& root = prepared.root;
    const std::vector<experiment::Job>& plan = prepared.jobs;
    uint32_t stages = 0;
    for (const experiment::Job& j : plan) stages = std::max(stages, j.stage + 1);
    std::printf(
        "plan: profile %s, %zu jobs in %u stages -> %s/plan/\n"
        "  jobs.tsv          one line per job: id, stage, dependencies, command\n"
        "  stage-K.txt       the command lines of stage K (independent of each other)\n"
        "  run_parallel.sh   GNU parallel, stage after stage:  %s/plan/run_parallel.sh [JOBS]\n"
        "  slurm.sh          one Slurm job array per stage:    %s/plan/slurm.sh [sbatch options]\n"
        "every job is idempotent: re-running a line skips finished work and resumes the rest\n",
        p.name.c_str(), plan.size(), stages, root.c_str(), root.c_str(), root.c_str());
  });
}

}  // namespace app
}  // namespace sf
