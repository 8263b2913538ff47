// JobRunner: executes a plan's jobs as child processes of the slowfeat program, `jobs` at a
// time, each as soon as its dependencies have finished; a failed job leaves the others
// running (only what depends on it is skipped). Finished jobs are recorded in
// RUN_ROOT/jobs/<id>.done, so running the plan again skips them; every job's output goes to
// RUN_ROOT/logs/<id>.log. A stop request (SIGINT/SIGTERM) is passed on to the running jobs,
// which save their state; the runner then returns.
#pragma once

#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

#include "slowfeat/experiment/plan.h"
#include "slowfeat/host/progress.h"

namespace sf {
namespace experiment {

struct RunnerOptions {
  std::string program;      // the slowfeat executable
  uint32_t jobs = 2;        // parallel jobs
  double status_interval_s = 60.0;  // plain status lines when stdout is not a terminal
};

struct RunnerResult {
  uint32_t done = 0, skipped_done = 0, failed = 0, blocked = 0;
  bool interrupted = false;
  std::vector<std::string> failures;  // "id: exit status N (log: ...)"
};

RunnerResult run_jobs(const std::vector<Job>& jobs, const std::string& root, const RunnerOptions& options,
                      const std::atomic<int>* stop, std::FILE* out = stdout);

}  // namespace experiment
}  // namespace sf
