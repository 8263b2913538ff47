// Trainer: the training stage (slowfeat train). Runs the DQN of SPEC section 3 on the twin
// for config.episodes episodes and keeps its run directory complete at every moment:
// model checkpoints every checkpoint_every episodes and at the end, a resume state (learner,
// replay, generator state, counters) every resume_every episodes and when asked to stop, a
// per-episode log. Started again on the same directory with the same settings, it continues
// from the newest intact resume state and ends with exactly the weights of an uninterrupted
// run; a torn or corrupt state is reported and the previous one used.
//
// A transfer run (config.transfer.mode != none) resolves its frozen source model and
// projection once, records them with their checksums in run.json ("transfer_inputs"), and
// refuses to resume if they changed. The source features of every frame are computed once,
// when the frame is observed, and stored in the replay beside it.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>

#include "slowfeat/experiment/run_dir.h"
#include "slowfeat/experiment/train_config.h"
#include "slowfeat/host/progress.h"

namespace sf {
namespace experiment {

struct TrainHooks {
  // Set asynchronously (a signal handler): the trainer finishes the running episode, writes
  // a resume state and returns.
  const std::atomic<int>* stop = nullptr;
  host::ProgressLine* progress = nullptr;  // progress line; nullptr = silent
  std::function<void(const std::string&)> log;  // messages (resumed from, warnings)
};

struct TrainOutcome {
  bool completed = false;       // all episodes done (now or before)
  bool already_complete = false;
  bool interrupted = false;
  uint32_t resumed_from = 0;    // episode of the resume state used (0 = fresh start)
  uint32_t episodes_done = 0;
  uint64_t env_steps = 0;
  uint64_t grad_steps = 0;
  double wall_s = 0.0;          // this invocation
  double train_wall_s = 0.0;    // the whole run, over every invocation
};

// Columns of RUN_DIR/episodes.csv.
extern const char* const kEpisodeLogHeader;

// RUN_DIR/episodes.csv opened for appending: one write(2) per row (a row is appended whole or
// the run stops with the reason), flush() before anything that claims the rows are on disk.
class EpisodeLog {
 public:
  explicit EpisodeLog(std::string path);
  ~EpisodeLog();
  EpisodeLog(const EpisodeLog&) = delete;
  EpisodeLog& operator=(const EpisodeLog&) = delete;
  void append(const std::string& row);
  void flush();

 private:
  std::string path_;
  int fd_ = -1;
};

TrainOutcome train(const TrainConfig& config, RunDir& dir, const TrainHooks& hooks);

}  // namespace experiment
}  // namespace sf
