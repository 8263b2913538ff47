// Transfer mode `controller` on the host (SPEC section 5, docs/controller.md): the frozen int8
// source backbone, IncSFA learning online from the first step and a small float head learning
// from a transition ring, i.e. the board's learner, firmware_core's rl::SlowFeatureAgent,
// stepped on the twin. A controller run is a run directory like any training run (run.json,
// configs/, episodes.csv, checkpoints/episode-N.sfb, train_summary.json), evaluated by the same
// protocol; its checkpoints are controller-head blobs (the feature-map snapshot and the head),
// read together with the run's int8 backbone.
//
// The same episodes (training_episodes.h), generators and learner settings drive the
// hardware-in-the-loop run (controller/hil.h): both call learn_episode() below with a stepper
// that is either this process's agent or the board.
// Host code: errors are std::runtime_error / std::invalid_argument naming the file or setting.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "slowfeat/deploy/quant_policy.h"
#include "slowfeat/experiment/run_dir.h"
#include "slowfeat/experiment/train_config.h"
#include "slowfeat/experiment/trainer.h"
#include "slowfeat/experiment/training_episodes.h"
#include "slowfeat/experiment/transfer.h"
#include "slowfeat/rl/slow_feature_learner.h"
#include "slowfeat/sim/env.h"

namespace sf {
namespace experiment {

// The frozen backbone of a controller run. `source` (transfer.source) is a cnn-int8 blob (an
// export's policy.sfb, or the export directory holding it), taken as it is; or a float source
// (a source run directory's best checkpoint, a model file, a .npy directory), quantised here as
// `slowfeat export` does, calibrated on controller.calibration_frames recorded frames per task,
// to be written to `backbone_out` by write_backbone(). Nothing is written here, so a caller can
// check everything before it creates a run directory.
struct ControllerBackbone {
  TransferInputs inputs;            // mode, source and backbone files with CRCs, k
  deploy::QuantPolicyHost policy;
  std::vector<uint8_t> unwritten;   // the quantised blob for inputs.backbone ("" when given as int8)
};
ControllerBackbone resolve_controller_backbone(const TrainConfig& c, const std::string& backbone_out);
void write_backbone(const ControllerBackbone& b);
// The backbone of resolved inputs, checked against its CRC.
deploy::QuantPolicyHost load_backbone(const TransferInputs& t);

// The learner's settings for a backbone hidden layer of `state_dim` units quantised as `q`
// (controller.*, the head's training constants from dqn.*, epsilon from dqn.epsilon_*;
// controller.replay = 0 resolved to the largest ring within controller.learner_arena_bytes).
rl::SlowFeatureLearnerConfig controller_learner_config(const TrainConfig& c, uint32_t state_dim,
                                                       const quant::ActQuant& q);
// The generators of a run seed: initial weights (kWeights), replay sampling (kAgent),
// exploration (kActing).
struct ControllerGenerators {
  Pcg32 init, replay, act;
};
ControllerGenerators controller_generators(uint64_t seed);

// The agent with its memory, on this host.
class HostControllerAgent {
 public:
  // `backbone` must outlive the agent.
  HostControllerAgent(const quant::QuantPolicy& backbone, const rl::SlowFeatureLearnerConfig& c, uint64_t seed);
  rl::SlowFeatureAgent& agent() { return agent_; }
  size_t learner_arena_used() const { return learner_arena_.high_water(); }

 private:
  std::vector<uint64_t> inference_memory_, learner_memory_;
  Arena learner_arena_;
  rl::SlowFeatureAgent agent_;
};

// One side of an episode: the host's agent or the board.
class ControllerStepper {
 public:
  virtual ~ControllerStepper() = default;
  virtual uint32_t begin(const uint8_t* frame) = 0;
  // The outcome of the last action; the next action (ignored when episode_end).
  virtual uint32_t step(float reward, const uint8_t* frame, bool terminated, bool episode_end, bool* trained) = 0;
};

struct EpisodeLearned {
  uint32_t steps = 0, trained = 0;
  double ret = 0.0;
  bool reached = false, blocked = false;
  std::vector<uint8_t> actions;  // per step
  std::vector<float> rewards;    // per step, as the learner saw them
};
// Plays one training episode of the twin with `stepper` choosing the actions.
EpisodeLearned learn_episode(sim::Env& env, const TrainingEpisode& setup, ControllerStepper& stepper);

// The training stage for mode controller (trainer.h's contract, except resume: an
// interrupted controller run starts again from episode 0, which takes minutes and ends with
// the weights an uninterrupted run has).
TrainOutcome train_controller(const TrainConfig& config, RunDir& dir, const TrainHooks& hooks);
// Policies of a controller run's checkpoints (the firmware's greedy path, int8 backbone).
RunPolicies controller_run_policies(const RunDir& dir);

// What the learner costs (the report's resource rows): learnable parameters, bytes of the
// learner arena and of the int8 inference arena (arm-dsp plan, as on the board), MACs per
// step (backbone, IncSFA update, a gradient step).
nlohmann::json controller_resources(const TrainConfig& c, const quant::QuantPolicy& backbone);

// Any training run: mode controller here, the others experiment::train.
TrainOutcome train_run(const TrainConfig& config, RunDir& dir, const TrainHooks& hooks);
// Policies of any training run (run_policies, or controller_run_policies).
RunPolicies policies_of_run(const RunDir& dir, uint32_t batch);

}  // namespace experiment
}  // namespace sf
