// TrainConfig: every setting of one training run (SPEC sections 3 and 6), with the SPEC /
// paper defaults, its JSON form (the run directory's run.json) and its validation. Settings
// the paper states are the defaults; where the paper is silent the defaults are the ones
// chosen by the study in docs/learning.md.
#pragma once

#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

#include "slowfeat/experiment/settings.h"
#include "slowfeat/nn/cnn_shape.h"
#include "slowfeat/rl/dqn.h"
#include "slowfeat/sim/task.h"

namespace sf {
namespace experiment {

struct EvaluationSettings {
  uint32_t validation_results = 5;   // results per checkpoint on the validation set (SPEC 6)
  uint32_t test_results = 15;        // results per checkpoint on the test set
  uint32_t validation_configs = 100; // configurations per result
  uint32_t test_configs = 100;
};

// SPEC section 5: what the new network receives beside its own hidden layer (or, in mode
// controller, what replaces the new network: docs/controller.md).
struct TransferSettings {
  std::string mode = "none";  // none | full | pca | sfa | incsfa | controller
  std::string source;         // source run directory (its best checkpoint) or model file
  std::string projection;     // projection.sfb or a `features fit` directory (pca, sfa, incsfa)
};

// Transfer mode `controller` (SPEC section 5): the frozen int8 source backbone, IncSFA learning
// online from the first step and a small float head learning from a transition ring, i.e. the
// board's learner (rl/slow_feature_learner.h). Defaults fit the board's 256 KiB of RAM:
// replay 0 sizes the ring to fill learner_arena_bytes (docs/controller.md has the budget).
struct ControllerSettings {
  uint32_t k = 16;                   // slow features
  uint32_t whitening = 32;           // most CCIPCA components (IncSFA trims them to the measured rank)
  float amnesic_m = 100000.0f;       // IncSFA's amnesic averaging: forgetting grows by 1 every m samples (MDP: 2000)
  float mca_eta = 0.05f;             // IncSFA's minor-component learning rate
  uint32_t hidden = 32;              // head k -> hidden -> 9 (0: linear)
  uint32_t replay = 0;               // ring transitions; 0 = as many as learner_arena_bytes holds
  uint32_t learner_arena_bytes = 196608;  // the board's learner arena (with replay = 0)
  uint32_t batch = 8;                // transitions per head gradient step
  uint32_t train_every = 4;          // environment steps per gradient step
  uint32_t learning_starts = 200;    // environment steps before the first snapshot / gradient step
  uint32_t snapshot_every = 2000;    // environment steps between refreshes of the feature map
  uint32_t target_update_every = 250;  // gradient steps per target copy
  uint32_t calibration_frames = 256; // per task, to quantise a float source (slowfeat quant record)
  uint64_t calibration_seed = 7;
};

struct TrainConfig {
  std::string task = "primary";     // primary | secondary
  uint32_t episodes = 2000;
  uint32_t configs = 0;             // training configurations; 0 = a fresh one every episode
  uint64_t seed = 1;                // weights, exploration, replay sampling, episode seeds
  uint64_t config_seed = 2026;      // the task's configuration sets (train, validation, test)
  std::string network = "paper";    // paper | compact
  uint32_t threads = 1;             // tasks of one train step (results depend on it)
  std::string precision = "fp32";   // dqn.precision: fp32 | bf16 (slowfeat/nn/precision.h)
  uint32_t checkpoint_every = 500;  // model checkpoints (evaluated by the protocol)
  uint32_t resume_every = 100;      // full learner state incl. replay, for resume
  rl::DqnConfig dqn = default_dqn();
  EvaluationSettings evaluation;
  TransferSettings transfer;
  ControllerSettings controller;

  static rl::DqnConfig default_dqn();

  sim::Task task_enum() const;
  nn::CnnShape shape() const;
  // The decay the run uses: dqn.epsilon_decay_steps, or when it is 0, 25% of the run's step
  // budget (episodes x 200 steps, SPEC section 3).
  uint64_t epsilon_decay_steps() const;
  // The learner's configuration with everything resolved.
  rl::DqnConfig resolved_dqn() const;
};

// The table of every field (the JSON keys of run.json), each key prefixed with `prefix`
// (an experiment profile holds two: "source." and "target.").
Settings settings_of(TrainConfig& config, const std::string& prefix = "");
// Checks what single fields cannot (e.g. the replay capacity against the batch); throws
// std::invalid_argument naming the keys.
void validate(const TrainConfig& config, const std::string& what);
// Resolved JSON of the configuration (every key, "auto" values made explicit).
nlohmann::json to_json(const TrainConfig& config);
TrainConfig train_config_from_json(const nlohmann::json& value, const std::string& what);
// Keys that decide what training computes; settings outside them (evaluation.*) may change
// between invocations on the same run directory.
nlohmann::json identity_of(const nlohmann::json& resolved);

}  // namespace experiment
}  // namespace sf
