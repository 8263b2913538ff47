// Plan: the experiment as a list of jobs (one `slowfeat` command line each) with explicit
// dependencies, the same list that `slowfeat run` executes and `slowfeat plan` hands to GNU
// parallel or a Slurm array. Every job is idempotent and restartable: started again, a
// finished job exits at once and an unfinished one continues from its last checkpoint.
//
//   RUN_ROOT/settings/{source,target}.json   the settings every train job reads (--config)
//   RUN_ROOT/source/                          source run (primary task), evaluated; absent with
//                                             source_model (a trained source, used as it is)
//   RUN_ROOT/collect/                         activation dataset of the frozen source policy
//   RUN_ROOT/features/{pca,sfa,incsfa}/       projections (slowfeat features fit)
//   RUN_ROOT/targets/<mode>-N<n>-s<seed>/     transfer runs (secondary task), evaluated
//   RUN_ROOT/analysis/, RUN_ROOT/report.md    statistics, figures, the report
//   RUN_ROOT/plan/                            jobs.json, jobs.tsv, stage-K.txt, run_parallel.sh, slurm.sh
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "slowfeat/experiment/profile.h"

namespace sf {
namespace experiment {

struct Job {
  std::string id;                  // e.g. "train-sfa-N50-s2"
  std::string kind;                // train | evaluate | collect | fit | analyze | report
  std::vector<std::string> args;   // arguments of the slowfeat program (no program name)
  std::vector<std::string> deps;   // ids of jobs that must finish first
  std::string dir;                 // the directory the job writes (for progress and resume)
  double cost = 1.0;               // relative work in training episodes, the ETA's prior (job_eta.h)
  // Files whose presence means the job has finished even without its marker (a root whose
  // small result files were kept, e.g. committed, without checkpoints or jobs/*.done).
  std::vector<std::string> results;
  uint32_t stage = 0;              // dependency level (0 = no dependencies)
};

// The jobs of a profile under `root` (absolute), in an order that respects dependencies.
std::vector<Job> plan_jobs(const ExperimentProfile& profile, const std::string& root);
// The source directory or file the jobs read for a profile's source_model (absolute).
std::string absolute_source(const std::string& source_model);
// Target run directory name of one grid cell.
std::string target_name(const std::string& mode, uint32_t n, uint32_t seed);

// Writes RUN_ROOT/settings/*.json and RUN_ROOT/plan/* (see above); `program` is the
// slowfeat executable the command lines call.
void write_plan(const ExperimentProfile& profile, const std::vector<Job>& jobs, const std::string& root,
                const std::string& program);

// Shell-quoted command line of a job.
std::string command_line(const std::string& program, const Job& job);

}  // namespace experiment
}  // namespace sf
