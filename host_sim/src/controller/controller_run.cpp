#include "slowfeat/controller/controller_run.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "slowfeat/core/blob.h"
#include "slowfeat/core/fpu.h"
#include "slowfeat/deploy/frame_recorder.h"
#include "slowfeat/experiment/policy.h"
#include "slowfeat/experiment/seeds.h"
#include "slowfeat/host/files.h"
#include "slowfeat/sim/config_files.h"
#include "slowfeat/sim/config_sampler.h"

namespace fs = std::filesystem;

namespace sf {
namespace experiment {
namespace {

using Clock = std::chrono::steady_clock;

bool is_int8_blob(const std::string& path) {
  const std::vector<uint8_t> b = host::read_file(path);
  return BlobReader::open(Span<const uint8_t>(b.data(), b.size()), quant::kQuantBlobKind).is_ok();
}

void check(const Status& s, const std::string& what) {
  if (!s.is_ok()) throw std::runtime_error(what + ": " + s.message());
}

// The host's side of an episode: this process's agent.
class LocalStepper final : public ControllerStepper {
 public:
  explicit LocalStepper(rl::SlowFeatureAgent& a) : agent_(a) {}
  uint32_t begin(const uint8_t* frame) override {
    uint32_t a = 0;
    check(agent_.begin_episode(frame, &a), "controller");
    return a;
  }
  uint32_t step(float reward, const uint8_t* frame, bool terminated, bool episode_end, bool* trained) override {
    uint32_t a = 0;
    check(agent_.step(reward, frame, terminated, episode_end, &a, trained), "controller");
    return a;
  }

 private:
  rl::SlowFeatureAgent& agent_;
};

// Greedy actions of a checkpoint (the firmware's path: int8 backbone, snapshot, head).
class ControllerPolicy final : public BatchPolicy {
 public:
  ControllerPolicy(std::shared_ptr<const deploy::QuantPolicyHost> backbone, const rl::SlowFeatureLearnerConfig& c,
                   const std::string& checkpoint)
      : backbone_(std::move(backbone)), agent_(backbone_->policy(), c, 0) {
    const std::vector<uint8_t> bytes = host::read_file(checkpoint);
    check(agent_.agent().learner().load_policy(Span<const uint8_t>(bytes.data(), bytes.size())), checkpoint);
  }
  std::string name() const override { return "controller"; }
  uint32_t max_batch() const override { return UINT32_MAX; }
  void act(uint32_t n, const uint8_t* const* frames, const sim::Info* const*, Pcg32*, uint32_t* actions) override {
    for (uint32_t i = 0; i < n; ++i) check(agent_.agent().greedy(frames[i], &actions[i]), "controller policy");
  }

 private:
  std::shared_ptr<const deploy::QuantPolicyHost> backbone_;
  HostControllerAgent agent_;
};

// Rewrites episodes.csv to its header alone (a controller run restarts from episode 0).
void reset_log(const std::string& path) { host::write_text_atomic(path, std::string(kEpisodeLogHeader) + "\n"); }

}  // namespace

ControllerBackbone resolve_controller_backbone(const TrainConfig& c, const std::string& backbone_out) {
  const std::string& src = c.transfer.source;
  ControllerBackbone out;
  TransferInputs& t = out.inputs;
  t.mode = "controller";
  t.k = c.controller.k;
  std::error_code ec;
  std::string blob;
  if (fs::is_directory(src, ec) && fs::exists(src + "/policy.sfb", ec) && !fs::exists(src + "/run.json", ec))
    blob = src + "/policy.sfb";  // an export directory
  else if (fs::is_regular_file(src, ec) && is_int8_blob(src))
    blob = src;
  if (!blob.empty()) {
    t.source_model = t.backbone = fs::absolute(blob).string();
    t.source_id = t.backbone_id = host::file_content_id(blob);
    out.policy = deploy::QuantPolicyHost::read(t.backbone);
  } else {
    // A run's best checkpoint, a float model file, or a state_dict .npy directory.
    t.source_model = fs::exists(src + "/0.weight.npy", ec) ? fs::absolute(src).string() : resolve_source_model(src);
    t.source_id = host::file_content_id(t.source_model);
    deploy::PolicySource ps;
    ps.weights = t.source_model;
    ps.how = "transfer.source";
    const deploy::FloatPolicyHost f = deploy::load_float_policy(ps);
    if (f.net.shape.extra)
      throw std::runtime_error("transfer.source '" + src + "': a network with " + std::to_string(f.net.shape.extra) +
                               " extra inputs cannot be a controller backbone (give a source trained without transfer)");
    deploy::RecordOptions r;
    r.frames_per_task = c.controller.calibration_frames;
    r.seed = c.controller.calibration_seed;
    const deploy::Frames frames = deploy::record_frames(r).frames;
    out.policy = deploy::QuantPolicyHost::quantize(f, deploy::calibrate(f, frames, {}));
    out.unwritten = out.policy.blob();
    t.backbone = fs::absolute(backbone_out).string();
    t.backbone_id = host::content_id(out.unwritten);
  }
  const quant::QuantPolicy& q = out.policy.policy();
  if (q.transfer || q.net.shape.extra)
    throw std::runtime_error("transfer.source: " + t.source_model + " is a transfer policy; a controller backbone is a plain source network");
  // Every setting checked against the backbone before anything is written.
  (void)controller_learner_config(c, q.net.shape.hidden, q.net.fc1.output);
  return out;
}

void write_backbone(const ControllerBackbone& b) {
  if (!b.unwritten.empty()) host::write_file_atomic(b.inputs.backbone, b.unwritten.data(), b.unwritten.size());
}

deploy::QuantPolicyHost load_backbone(const TransferInputs& t) {
  if (t.backbone.empty()) throw std::runtime_error("controller run: run.json names no int8 backbone");
  if (host::file_content_id(t.backbone) != t.backbone_id)
    throw std::runtime_error("controller run: the int8 backbone " + t.backbone + " changed since the run started");
  return deploy::QuantPolicyHost::read(t.backbone);
}

rl::SlowFeatureLearnerConfig controller_learner_config(const TrainConfig& c, uint32_t state_dim, const quant::ActQuant& q) {
  const ControllerSettings& k = c.controller;
  if (k.k > state_dim)
    throw std::invalid_argument("controller.k = " + std::to_string(k.k) + " exceeds the backbone's " +
                                std::to_string(state_dim) + " hidden units");
  rl::SlowFeatureLearnerConfig l;
  l.state_dim = state_dim;
  l.state_quant = q;
  l.incsfa.input_dim = state_dim;
  l.incsfa.output_dim = k.k;
  l.incsfa.whitening_dim = k.whitening < state_dim ? k.whitening : state_dim;
  l.incsfa.amnesic_m = k.amnesic_m;
  l.incsfa.mca_eta = k.mca_eta;
  l.head.features = k.k;
  l.head.hidden = k.hidden;
  l.head.actions = sim::kNumActions;
  l.head.batch = k.batch;
  l.head.gamma = c.dqn.gamma;
  l.head.adam = c.dqn.adam;
  l.head.huber_delta = c.dqn.huber_delta;
  l.head.grad_clip_norm = c.dqn.grad_clip_norm;
  l.head.target_update_every = k.target_update_every;
  l.train_every = k.train_every;
  l.learning_starts = k.learning_starts;
  l.snapshot_every = k.snapshot_every;
  l.epsilon.start = c.dqn.epsilon_start;
  l.epsilon.end = c.dqn.epsilon_end;
  l.epsilon.decay_steps = c.epsilon_decay_steps();
  if (k.replay) {
    l.replay_capacity = k.replay;
    return l;
  }
  // The largest ring within the learner arena (the arena grows with the ring).
  uint32_t lo = k.batch, hi = 1u << 26;
  l.replay_capacity = lo;
  if (rl::SlowFeatureLearner::arena_bytes(l) > k.learner_arena_bytes)
    throw std::invalid_argument("controller.learner_arena_bytes = " + std::to_string(k.learner_arena_bytes) +
                                " does not hold the learner with a ring of controller.batch transitions (" +
                                std::to_string(rl::SlowFeatureLearner::arena_bytes(l)) + " bytes)");
  while (lo < hi) {
    const uint32_t mid = lo + (hi - lo + 1) / 2;
    l.replay_capacity = mid;
    if (rl::SlowFeatureLearner::arena_bytes(l) <= k.learner_arena_bytes)
      lo = mid;
    else
      hi = mid - 1;
  }
  l.replay_capacity = lo;
  return l;
}

ControllerGenerators controller_generators(uint64_t seed) {
  return {derive_generator(seed, Purpose::kWeights), derive_generator(seed, Purpose::kAgent),
          derive_generator(seed, Purpose::kActing)};
}

HostControllerAgent::HostControllerAgent(const quant::QuantPolicy& backbone, const rl::SlowFeatureLearnerConfig& c,
                                         uint64_t seed)
    : inference_memory_((quant::PolicyRunner::arena_bytes(backbone, quant::best_kernel_path()) + 7) / 8),
      learner_memory_(rl::SlowFeatureLearner::arena_bytes(c) / 8 + 1),
      learner_arena_(learner_memory_.data(), learner_memory_.size() * 8) {
  ControllerGenerators g = controller_generators(seed);
  check(agent_.init(backbone,
                    Span<uint8_t>(reinterpret_cast<uint8_t*>(inference_memory_.data()), inference_memory_.size() * 8),
                    quant::best_kernel_path(), c, learner_arena_, g.init, g.replay, g.act),
        "controller learner");
}

EpisodeLearned learn_episode(sim::Env& env, const TrainingEpisode& setup, ControllerStepper& stepper) {
  EpisodeLearned out;
  const sim::ResetResult start = env.reset(setup.config, setup.env_seed);
  out.blocked = start.info.path_blocked;
  uint32_t a = stepper.begin(start.obs.data());
  for (;;) {
    const sim::StepResult s = env.step(static_cast<int>(a));
    const float r = static_cast<float>(s.reward);
    out.ret += s.reward;
    out.actions.push_back(static_cast<uint8_t>(a));
    out.rewards.push_back(r);
    ++out.steps;
    const bool end = s.terminated || s.truncated;
    bool trained = false;
    a = stepper.step(r, s.obs.data(), s.terminated, end, &trained);
    out.trained += trained ? 1 : 0;
    if (end) {
      out.reached = s.terminated;
      return out;
    }
  }
}

TrainOutcome train_controller(const TrainConfig& config, RunDir& dir, const TrainHooks& hooks) {
  const auto started = Clock::now();
  auto log = [&](const std::string& m) {
    if (hooks.log) hooks.log(m);
  };
  validate(config, "settings");
  TrainConfig absolute = config;
  absolute.transfer = absolute_paths(config.transfer);
  const nlohmann::json resolved = to_json(absolute);

  // A new run checks its source and settings before it creates anything.
  std::unique_ptr<ControllerBackbone> fresh;
  if (!dir.has_manifest())
    fresh = std::make_unique<ControllerBackbone>(resolve_controller_backbone(absolute, dir.file("backbone.sfb")));
  dir.create_and_lock();
  TransferInputs inputs;
  if (dir.has_manifest()) {
    const nlohmann::json stored = dir.read_manifest();
    dir.check_same_job("train", identity_of(resolved), identity_of(stored["config"]));
    inputs = transfer_inputs_from_json(stored.at("transfer_inputs"));
    check_unchanged(inputs, dir.path());
  } else {
    // The backbone first (a float source is quantised into the run), then the manifest.
    write_backbone(*fresh);
    inputs = fresh->inputs;
    dir.write_manifest("train", resolved, {{"transfer_inputs", to_json(inputs)}});
  }
  TrainOutcome out;
  if (dir.exists("train_summary.json")) {
    out.completed = out.already_complete = true;
    out.episodes_done = config.episodes;
    return out;
  }
  dir.remove_temporaries();
  const deploy::QuantPolicyHost backbone = load_backbone(inputs);
  const quant::QuantPolicy& bp = backbone.policy();
  const rl::SlowFeatureLearnerConfig lc = controller_learner_config(config, bp.net.shape.hidden, bp.net.fc1.output);

  const sim::ConfigSets sets = config_sets_of(config, &dir);
  const TrainingEpisodes episodes(config.task_enum(), config.seed, &sets);

  // No resume state: whatever an interrupted invocation left is recomputed from episode 0.
  for (const CheckpointFile& c : dir.checkpoints()) fs::remove(c.path);
  if (dir.exists("episodes.csv") && fs::file_size(dir.file("episodes.csv")) > std::string(kEpisodeLogHeader).size() + 1)
    log("restarting " + dir.path() + " from episode 0 (a controller run keeps no resume state; it takes minutes)");
  reset_log(dir.file("episodes.csv"));
  EpisodeLog csv(dir.file("episodes.csv"));

  enable_flush_to_zero();
  HostControllerAgent host_agent(bp, lc, config.seed);
  rl::SlowFeatureAgent& agent = host_agent.agent();
  LocalStepper stepper(agent);
  std::vector<uint8_t> blob(rl::SlowFeatureLearner::policy_blob_bytes(agent.learner().config()));
  auto write_model = [&](uint32_t ep) {
    const Result<size_t> n = agent.learner().save_policy(Span<uint8_t>(blob.data(), blob.size()));
    if (!n.is_ok()) {
      log("warning: no checkpoint at episode " + std::to_string(ep) + " (" + n.status().message() +
          "; learning starts after controller.learning_starts = " + std::to_string(config.controller.learning_starts) +
          " steps)");
      return;
    }
    host::make_directories(dir.file("checkpoints"));
    host::write_file_atomic(dir.file(RunDir::checkpoint_name(ep)), blob.data(), n.value());
  };
  log("controller: IncSFA D=" + std::to_string(lc.state_dim) + " K<=" + std::to_string(lc.incsfa.whitening_dim) +
      " k=" + std::to_string(lc.head.features) + ", head k->" + std::to_string(lc.head.hidden) + "->9, ring " +
      std::to_string(lc.replay_capacity) + " transitions, learner arena " +
      std::to_string(rl::SlowFeatureLearner::arena_bytes(lc)) + " bytes");

  sim::Env env;
  std::deque<double> recent_returns, recent_wall;
  std::deque<int> recent_reached;
  auto last_end = Clock::now();
  uint64_t env_steps = 0, grad_steps = 0;
  uint32_t episode = 0;
  char row[512];
  while (episode < config.episodes) {
    if (hooks.stop && hooks.stop->load()) {
      out.interrupted = true;
      break;
    }
    const TrainingEpisode setup = episodes.at(episode);
    const float eps = agent.learner().epsilon();
    const uint64_t g0 = agent.learner().head().grad_steps();
    const EpisodeLearned p = learn_episode(env, setup, stepper);
    ++episode;
    env_steps += p.steps;
    grad_steps = agent.learner().head().grad_steps();
    const float loss = agent.learner().head().last_loss(), norm = agent.learner().head().last_grad_norm();
    if (!std::isfinite(loss) || !std::isfinite(norm))
      throw std::runtime_error("numerical fault in episode " + std::to_string(episode) + ", environment step " +
                               std::to_string(env_steps) + ": the head's " + (std::isfinite(loss) ? "gradient norm" : "loss") +
                               " is not finite");
    const auto now = Clock::now();
    const double wall = std::chrono::duration<double>(now - started).count();
    const bool trained = grad_steps != g0;
    std::snprintf(row, sizeof(row), "%u,%lld,%d,%u,%.6f,%d,%.6f,%.6g,%.6g,%llu,%llu,%.3f\n", episode,
                  static_cast<long long>(setup.index), p.blocked ? 1 : 0, p.steps, p.ret, p.reached ? 1 : 0,
                  static_cast<double>(eps), trained ? loss : 0.0, trained ? norm : 0.0,
                  static_cast<unsigned long long>(env_steps), static_cast<unsigned long long>(grad_steps), wall);
    csv.append(row);
    if (episode % config.checkpoint_every == 0 || episode == config.episodes) write_model(episode);

    recent_returns.push_back(p.ret);
    recent_reached.push_back(p.reached ? 1 : 0);
    recent_wall.push_back(std::chrono::duration<double>(now - last_end).count());
    last_end = now;
    if (recent_returns.size() > 50) recent_returns.pop_front(), recent_reached.pop_front(), recent_wall.pop_front();
    if (hooks.progress) {
      double mean_ret = 0, mean_wall = 0;
      int reached_n = 0;
      for (size_t i = 0; i < recent_returns.size(); ++i)
        mean_ret += recent_returns[i], mean_wall += recent_wall[i], reached_n += recent_reached[i];
      mean_ret /= recent_returns.size();
      mean_wall /= recent_wall.size();
      char line[256];
      std::snprintf(line, sizeof(line),
                    "train controller %s seed %llu: episode %u/%u  %.0f steps/s  eps %.3f  last %zu: return %.2f "
                    "reached %.0f%%  ETA %s",
                    config.task.c_str(), static_cast<unsigned long long>(config.seed), episode, config.episodes,
                    wall > 0 ? env_steps / wall : 0.0, static_cast<double>(agent.learner().epsilon()),
                    recent_returns.size(), mean_ret, 100.0 * reached_n / recent_returns.size(),
                    host::format_duration(mean_wall * (config.episodes - episode)).c_str());
      hooks.progress->update(line, episode == config.episodes);
    }
  }
  out.episodes_done = episode;
  out.env_steps = env_steps;
  out.grad_steps = grad_steps;
  out.wall_s = out.train_wall_s = std::chrono::duration<double>(Clock::now() - started).count();
  if (episode == config.episodes && !out.interrupted) {
    csv.flush();
    nlohmann::json summary = {{"episodes", episode},
                              {"env_steps", env_steps},
                              {"grad_steps", grad_steps},
                              {"train_wall_s", out.train_wall_s},
                              {"env_steps_per_s", out.train_wall_s > 0 ? env_steps / out.train_wall_s : 0.0},
                              {"final_checkpoint", RunDir::checkpoint_name(episode)},
                              {"controller", controller_resources(config, bp)},
                              {"whitening_rank", agent.learner().incsfa().whitening_rank()},
                              {"learner_arena_high_water", host_agent.learner_arena_used()}};
    host::write_text_atomic(dir.file("train_summary.json"), summary.dump(2) + "\n");
    out.completed = true;
  }
  return out;
}

RunPolicies controller_run_policies(const RunDir& dir) {
  const nlohmann::json m = dir.read_manifest();
  const TrainConfig config = train_config_from_json(m.at("config"), dir.file("run.json"));
  const TransferInputs t = transfer_inputs_from_json(m.at("transfer_inputs"));
  auto backbone = std::make_shared<const deploy::QuantPolicyHost>(load_backbone(t));
  const quant::QuantPolicy& bp = backbone->policy();
  rl::SlowFeatureLearnerConfig lc = controller_learner_config(config, bp.net.shape.hidden, bp.net.fc1.output);
  lc.replay_capacity = lc.head.batch;  // acting only: the ring is never filled
  RunPolicies out;
  out.factory = [backbone, lc](const CheckpointFile& f) -> std::unique_ptr<BatchPolicy> {
    return std::make_unique<ControllerPolicy>(backbone, lc, f.path);
  };
  return out;
}

nlohmann::json controller_resources(const TrainConfig& c, const quant::QuantPolicy& backbone) {
  const rl::SlowFeatureLearnerConfig l = controller_learner_config(c, backbone.net.shape.hidden, backbone.net.fc1.output);
  const uint64_t d = l.state_dim, kw = l.incsfa.whitening_dim, k = l.head.features, h = l.head.hidden,
                 a = l.head.actions, b = l.head.batch;
  const uint64_t head_params = rl::FeatureDqn::param_floats(l.head);
  const uint64_t incsfa_state = kw * d + k * kw + d;  // CCIPCA vectors, MCA vectors, mean
  // Multiply-accumulates of the loops (incsfa.cpp, slow_feature_learner.cpp, feature_dqn.cpp):
  // IncSFA per sample: r.v, u.v, v update, deflation (4 D per component) + MCA (2 K per
  // feature); a gradient step: 2B projections of k x D, the head forward on s and s' (target)
  // and backward (about twice a forward).
  const uint64_t head_fwd = h ? k * h + h * a : k * a;
  const uint64_t incsfa_macs = 4 * d * kw + 2 * k * kw;
  const uint64_t grad_macs = 2 * b * k * d + 4 * b * head_fwd + 4 * head_params;
  const size_t inference = quant::PolicyRunner::plan_for(backbone, quant::KernelPath::kArmDsp).total_bytes;
  const size_t learner = rl::SlowFeatureLearner::arena_bytes(l);
  const size_t frame = backbone.net.shape.frame_bytes();
  return {{"head_params", head_params},
          {"incsfa_state_floats", incsfa_state},
          {"learnable_params", head_params + incsfa_state},
          {"ring_transitions", l.replay_capacity},
          {"learner_arena_bytes", learner},
          {"inference_arena_bytes", inference},
          {"frame_bytes", frame},
          {"ram_bytes", learner + inference + frame},
          {"backbone_macs", backbone.macs()},
          {"backbone_weight_bytes", backbone.weight_bytes()},
          {"incsfa_macs_per_step", incsfa_macs},
          {"gradient_step_macs", grad_macs},
          {"macs_per_step", backbone.macs() + incsfa_macs + grad_macs / l.train_every}};
}

TrainOutcome train_run(const TrainConfig& config, RunDir& dir, const TrainHooks& hooks) {
  return config.transfer.mode == "controller" ? train_controller(config, dir, hooks) : train(config, dir, hooks);
}

RunPolicies policies_of_run(const RunDir& dir, uint32_t batch) {
  const nlohmann::json m = dir.read_manifest();
  if (m.contains("transfer_inputs") && m["transfer_inputs"].value("mode", "") == "controller")
    return controller_run_policies(dir);
  return run_policies(dir, batch);
}

}  // namespace experiment
}  // namespace sf
