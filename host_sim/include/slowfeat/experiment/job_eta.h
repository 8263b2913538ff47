// The ETA of `slowfeat run`: how long the jobs not yet done will take, from the jobs that have
// finished.
//
// A grid's jobs differ in cost by orders of magnitude (a projection fit takes seconds, a
// controller run minutes, a paper-network training run an hour or more), so one mean over
// every finished job says little. Each job is expected to take as long as the finished jobs of
// its class (its id without the grid cell: "train-sfa-N50-s2" -> "train-sfa"); a job of a class
// none of which has finished yet, its cost (plan.h: the plan's prior, e.g. episodes) at the
// seconds per unit of cost of the finished jobs of its kind ("train"), else of every finished
// job. A running job that reports its own estimate (its progress line's "ETA 4m05s": training
// and evaluation do) is taken at its word: it knows how far a resumed run already was. A job
// that resumed partial work (a training run's resume state, an evaluation's cached
// checkpoints) is not a sample: its time is a fraction of a job. The samples outlive the
// invocation in the jobs' markers (RUN_ROOT/jobs/<id>.done: "done <seconds>"), so a plan run
// again on the same machine has an estimate from its start.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "slowfeat/experiment/plan.h"

namespace sf {
namespace experiment {

// "train-sfa-N50-s2" -> "train-sfa"; an id without a trailing "-N<digits>-s<digits>" is its
// own class ("fit-pca", "collect").
std::string job_class(const std::string& id);

// True when the job will resume work an earlier invocation left: a train job whose directory
// holds a resume state (state/resume-*), an evaluate job with cached checkpoint results
// (evaluation/episode-*.json).
bool resumes_partial_work(const Job& job);

// A job not done yet, as the estimate sees it.
struct JobLeft {
  const Job* job = nullptr;
  double elapsed_s = 0.0;        // how long it has run in this invocation (0: not started)
  double reported_left_s = -1.0;  // its own estimate of what it has left (negative: none)
};

// The marker of a finished job: "done <seconds>\n" for a job that ran from its start to its
// end (a sample), "done\n" for one that resumed partial work.
std::string job_marker_text(double seconds, bool resumed);
// The seconds a marker's text records; negative for a resumed job's marker or another text.
double job_marker_seconds(const std::string& text);

class JobEta {
 public:
  // A job that ran from its start to its end in `seconds`.
  void add_sample(const Job& job, double seconds);
  // Seconds of work left in `left`: the sum of each job's own estimate where it reports one,
  // else its expected time less its elapsed time (not below 0). Negative when a job reports
  // nothing and there is no sample (no estimate).
  double remaining_s(const std::vector<JobLeft>& left) const;

 private:
  struct Mean {
    double seconds = 0.0, cost = 0.0;
    int n = 0;
    void add(double s, double c) { seconds += s, cost += c, ++n; }
  };
  std::map<std::string, Mean> by_class_, by_kind_;
  Mean all_;
};

}  // namespace experiment
}  // namespace sf
