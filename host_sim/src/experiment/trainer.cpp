#include "slowfeat/experiment/trainer.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "slowfeat/core/fpu.h"
#include "slowfeat/experiment/numeric_faults.h"
#include "slowfeat/experiment/seeds.h"
#include "slowfeat/experiment/training_episodes.h"
#include "slowfeat/experiment/transfer.h"
#include "slowfeat/host/files.h"
#include "slowfeat/host/net_io.h"
#include "slowfeat/host/thread_pool.h"
#include "slowfeat/rl/dqn.h"
#include "slowfeat/sim/config_files.h"
#include "slowfeat/sim/config_sampler.h"
#include "slowfeat/sim/env.h"

namespace fs = std::filesystem;

namespace sf {
namespace experiment {

const char* const kEpisodeLogHeader =
    "episode,config,blocked,steps,return,reached,epsilon,loss,grad_norm,env_steps,grad_steps,wall_s";

EpisodeLog::EpisodeLog(std::string path) : path_(std::move(path)) {
  fd_ = ::open(path_.c_str(), O_WRONLY | O_APPEND | O_CLOEXEC);
  if (fd_ < 0) throw std::runtime_error("cannot append to '" + path_ + "': " + host::errno_text(errno));
}

EpisodeLog::~EpisodeLog() { ::close(fd_); }

void EpisodeLog::append(const std::string& row) { host::append_record(fd_, path_, row); }

void EpisodeLog::flush() {
  if (::fsync(fd_) != 0) throw std::runtime_error("cannot flush '" + path_ + "': " + host::errno_text(errno));
}

namespace {

using Clock = std::chrono::steady_clock;

// Rewrites episodes.csv keeping its header and the rows of the first `episodes` episodes.
void truncate_log(const std::string& path, uint32_t episodes) {
  std::string kept = std::string(kEpisodeLogHeader) + "\n";
  std::ifstream in(path);
  if (in) {
    std::string line;
    std::getline(in, line);  // header
    for (uint32_t i = 0; i < episodes && std::getline(in, line);) {
      if (line.empty()) continue;
      kept += line + "\n";
      ++i;
    }
  }
  host::write_text_atomic(path, kept);
}

std::string state_meta_name(const std::string& state_path) { return state_path.substr(0, state_path.size() - 4) + ".json"; }

// Removes every resume state and note (state/resume-*), also a note whose state a kill in the
// middle of a removal already took: a complete run keeps none of them.
void remove_resume_files(const RunDir& dir) {
  std::error_code ec;
  for (const fs::directory_entry& e : fs::directory_iterator(dir.file("state"), ec))
    if (e.path().filename().string().rfind("resume-", 0) == 0) fs::remove(e.path(), ec);
}

// One training run, in the order the steps happen: open the run directory (check or write
// the manifest), build the learner, resume from the newest intact state, then episodes until
// the budget (each: play and learn, check the numbers, log, checkpoint, progress), then the
// summary. Each step is a method; the state they share is the members.
class DqnTrainingRun {
 public:
  DqnTrainingRun(const TrainConfig& config, RunDir& dir, const TrainHooks& hooks)
      : config_(config), dir_(dir), hooks_(hooks), started_(Clock::now()) {}

  TrainOutcome run() {
    open_run_directory();
    if (dir_.exists("train_summary.json")) return finish_cleanup_of_a_complete_run();
    dir_.remove_temporaries();
    build_learner();
    resume_from_newest_state();
    start_episode_log();
    announce_fault_injection();
    uint32_t episode = out_.resumed_from;
    steps_at_start_ = agent_.env_steps();
    last_episode_end_ = Clock::now();
    while (episode < config_.episodes) {
      if (hooks_.stop && hooks_.stop->load()) {
        out_.interrupted = true;
        break;
      }
      const EpisodeRecord r = play_and_learn(episode);
      ++episode;
      check_numbers_after(episode);
      log_episode(episode, r);
      write_checkpoints_after(episode);
      report_progress(episode);
    }
    return finish(episode);
  }

 private:
  struct EpisodeRecord {
    int64_t config_index = 0;
    bool blocked = false, reached = false;
    double ret = 0.0, mean_loss = 0.0, mean_grad_norm = 0.0;
  };

  void log(const std::string& m) const {
    if (hooks_.log) hooks_.log(m);
  }

  // Validates the settings and the transfer inputs before anything is created, then writes
  // the manifest of a new run or checks that an existing one is the same job.
  void open_run_directory() {
    validate(config_, "settings");
    TrainConfig absolute = config_;
    absolute.transfer = absolute_paths(config_.transfer);
    dqn_ = config_.resolved_dqn();
    const nlohmann::json resolved = to_json(absolute);
    // bf16 needs AVX512-BF16 on this host: refuse before the run directory is touched.
    const Status supported = nn::precision_supported(dqn_.precision);
    if (!supported.is_ok())
      throw std::invalid_argument("settings: dqn.precision = " + config_.precision + ": " + supported.message());
    TransferInputs inputs;
    if (!dir_.has_manifest()) inputs = resolve_transfer(absolute.transfer);
    dir_.create_and_lock();
    if (dir_.has_manifest()) {
      const nlohmann::json stored = dir_.read_manifest();
      dir_.check_same_job("train", identity_of(resolved), identity_of(stored["config"]));
      if (stored.contains("transfer_inputs")) {
        inputs = transfer_inputs_from_json(stored["transfer_inputs"]);
        check_unchanged(inputs, dir_.path());
      }
    } else {
      dir_.write_manifest("train", resolved, {{"transfer_inputs", to_json(inputs)}});
    }
    features_ = make_source_features(inputs, 1);
    shape_ = config_.shape();
    if (features_) shape_ = nn::with_extra(shape_, features_->k());
  }

  // Killed between the summary and the removal of the resume states: finish the cleanup.
  TrainOutcome finish_cleanup_of_a_complete_run() {
    remove_resume_files(dir_);
    out_.completed = out_.already_complete = true;
    out_.episodes_done = config_.episodes;
    return out_;
  }

  // The configuration sets, the episode schedule and the learner (every byte from one arena).
  void build_learner() {
    sets_ = config_sets_of(config_, &dir_);
    episodes_ = std::make_unique<TrainingEpisodes>(config_.task_enum(), config_.seed, &sets_);
    enable_flush_to_zero();
    if (config_.threads > 1) pool_ = std::make_unique<host::ThreadPool>(config_.threads);
    memory_.resize(rl::DqnAgent::arena_bytes(shape_, dqn_));
    arena_ = std::make_unique<Arena>(memory_.data(), memory_.size());
    Pcg32 init_rng = derive_generator(config_.seed, Purpose::kWeights);
    const Status st =
        agent_.init(shape_, dqn_, *arena_, init_rng, derive_generator(config_.seed, Purpose::kAgent), pool_.get());
    if (!st.is_ok()) throw std::runtime_error(std::string("learner: ") + st.message());
    q_check_.resize(shape_.actions);
    extra_now_.resize(shape_.extra);
    extra_next_.resize(shape_.extra);
  }

  // Loads the newest intact resume state (falling back to the older one) and drops every
  // checkpoint and log row after it: they are recomputed, identically.
  void resume_from_newest_state() {
    const std::vector<CheckpointFile> states = dir_.resume_states();
    for (auto it = states.rbegin(); it != states.rend(); ++it) {
      std::vector<uint8_t> bytes;
      Status loaded(StatusCode::kIoError, "unreadable");
      try {
        bytes = host::read_file(it->path);
        loaded = agent_.load(Span<const uint8_t>(bytes.data(), bytes.size()));
      } catch (const std::exception&) {
      }
      if (loaded.is_ok() && agent_.episodes() != it->episode)
        loaded = Status(StatusCode::kCorrupt, "episode count differs from its name");
      if (!loaded.is_ok()) {
        log("warning: resume state " + it->path + " is unusable (" + loaded.message() + "); trying an older one");
        continue;
      }
      out_.resumed_from = it->episode;
      try {
        wall_before_ = read_json_file(state_meta_name(it->path)).value("train_wall_s", 0.0);
      } catch (const std::exception&) {
      }
      log("resuming " + dir_.path() + " from episode " + std::to_string(it->episode) + " (" + it->path + ")");
      break;
    }
    for (const CheckpointFile& c : dir_.checkpoints())
      if (c.episode > out_.resumed_from) fs::remove(c.path);
    truncate_log(dir_.file("episodes.csv"), out_.resumed_from);
  }

  // episodes.csv is an append-only log: one write(2) per row (a row is appended whole or the
  // run stops with the reason), truncated back to the resume point when a run resumes.
  void start_episode_log() { csv_ = std::make_unique<EpisodeLog>(dir_.file("episodes.csv")); }

  void announce_fault_injection() {
    if (inject_.applies_to(dir_.path()))
      log("warning: test fault injection (SLOWFEAT_TEST_INJECT_NAN): a NaN goes into the weights after episode " +
          std::to_string(inject_.episode));
  }

  const float* features_of(const sim::Frame& f, std::vector<float>& dst) {
    if (!shape_.extra) return nullptr;
    const uint8_t* p = f.data();
    features_->compute(&p, 1, dst.data());
    return dst.data();
  }

  // Episode `episode` (0-based) of the schedule, played by the agent as it learns.
  EpisodeRecord play_and_learn(uint32_t episode) {
    const uint32_t k = shape_.extra;
    const TrainingEpisode setup = episodes_->at(episode);
    const sim::ResetResult start = env_.reset(setup.config, setup.env_seed);
    const float* extra = features_of(start.obs, extra_now_);
    if (k)
      if (auto f = first_non_finite("transferred features", extra, k)) numerical_fault(episode + 1, *f);
    agent_.begin_episode(start.obs.data(), extra);
    EpisodeRecord r;
    r.config_index = setup.index;
    r.blocked = start.info.path_blocked;
    double loss_sum = 0.0, norm_sum = 0.0;
    uint32_t trained = 0;
    for (;;) {
      const uint32_t a = agent_.act(env_.frame().data(), extra);
      const sim::StepResult s = env_.step(static_cast<int>(a));
      r.ret += s.reward;
      const float* next_extra = features_of(s.obs, extra_next_);
      if (k)
        if (auto f = first_non_finite("transferred features", next_extra, k)) numerical_fault(episode + 1, *f);
      const uint64_t g = agent_.grad_steps();
      agent_.observe(a, static_cast<float>(s.reward), s.obs.data(), next_extra, s.terminated);
      if (agent_.grad_steps() != g) {
        const float loss = agent_.last_loss(), norm = agent_.last_grad_norm();
        if (!std::isfinite(loss)) numerical_fault(episode + 1, NonFinite{"loss", NonFinite::kScalar, std::isnan(loss)});
        if (!std::isfinite(norm))
          numerical_fault(episode + 1, NonFinite{"gradient norm", NonFinite::kScalar, std::isnan(norm)});
        loss_sum += loss;
        norm_sum += norm;
        ++trained;
      }
      if (k) extra_now_.swap(extra_next_), extra = extra_now_.data();
      if (s.terminated || s.truncated) {
        r.reached = s.terminated;
        break;
      }
    }
    last_extra_ = extra;
    r.mean_loss = trained ? loss_sum / trained : 0.0;
    r.mean_grad_norm = trained ? norm_sum / trained : 0.0;
    return r;
  }

  // Weights and activations, once per episode (numeric_faults.h): before any checkpoint.
  void check_numbers_after(uint32_t episode) {
    if (inject_.applies_to(dir_.path()) && episode == inject_.episode)
      agent_.online()[shape_.tensor_offset(6)] = std::numeric_limits<float>::quiet_NaN();
    if (auto f = first_non_finite_param("online network tensor", shape_, agent_.online())) numerical_fault(episode, *f);
    agent_.greedy(env_.frame().data(), last_extra_, q_check_.data());
    if (auto f = first_non_finite("Q-values of the episode's last frame", q_check_.data(), q_check_.size()))
      numerical_fault(episode, *f);
  }

  // A numerical fault stops the run: the learner as it is (without the replay) goes to
  // state/diagnostic-E.sfb for inspection, the message names the tensor and the step.
  [[noreturn]] void numerical_fault(uint32_t episode, const NonFinite& f) {
    const std::string diag = dir_.file("state/diagnostic-" + std::to_string(episode) + ".sfb");
    std::vector<uint8_t> b(rl::DqnAgent::state_blob_bytes(shape_, dqn_, false));
    const Result<size_t> n = agent_.save(Span<uint8_t>(b.data(), b.size()), false);
    host::make_directories(dir_.file("state"));
    if (n.is_ok()) host::write_file_atomic(diag, b.data(), n.value());
    throw std::runtime_error("numerical fault in episode " + std::to_string(episode) + ", environment step " +
                             std::to_string(agent_.env_steps()) + ", gradient step " +
                             std::to_string(agent_.grad_steps()) + ": " + f.describe() +
                             (n.is_ok() ? " (learner saved to " + diag + ")" : " (the learner could not be saved)"));
  }

  void log_episode(uint32_t episode, const EpisodeRecord& r) {
    const auto now = Clock::now();
    wall_now_ = wall_before_ + std::chrono::duration<double>(now - started_).count();
    char row[512];
    std::snprintf(row, sizeof(row), "%u,%lld,%d,%d,%.6f,%d,%.6f,%.6g,%.6g,%llu,%llu,%.3f\n", episode,
                  static_cast<long long>(r.config_index), r.blocked ? 1 : 0, env_.info().step, r.ret,
                  r.reached ? 1 : 0, static_cast<double>(agent_.epsilon()), r.mean_loss, r.mean_grad_norm,
                  static_cast<unsigned long long>(agent_.env_steps()),
                  static_cast<unsigned long long>(agent_.grad_steps()), wall_now_);
    csv_->append(row);
    recent_returns_.push_back(r.ret);
    recent_reached_.push_back(r.reached ? 1 : 0);
    recent_wall_.push_back(std::chrono::duration<double>(now - last_episode_end_).count());
    last_episode_end_ = now;
    if (recent_returns_.size() > 50) recent_returns_.pop_front(), recent_reached_.pop_front(), recent_wall_.pop_front();
  }

  void write_checkpoints_after(uint32_t episode) {
    if (episode % config_.checkpoint_every == 0 || episode == config_.episodes) write_model(episode);
    const bool stopping = hooks_.stop && hooks_.stop->load();
    // (No state after the last episode: the run is complete and its states are removed.)
    if ((episode % config_.resume_every == 0 && episode < config_.episodes) || stopping)
      write_state(episode, wall_now_);
  }

  void write_state(uint32_t episode, double train_wall) {
    if (state_buffer_.empty()) state_buffer_.resize(rl::DqnAgent::state_blob_bytes(shape_, dqn_, true));
    const Result<size_t> n = agent_.save(Span<uint8_t>(state_buffer_.data(), state_buffer_.size()), true);
    if (!n.is_ok()) throw std::runtime_error(std::string("saving the learner: ") + n.status().message());
    host::make_directories(dir_.file("state"));
    const std::string path = dir_.file(RunDir::resume_name(episode));
    // The log's rows up to this state reach the disk before the state does.
    csv_->flush();
    nlohmann::json meta = {{"episode", episode}, {"train_wall_s", train_wall}};
    // The state first, then its note of the wall time: a failed or killed write never leaves
    // a note without its state (a state without its note only loses the wall-time count).
    host::write_file_atomic(path, state_buffer_.data(), n.value());
    host::write_text_atomic(state_meta_name(path), meta.dump() + "\n");
    // Keep the newest two: the previous one is the fallback if this one is ever torn.
    const std::vector<CheckpointFile> all = dir_.resume_states();
    for (size_t i = 0; i + 2 < all.size(); ++i) {
      fs::remove(state_meta_name(all[i].path));  // the note first: a kill between leaves a state, not a lone note
      fs::remove(all[i].path);
    }
  }

  void write_model(uint32_t episode) {
    host::make_directories(dir_.file("checkpoints"));
    host::CnnModel m;
    m.shape = shape_;
    m.params.assign(agent_.online(), agent_.online() + shape_.param_floats());
    host::write_cnn_model(dir_.file(RunDir::checkpoint_name(episode)), m);
  }

  void report_progress(uint32_t episode) {
    if (!hooks_.progress) return;
    double mean_ret = 0, mean_wall = 0;
    int reached_n = 0;
    for (size_t i = 0; i < recent_returns_.size(); ++i)
      mean_ret += recent_returns_[i], mean_wall += recent_wall_[i], reached_n += recent_reached_[i];
    mean_ret /= recent_returns_.size();
    mean_wall /= recent_wall_.size();
    const double this_wall = std::chrono::duration<double>(last_episode_end_ - started_).count();
    const double sps = this_wall > 0 ? (agent_.env_steps() - steps_at_start_) / this_wall : 0.0;
    char line[256];
    std::snprintf(line, sizeof(line),
                  "train %s seed %llu: episode %u/%u  %.0f steps/s  eps %.3f  last %zu: return %.2f reached %.0f%%  ETA %s",
                  config_.task.c_str(), static_cast<unsigned long long>(config_.seed), episode, config_.episodes, sps,
                  static_cast<double>(agent_.epsilon()), recent_returns_.size(), mean_ret,
                  100.0 * reached_n / recent_returns_.size(),
                  host::format_duration(mean_wall * (config_.episodes - episode)).c_str());
    hooks_.progress->update(line, episode == config_.episodes);
  }

  // The outcome; after the last episode train_summary.json, and the resume states go.
  TrainOutcome finish(uint32_t episode) {
    out_.episodes_done = episode;
    out_.env_steps = agent_.env_steps();
    out_.grad_steps = agent_.grad_steps();
    out_.wall_s = std::chrono::duration<double>(Clock::now() - started_).count();
    out_.train_wall_s = wall_before_ + out_.wall_s;
    if (episode == config_.episodes && !out_.interrupted) {
      csv_->flush();
      nlohmann::json summary = {{"episodes", episode},
                                {"env_steps", agent_.env_steps()},
                                {"grad_steps", agent_.grad_steps()},
                                {"train_wall_s", out_.train_wall_s},
                                {"env_steps_per_s", out_.train_wall_s > 0 ? agent_.env_steps() / out_.train_wall_s : 0.0},
                                {"final_checkpoint", RunDir::checkpoint_name(episode)}};
      host::write_text_atomic(dir_.file("train_summary.json"), summary.dump(2) + "\n");
      // The resume states (the replay makes them ~0.6 GB) are not needed once training ended.
      remove_resume_files(dir_);
      out_.completed = true;
    }
    return out_;
  }

  const TrainConfig& config_;
  RunDir& dir_;
  const TrainHooks& hooks_;
  const Clock::time_point started_;
  TrainOutcome out_;
  rl::DqnConfig dqn_;
  nn::CnnShape shape_;
  std::unique_ptr<SourceFeatures> features_;
  sim::ConfigSets sets_;
  std::unique_ptr<TrainingEpisodes> episodes_;
  std::unique_ptr<host::ThreadPool> pool_;
  std::vector<uint8_t> memory_;
  std::unique_ptr<Arena> arena_;
  rl::DqnAgent agent_;
  std::unique_ptr<EpisodeLog> csv_;
  std::vector<uint8_t> state_buffer_;
  std::vector<float> extra_now_, extra_next_, q_check_;
  const float* last_extra_ = nullptr;
  const NanInjection inject_ = NanInjection::from_environment();
  sim::Env env_;
  double wall_before_ = 0.0, wall_now_ = 0.0;
  uint64_t steps_at_start_ = 0;
  Clock::time_point last_episode_end_;
  std::deque<double> recent_returns_, recent_wall_;
  std::deque<int> recent_reached_;
};

}  // namespace

TrainOutcome train(const TrainConfig& config, RunDir& dir, const TrainHooks& hooks) {
  return DqnTrainingRun(config, dir, hooks).run();
}

}  // namespace experiment
}  // namespace sf
