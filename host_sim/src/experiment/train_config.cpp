#include "slowfeat/experiment/train_config.h"

#include <stdexcept>

#include "slowfeat/nn/precision.h"
#include "slowfeat/sim/task.h"

namespace sf {
namespace experiment {

rl::DqnConfig TrainConfig::default_dqn() {
  // SPEC section 3 values, except three the paper leaves unstated, chosen by the learnability
  // study (docs/learning.md): with the paper's reward the action gaps are ~0.1, and a target
  // copied every 1,000 steps (250 gradient steps) chases its own noise; a 10,000-step period
  // and double-DQN targets learn faster and generalise better. Gaps that narrow also let the
  // greedy policy settle into loops on some seeds (half the test episodes stuck); advantage
  // learning at 0.9 widens them tenfold at the fixed point, and paired on two seeds it gained
  // 11 and 21 points of the path and freed the failing seed from its loops (docs/learning.md,
  // "Screen against the failure analysis").
  // epsilon_decay_steps 0 = auto (see epsilon_decay_steps()).
  rl::DqnConfig c;
  c.target_update_every = 10000;
  c.double_dqn = true;
  c.advantage_alpha = 0.9f;
  return c;
}

sim::Task TrainConfig::task_enum() const { return sim::parse_task(task, "task"); }

nn::CnnShape TrainConfig::shape() const { return network == "compact" ? nn::kCompactCnn : nn::kPaperCnn; }

uint64_t TrainConfig::epsilon_decay_steps() const {
  if (dqn.epsilon_decay_steps) return dqn.epsilon_decay_steps;
  const uint64_t budget = static_cast<uint64_t>(episodes) * sim::kMaxSteps;
  return budget / 4 ? budget / 4 : 1;
}

rl::DqnConfig TrainConfig::resolved_dqn() const {
  rl::DqnConfig c = dqn;
  c.epsilon_decay_steps = epsilon_decay_steps();
  c.tasks = threads;
  if (!nn::parse_precision(precision.c_str(), c.precision))
    throw std::invalid_argument("dqn.precision = '" + precision + "' is not fp32 or bf16");
  return c;
}

Settings settings_of(TrainConfig& c, const std::string& p) {
  Settings s;
  s.add(p + "task", &c.task, {"primary", "secondary"}, "task to learn (rectangle / L-shaped obstacle)");
  s.add(p + "episodes", &c.episodes, 1, 10000000, "training episodes (200 steps at most each)");
  s.add(p + "configs", &c.configs, 0, 1000000, "fixed training configurations, 0 = a fresh one every episode");
  s.add(p + "seed", &c.seed, 0, UINT64_MAX, "run seed: weights, exploration, replay sampling, episode seeds");
  s.add(p + "config_seed", &c.config_seed, 0, UINT64_MAX, "seed of the task's train/validation/test configuration sets");
  s.add(p + "network", &c.network, {"paper", "compact"}, "network configuration (models/README.md)");
  s.add(p + "threads", &c.threads, 1, 2, "tasks of one train step (results depend on it)");
  s.add(p + "checkpoint_every", &c.checkpoint_every, 1, 10000000, "episodes between model checkpoints");
  s.add(p + "resume_every", &c.resume_every, 1, 10000000, "episodes between resume states (learner + replay)");
  rl::DqnConfig& d = c.dqn;
  s.add(p + "dqn.replay_capacity", &d.replay_capacity, 1, 10000000, "replay buffer transitions");
  s.add(p + "dqn.batch", &d.batch, 2, 4096, "transitions per gradient step");
  s.add(p + "dqn.gamma", &d.gamma, 0.0, 1.0, "discount");
  s.add(p + "dqn.lr", &d.adam.lr, 0.0, 1.0, "Adam learning rate (no decay)");
  s.add(p + "dqn.adam_beta1", &d.adam.beta1, 0.0, 0.999999, "Adam beta1");
  s.add(p + "dqn.adam_beta2", &d.adam.beta2, 0.0, 0.999999, "Adam beta2");
  s.add(p + "dqn.adam_eps", &d.adam.eps, 0.0, 1.0, "Adam epsilon");
  s.add(p + "dqn.huber_delta", &d.huber_delta, 1e-6, 1e6, "Huber loss delta");
  s.add(p + "dqn.grad_clip", &d.grad_clip_norm, 0.0, 1e9, "gradient-norm clip (0 = off)");
  s.add(p + "dqn.learning_starts", &d.learning_starts, 0, UINT64_MAX, "environment steps before the first gradient step");
  s.add(p + "dqn.train_every", &d.train_every, 1, 1000, "environment steps per gradient step");
  s.add(p + "dqn.target_update_every", &d.target_update_every, 1, UINT64_MAX, "environment steps per target copy");
  s.add(p + "dqn.target_tau", &d.target_tau, 0.0, 1.0,
        "Polyak target: fraction moved toward the online weights per gradient step (0 = hard copies)");
  s.add(p + "dqn.reward_scale", &d.reward_scale, 1e-6, 1e6, "factor on stored rewards (the regression target's scale)");
  s.add(p + "dqn.epsilon_start", &d.epsilon_start, 0.0, 1.0, "exploration at step 0");
  s.add(p + "dqn.epsilon_end", &d.epsilon_end, 0.0, 1.0, "exploration after the decay");
  s.add(p + "dqn.epsilon_decay_steps", &d.epsilon_decay_steps, 0, UINT64_MAX,
        "steps of the linear decay, 0 = 25% of episodes x 200");
  s.add(p + "dqn.eval_epsilon", &d.eval_epsilon, 0.0, 1.0, "exploration of the evaluated policy");
  s.add(p + "dqn.double_dqn", &d.double_dqn, "double DQN targets");
  s.add(p + "dqn.n_step", &d.n_step, 1, 100, "n-step returns (1 = one-step DQN)");
  s.add(p + "dqn.advantage_alpha", &d.advantage_alpha, 0.0, 0.999,
        "advantage learning: target minus alpha x the action's gap below the greedy one (0 = off)");
  s.add(p + "dqn.precision", &c.precision, {"fp32", "bf16"},
        "train-step products: fp32, or bf16 with float32 master weights (AVX512-BF16 hosts; results differ)");
  EvaluationSettings& e = c.evaluation;
  s.add(p + "evaluation.validation_results", &e.validation_results, 1, 1000, "validation results per checkpoint");
  s.add(p + "evaluation.test_results", &e.test_results, 1, 1000, "test results per checkpoint");
  s.add(p + "evaluation.validation_configs", &e.validation_configs, 1, 100000, "configurations per validation result");
  s.add(p + "evaluation.test_configs", &e.test_configs, 1, 100000, "configurations per test result");
  TransferSettings& t = c.transfer;
  s.add(p + "transfer.mode", &t.mode, {"none", "full", "pca", "sfa", "incsfa", "controller"},
        "features of a frozen source network concatenated to the hidden layer; controller: the board's learner");
  s.add(p + "transfer.source", &t.source, {}, "source run directory (its best checkpoint) or model file");
  s.add(p + "transfer.projection", &t.projection, {}, "projection.sfb (or its directory) for pca, sfa, incsfa");
  ControllerSettings& k = c.controller;
  s.add(p + "controller.k", &k.k, 1, 1024, "controller: slow features (IncSFA outputs, the head's inputs)");
  s.add(p + "controller.whitening", &k.whitening, 1, 4096,
        "controller: most IncSFA whitening components (trimmed to the measured rank)");
  s.add(p + "controller.amnesic_m", &k.amnesic_m, 1.0, 1e12,
        "controller: IncSFA amnesic averaging, samples per unit of forgetting growth (MDP's default: 2000)");
  s.add(p + "controller.mca_eta", &k.mca_eta, 1e-6, 0.49, "controller: IncSFA minor-component learning rate");
  s.add(p + "controller.hidden", &k.hidden, 0, 4096, "controller: head hidden units (0 = linear head)");
  s.add(p + "controller.replay", &k.replay, 0, 10000000,
        "controller: transition ring; 0 = as many as controller.learner_arena_bytes holds");
  s.add(p + "controller.learner_arena_bytes", &k.learner_arena_bytes, 4096, 1u << 30,
        "controller: the learner's RAM on the board (sizes the ring when controller.replay = 0)");
  s.add(p + "controller.batch", &k.batch, 1, 4096, "controller: transitions per head gradient step");
  s.add(p + "controller.train_every", &k.train_every, 1, 1000, "controller: environment steps per gradient step");
  s.add(p + "controller.learning_starts", &k.learning_starts, 1, 100000000,
        "controller: environment steps before the first feature snapshot and gradient step");
  s.add(p + "controller.snapshot_every", &k.snapshot_every, 1, 100000000,
        "controller: environment steps between refreshes of the feature map");
  s.add(p + "controller.target_update_every", &k.target_update_every, 1, 100000000,
        "controller: head gradient steps per target copy");
  s.add(p + "controller.calibration_frames", &k.calibration_frames, 1, 100000,
        "controller: recorded frames per task to quantise a float source");
  s.add(p + "controller.calibration_seed", &k.calibration_seed, 0, UINT64_MAX,
        "controller: seed of the calibration recording");
  return s;
}

void validate(const TrainConfig& c, const std::string& what) {
  if (c.dqn.replay_capacity < c.dqn.batch)
    throw std::invalid_argument(what + ": dqn.replay_capacity (" + std::to_string(c.dqn.replay_capacity) +
                                ") is smaller than dqn.batch (" + std::to_string(c.dqn.batch) + ")");
  if (c.threads > c.dqn.batch) throw std::invalid_argument(what + ": threads exceeds dqn.batch");
  if (c.dqn.epsilon_end > c.dqn.epsilon_start)
    throw std::invalid_argument(what + ": dqn.epsilon_end exceeds dqn.epsilon_start");
  const TransferSettings& t = c.transfer;
  if (t.mode == "none" && (!t.source.empty() || !t.projection.empty()))
    throw std::invalid_argument(what + ": transfer.source / transfer.projection given but transfer.mode is none");
  if (t.mode != "none" && t.source.empty())
    throw std::invalid_argument(what + ": transfer.mode " + t.mode + " needs transfer.source (--source SOURCE_RUN)");
  if (t.mode == "full" && !t.projection.empty())
    throw std::invalid_argument(what + ": transfer.mode full uses the hidden layer itself: no transfer.projection");
  if (t.mode == "controller" && !t.projection.empty())
    throw std::invalid_argument(what + ": transfer.mode controller learns its projection online: no transfer.projection");
  if (t.mode == "controller" && c.controller.k > c.controller.whitening)
    throw std::invalid_argument(what + ": controller.k (" + std::to_string(c.controller.k) +
                                ") exceeds controller.whitening (" + std::to_string(c.controller.whitening) + ")");
  if (t.mode == "controller" && c.controller.replay != 0 && c.controller.replay < c.controller.batch)
    throw std::invalid_argument(what + ": controller.replay is smaller than controller.batch");
  if ((t.mode == "pca" || t.mode == "sfa" || t.mode == "incsfa") && t.projection.empty())
    throw std::invalid_argument(what + ": transfer.mode " + t.mode +
                                " needs transfer.projection (--projection DIR from `slowfeat features fit`)");
}

nlohmann::json to_json(const TrainConfig& config) {
  TrainConfig c = config;
  c.dqn.epsilon_decay_steps = config.epsilon_decay_steps();
  return settings_of(c).to_json();
}

namespace {

// dqn.* settings added after runs had been written, with the value their runs used: a run.json
// holds every setting (to_json), so a key it lacks predates the setting. One table for both
// readers: train_config_from_json fills the absent key with it, identity_of treats absent and
// this value as one job.
struct AddedLater {
  const char* key;
  nlohmann::json before;
};
const AddedLater kDqnAddedLater[] = {
    {"precision", "fp32"},      // fp32 runs
    {"target_tau", 0.0},        // hard target copies
    {"reward_scale", 1.0},      // unscaled rewards
    {"advantage_alpha", 0.0},   // plain targets (today's default is 0.9)
};

}  // namespace

TrainConfig train_config_from_json(const nlohmann::json& value, const std::string& what) {
  TrainConfig c;
  Settings s = settings_of(c);
  s.apply(value, what);
  if (value.is_object() && value.contains("dqn") && value["dqn"].is_object()) {
    nlohmann::json before = nlohmann::json::object();
    for (const AddedLater& a : kDqnAddedLater)
      if (!value["dqn"].contains(a.key)) before["dqn"][a.key] = a.before;
    if (!before.empty()) s.apply(before, what);  // (flatten_json takes {} for a value)
  }
  validate(c, what);
  return c;
}

nlohmann::json identity_of(const nlohmann::json& resolved) {
  nlohmann::json id = resolved;
  id.erase("evaluation");
  // The controller.* settings decide only what a controller run computes (runs written before
  // they existed have none).
  if (!(id.contains("transfer") && id["transfer"].is_object() && id["transfer"].value("mode", "") == "controller"))
    id.erase("controller");
  if (id.contains("dqn") && id["dqn"].is_object()) {
    nlohmann::json& d = id["dqn"];
    for (const AddedLater& a : kDqnAddedLater)
      if (d.contains(a.key) && d[a.key] == a.before) d.erase(a.key);
  }
  return id;
}

}  // namespace experiment
}  // namespace sf
