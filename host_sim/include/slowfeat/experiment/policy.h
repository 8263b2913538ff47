// Policies the evaluation protocol runs: a Q-network (a checkpoint, optionally with transfer
// features), and the two reference policies of SPEC section 6 (uniform random; scripted
// "step straight toward the goal"). A policy acts on many environments at once, because the
// evaluator steps all configurations of a result in lockstep and batches the network.
//
// Exploration is the evaluator's, not the policy's: with probability epsilon it replaces the
// policy's action by a uniform one, drawing from each environment's own generator, so every
// policy is evaluated under the same protocol.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "slowfeat/core/rng.h"
#include "slowfeat/experiment/frame_features.h"
#include "slowfeat/nn/cnn.h"
#include "slowfeat/sim/env.h"

namespace sf {
namespace experiment {

class BatchPolicy {
 public:
  virtual ~BatchPolicy() = default;
  virtual std::string name() const = 0;
  // Largest n one act() call accepts.
  virtual uint32_t max_batch() const = 0;
  // actions[i] for environment i (frame, info); `rngs[i]` is environment i's generator, for
  // policies that draw (the random policy).
  virtual void act(uint32_t n, const uint8_t* const* frames, const sim::Info* const* infos, Pcg32* rngs,
                   uint32_t* actions) = 0;
};

// Uniform over the 9 actions.
class RandomPolicy final : public BatchPolicy {
 public:
  std::string name() const override { return "random"; }
  uint32_t max_batch() const override { return UINT32_MAX; }
  void act(uint32_t n, const uint8_t* const* frames, const sim::Info* const* infos, Pcg32* rngs,
           uint32_t* actions) override;
};

// The move (of the 8 directions) closest in angle to the straight line from the tip to the
// goal; it knows the true positions and nothing about the obstacle.
class ScriptedPolicy final : public BatchPolicy {
 public:
  std::string name() const override { return "scripted"; }
  uint32_t max_batch() const override { return UINT32_MAX; }
  void act(uint32_t n, const uint8_t* const* frames, const sim::Info* const* infos, Pcg32* rngs,
           uint32_t* actions) override;
  static uint32_t toward(sim::Vec2 from, sim::Vec2 to);
};

// Greedy actions of a Q-network (float32 weights in the layout of cnn_shape.h). With
// shape.extra = k > 0 it needs `features` (k per frame).
class QNetworkPolicy final : public BatchPolicy {
 public:
  QNetworkPolicy(const nn::CnnShape& shape, std::vector<float> params, uint32_t max_batch,
                 FrameFeatures* features = nullptr, std::string name = "dqn");
  std::string name() const override { return name_; }
  uint32_t max_batch() const override { return max_batch_; }
  void act(uint32_t n, const uint8_t* const* frames, const sim::Info* const* infos, Pcg32* rngs,
           uint32_t* actions) override;
  // Q-values and hidden activations of the last act() call.
  const float* q() const { return ws_.q; }
  const float* hidden() const { return ws_.z; }

 private:
  nn::CnnShape shape_;
  std::vector<float> params_;
  uint32_t max_batch_;
  FrameFeatures* features_;
  std::string name_;
  std::vector<uint8_t> memory_;
  nn::CnnWorkspace ws_;
  std::vector<float> extra_;
};

}  // namespace experiment
}  // namespace sf
