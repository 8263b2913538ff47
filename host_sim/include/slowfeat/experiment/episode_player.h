// Playing one episode of a policy for people to watch (slowfeat render): the reference
// policies by name, or a learned one from a run directory (its best checkpoint by validation,
// its transfer features, its evaluation epsilon) or a model file, on one configuration. The
// protocol's evaluator (evaluator.h) measures; this only plays and keeps the frames.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "slowfeat/experiment/policy.h"
#include "slowfeat/experiment/source_features.h"
#include "slowfeat/sim/config.h"
#include "slowfeat/sim/env.h"

namespace sf {
namespace experiment {

// The no-op policy (8 every step): a still arm, to look at the scene.
class NoOpPolicy final : public BatchPolicy {
 public:
  std::string name() const override { return "noop"; }
  uint32_t max_batch() const override { return UINT32_MAX; }
  void act(uint32_t n, const uint8_t* const*, const sim::Info* const*, Pcg32*, uint32_t* actions) override {
    for (uint32_t i = 0; i < n; ++i) actions[i] = sim::kNoOpAction;
  }
};

// A policy with what it needs to act (a learned policy's transfer features) and how it is
// meant to be played.
struct PlayablePolicy {
  std::unique_ptr<SourceFeatures> features;  // a transfer run's frozen source + projection
  std::unique_ptr<BatchPolicy> policy;
  float epsilon = 0.0f;     // the run's evaluation epsilon for a learned policy, else 0
  std::string description;  // "scripted", "runs/src best checkpoint episode-002000.sfb", ...
  std::string model;        // the model file of a learned policy ("" for the reference ones)
  bool learned = false;
};

// `spec`: random | scripted | toward-goal (= scripted) | noop | RUN_DIR | MODEL_FILE. A run
// directory needs its evaluation (evaluation.json names the best checkpoint); a model file
// (checkpoint or shipped model) is played greedily with epsilon `model_epsilon`. Throws
// std::invalid_argument naming `spec` for anything else (a missing path, a directory that is
// not a training run, an unevaluated run).
PlayablePolicy load_playable_policy(const std::string& spec, float model_epsilon = 0.05f);

struct PlayedEpisode {
  std::vector<sim::Frame> frames;    // the first observation, then one per step
  std::vector<uint32_t> actions;     // the action taken at each step (after exploration)
  double ret = 0.0;
  bool terminated = false, truncated = false;
  bool blocked_at_start = false;
  double d_start = 0.0, d_end = 0.0;
  double path_pct() const;           // the protocol's % of the path covered (evaluator.h)
};

// One episode of `policy` on `config` with env seed `seed`, at most `max_steps` steps. With
// probability `epsilon` an action is replaced by a uniform one, drawn (as the evaluator does:
// one uniform per decision) from `explore`; the policy's own draws come from `own`.
PlayedEpisode play_episode(BatchPolicy& policy, const sim::Config& config, uint64_t seed, float epsilon,
                           Pcg32 explore, Pcg32 own, int max_steps = sim::kMaxSteps);

}  // namespace experiment
}  // namespace sf
