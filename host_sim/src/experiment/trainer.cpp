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
#include "slowfeat/host/config_files.h"
#include "slowfeat/host/files.h"
#include "slowfeat/host/net_io.h"
#include "slowfeat/host/thread_pool.h"
#include "slowfeat/rl/dqn.h"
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

}  // namespace

TrainOutcome train(const TrainConfig& config, RunDir& dir, const TrainHooks& hooks) {
  const auto started = Clock::now();
  auto log = [&](const std::string& m) {
    if (hooks.log) hooks.log(m);
  };
  validate(config, "settings");
  TrainConfig absolute = config;
  absolute.transfer = absolute_paths(config.transfer);
  const sim::Task task = config.task_enum();
  const rl::DqnConfig dqn = config.resolved_dqn();
  const nlohmann::json resolved = to_json(absolute);
  // bf16 needs AVX512-BF16 on this host: refuse before the run directory is touched.
  const Status supported = nn::precision_supported(dqn.precision);
  if (!supported.is_ok()) throw std::invalid_argument("settings: dqn.precision = " + config.precision + ": " + supported.message());

  // A new run checks its transfer inputs before it creates anything.
  TransferInputs inputs;
  if (!dir.has_manifest()) inputs = resolve_transfer(absolute.transfer);
  dir.create_and_lock();
  if (dir.has_manifest()) {
    const nlohmann::json stored = dir.read_manifest();
    dir.check_same_job("train", identity_of(resolved), identity_of(stored["config"]));
    if (stored.contains("transfer_inputs")) {
      inputs = transfer_inputs_from_json(stored["transfer_inputs"]);
      check_unchanged(inputs, dir.path());
    }
  } else {
    dir.write_manifest("train", resolved, {{"transfer_inputs", to_json(inputs)}});
  }
  const std::unique_ptr<SourceFeatures> features = make_source_features(inputs, 1);
  nn::CnnShape shape = config.shape();
  if (features) shape = nn::with_extra(shape, features->k());
  TrainOutcome out;
  if (dir.exists("train_summary.json")) {
    // Killed between the summary and the removal of the resume states: finish the cleanup.
    remove_resume_files(dir);
    out.completed = out.already_complete = true;
    out.episodes_done = config.episodes;
    return out;
  }
  dir.remove_temporaries();

  const sim::ConfigSets sets = config_sets_of(config, &dir);
  const TrainingEpisodes source(task, config.seed, &sets);

  // The learner: every byte from one arena.
  enable_flush_to_zero();
  std::unique_ptr<host::ThreadPool> pool;
  if (config.threads > 1) pool = std::make_unique<host::ThreadPool>(config.threads);
  std::vector<uint8_t> memory(rl::DqnAgent::arena_bytes(shape, dqn));
  Arena arena(memory.data(), memory.size());
  rl::DqnAgent agent;
  Pcg32 init_rng = derive_generator(config.seed, Purpose::kWeights);
  const Status st = agent.init(shape, dqn, arena, init_rng, derive_generator(config.seed, Purpose::kAgent), pool.get());
  if (!st.is_ok()) throw std::runtime_error(std::string("learner: ") + st.message());

  // Resume from the newest intact state.
  double wall_before = 0.0;
  const std::vector<CheckpointFile> states = dir.resume_states();
  for (auto it = states.rbegin(); it != states.rend(); ++it) {
    std::vector<uint8_t> bytes;
    Status loaded(StatusCode::kIoError, "unreadable");
    try {
      bytes = host::read_file(it->path);
      loaded = agent.load(Span<const uint8_t>(bytes.data(), bytes.size()));
    } catch (const std::exception&) {
    }
    if (loaded.is_ok() && agent.episodes() != it->episode) loaded = Status(StatusCode::kCorrupt, "episode count differs from its name");
    if (!loaded.is_ok()) {
      log("warning: resume state " + it->path + " is unusable (" + loaded.message() + "); trying an older one");
      continue;
    }
    out.resumed_from = it->episode;
    try {
      wall_before = read_json_file(state_meta_name(it->path)).value("train_wall_s", 0.0);
    } catch (const std::exception&) {
    }
    log("resuming " + dir.path() + " from episode " + std::to_string(it->episode) + " (" + it->path + ")");
    break;
  }
  uint32_t episode = out.resumed_from;
  // Everything after the resume point is recomputed (identically): drop it.
  for (const CheckpointFile& c : dir.checkpoints())
    if (c.episode > episode) fs::remove(c.path);
  truncate_log(dir.file("episodes.csv"), episode);
  // episodes.csv is an append-only log: one write(2) per row (a row is appended whole or the
  // run stops with the reason), truncated back to the resume point above when a run resumes.
  EpisodeLog csv(dir.file("episodes.csv"));

  std::vector<uint8_t> state_buffer;
  auto write_state = [&](uint32_t ep, double train_wall) {
    if (state_buffer.empty()) state_buffer.resize(rl::DqnAgent::state_blob_bytes(shape, dqn, true));
    const Result<size_t> n = agent.save(Span<uint8_t>(state_buffer.data(), state_buffer.size()), true);
    if (!n.is_ok()) throw std::runtime_error(std::string("saving the learner: ") + n.status().message());
    host::make_directories(dir.file("state"));
    const std::string path = dir.file(RunDir::resume_name(ep));
    // The log's rows up to this state reach the disk before the state does.
    csv.flush();
    nlohmann::json meta = {{"episode", ep}, {"train_wall_s", train_wall}};
    // The state first, then its note of the wall time: a failed or killed write never leaves
    // a note without its state (a state without its note only loses the wall-time count).
    host::write_file_atomic(path, state_buffer.data(), n.value());
    host::write_text_atomic(state_meta_name(path), meta.dump() + "\n");
    // Keep the newest two: the previous one is the fallback if this one is ever torn.
    const std::vector<CheckpointFile> all = dir.resume_states();
    for (size_t i = 0; i + 2 < all.size(); ++i) {
      fs::remove(state_meta_name(all[i].path));  // the note first: a kill between leaves a state, not a lone note
      fs::remove(all[i].path);
    }
  };
  auto write_model = [&](uint32_t ep) {
    host::make_directories(dir.file("checkpoints"));
    host::CnnModel m;
    m.shape = shape;
    m.params.assign(agent.online(), agent.online() + shape.param_floats());
    host::write_cnn_model(dir.file(RunDir::checkpoint_name(ep)), m);
  };

  const uint32_t k = shape.extra;
  std::vector<float> extra_now(k), extra_next(k);
  const float* no_extra = nullptr;
  auto features_of = [&](const sim::Frame& f, std::vector<float>& dst) -> const float* {
    if (!k) return no_extra;
    const uint8_t* p = f.data();
    features->compute(&p, 1, dst.data());
    return dst.data();
  };

  // A numerical fault stops the run: the learner as it is (without the replay) goes to
  // state/diagnostic-E.sfb for inspection, the message names the tensor and the step.
  auto numerical_fault = [&](uint32_t ep, const NonFinite& f) {
    const std::string diag = dir.file("state/diagnostic-" + std::to_string(ep) + ".sfb");
    std::vector<uint8_t> b(rl::DqnAgent::state_blob_bytes(shape, dqn, false));
    const Result<size_t> n = agent.save(Span<uint8_t>(b.data(), b.size()), false);
    host::make_directories(dir.file("state"));
    if (n.is_ok()) host::write_file_atomic(diag, b.data(), n.value());
    throw std::runtime_error("numerical fault in episode " + std::to_string(ep) + ", environment step " +
                             std::to_string(agent.env_steps()) + ", gradient step " +
                             std::to_string(agent.grad_steps()) + ": " + f.describe() +
                             (n.is_ok() ? " (learner saved to " + diag + ")" : " (the learner could not be saved)"));
  };
  const NanInjection inject = NanInjection::from_environment();
  if (inject.applies_to(dir.path()))
    log("warning: test fault injection (SLOWFEAT_TEST_INJECT_NAN): a NaN goes into the weights after episode " +
        std::to_string(inject.episode));
  std::vector<float> q_check(shape.actions);

  sim::Env env;
  std::deque<double> recent_returns, recent_wall;
  std::deque<int> recent_reached;
  const uint64_t steps_at_start = agent.env_steps();
  auto last_episode_end = Clock::now();
  char row[512];
  while (episode < config.episodes) {
    if (hooks.stop && hooks.stop->load()) {
      out.interrupted = true;
      break;
    }
    const TrainingEpisode setup = source.at(episode);
    const sim::ResetResult start = env.reset(setup.config, setup.env_seed);
    const float* extra = features_of(start.obs, extra_now);
    if (k)
      if (auto f = first_non_finite("transferred features", extra, k)) numerical_fault(episode + 1, *f);
    agent.begin_episode(start.obs.data(), extra);
    const bool blocked = start.info.path_blocked;
    double ret = 0.0, loss_sum = 0.0, norm_sum = 0.0;
    uint32_t trained = 0;
    bool reached = false;
    for (;;) {
      const uint32_t a = agent.act(env.frame().data(), extra);
      const sim::StepResult s = env.step(static_cast<int>(a));
      ret += s.reward;
      const float* next_extra = features_of(s.obs, extra_next);
      if (k)
        if (auto f = first_non_finite("transferred features", next_extra, k)) numerical_fault(episode + 1, *f);
      const uint64_t g = agent.grad_steps();
      agent.observe(a, static_cast<float>(s.reward), s.obs.data(), next_extra, s.terminated);
      if (agent.grad_steps() != g) {
        const float loss = agent.last_loss(), norm = agent.last_grad_norm();
        if (!std::isfinite(loss)) numerical_fault(episode + 1, NonFinite{"loss", NonFinite::kScalar, std::isnan(loss)});
        if (!std::isfinite(norm)) numerical_fault(episode + 1, NonFinite{"gradient norm", NonFinite::kScalar, std::isnan(norm)});
        loss_sum += loss;
        norm_sum += norm;
        ++trained;
      }
      if (k) extra_now.swap(extra_next), extra = extra_now.data();
      if (s.terminated || s.truncated) {
        reached = s.terminated;
        break;
      }
    }
    ++episode;
    if (inject.applies_to(dir.path()) && episode == inject.episode)
      agent.online()[shape.tensor_offset(6)] = std::numeric_limits<float>::quiet_NaN();
    // Weights and activations, once per episode (numeric_faults.h): before any checkpoint.
    if (auto f = first_non_finite_param("online network tensor", shape, agent.online())) numerical_fault(episode, *f);
    agent.greedy(env.frame().data(), extra, q_check.data());
    if (auto f = first_non_finite("Q-values of the episode's last frame", q_check.data(), q_check.size()))
      numerical_fault(episode, *f);
    const auto now = Clock::now();
    const double wall = wall_before + std::chrono::duration<double>(now - started).count();
    std::snprintf(row, sizeof(row), "%u,%lld,%d,%d,%.6f,%d,%.6f,%.6g,%.6g,%llu,%llu,%.3f\n", episode,
                  static_cast<long long>(setup.index), blocked ? 1 : 0, env.info().step, ret, reached ? 1 : 0,
                  static_cast<double>(agent.epsilon()), trained ? loss_sum / trained : 0.0,
                  trained ? norm_sum / trained : 0.0, static_cast<unsigned long long>(agent.env_steps()),
                  static_cast<unsigned long long>(agent.grad_steps()), wall);
    csv.append(row);

    recent_returns.push_back(ret);
    recent_reached.push_back(reached ? 1 : 0);
    recent_wall.push_back(std::chrono::duration<double>(now - last_episode_end).count());
    last_episode_end = now;
    if (recent_returns.size() > 50) recent_returns.pop_front(), recent_reached.pop_front(), recent_wall.pop_front();

    if (episode % config.checkpoint_every == 0 || episode == config.episodes) write_model(episode);
    const bool stopping = hooks.stop && hooks.stop->load();
    // (No state after the last episode: the run is complete and its states are removed.)
    if ((episode % config.resume_every == 0 && episode < config.episodes) || stopping) write_state(episode, wall);

    if (hooks.progress) {
      double mean_ret = 0, mean_wall = 0;
      int reached_n = 0;
      for (size_t i = 0; i < recent_returns.size(); ++i)
        mean_ret += recent_returns[i], mean_wall += recent_wall[i], reached_n += recent_reached[i];
      mean_ret /= recent_returns.size();
      mean_wall /= recent_wall.size();
      const double this_wall = std::chrono::duration<double>(now - started).count();
      const double sps = this_wall > 0 ? (agent.env_steps() - steps_at_start) / this_wall : 0.0;
      char line[256];
      std::snprintf(line, sizeof(line),
                    "train %s seed %llu: episode %u/%u  %.0f steps/s  eps %.3f  last %zu: return %.2f reached %.0f%%  ETA %s",
                    config.task.c_str(), static_cast<unsigned long long>(config.seed), episode, config.episodes, sps,
                    static_cast<double>(agent.epsilon()), recent_returns.size(), mean_ret,
                    100.0 * reached_n / recent_returns.size(),
                    host::format_duration(mean_wall * (config.episodes - episode)).c_str());
      hooks.progress->update(line, episode == config.episodes);
    }
  }
  out.episodes_done = episode;
  out.env_steps = agent.env_steps();
  out.grad_steps = agent.grad_steps();
  out.wall_s = std::chrono::duration<double>(Clock::now() - started).count();
  out.train_wall_s = wall_before + out.wall_s;
  if (episode == config.episodes && !out.interrupted) {
    csv.flush();
    nlohmann::json summary = {{"episodes", episode},
                              {"env_steps", agent.env_steps()},
                              {"grad_steps", agent.grad_steps()},
                              {"train_wall_s", out.train_wall_s},
                              {"env_steps_per_s", out.train_wall_s > 0 ? agent.env_steps() / out.train_wall_s : 0.0},
                              {"final_checkpoint", RunDir::checkpoint_name(episode)}};
    host::write_text_atomic(dir.file("train_summary.json"), summary.dump(2) + "\n");
    // The resume states (the replay makes them ~0.6 GB) are not needed once training ended.
    remove_resume_files(dir);
    out.completed = true;
  }
  return out;
}

}  // namespace experiment
}  // namespace sf
