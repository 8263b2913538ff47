// Batch-1 int8 inference of a QuantPolicy (model.h) inside one caller-provided arena laid out
// by arena_plan.h: frame in, Q-values out, with the hidden layers and transfer features left
// in the arena for the caller (the on-device learner reads the backbone's hidden layer).
// init() validates the model once; run() allocates nothing and takes no locks.
#pragma once

#include <cstddef>
#include <cstdint>

#include "slowfeat/core/span.h"
#include "slowfeat/core/status.h"
#include "slowfeat/quant/arena_plan.h"
#include "slowfeat/quant/kernels.h"
#include "slowfeat/quant/model.h"

namespace sf {
namespace quant {

class PolicyRunner {
 public:
  // Called after every step with its name ("source.conv1", ..., "projection", "conv1", ...,
  // "head"): the controller's instruction counter marks layers with it. nullptr = none.
  using StepHook = void (*)(void* context, const char* step);

  // The plan of `m` for `path` (any path: the host plans the controller's arena); not ok (and
  // 0 bytes) for a policy validate_policy() refuses.
  static ArenaPlan plan_for(const QuantPolicy& m, KernelPath path);
  static size_t arena_bytes(const QuantPolicy& m, KernelPath path) { return plan_for(m, path).total_bytes; }

  // `arena` (8-byte aligned, >= arena_bytes(m, path)) is owned by the caller and used by
  // every run(); `m` must outlive the runner (its arrays are read in place).
  Status init(const QuantPolicy& m, Span<uint8_t> arena, KernelPath path);
  Status init(const QuantPolicy& m, Span<uint8_t> arena) { return init(m, arena, best_kernel_path()); }
  // With a plan other than plan_for(m, path) (tests: a plan without in-place convolutions).
  Status init_with_plan(const QuantPolicy& m, Span<uint8_t> arena, KernelPath path, const ArenaPlan& plan);
  void set_step_hook(StepHook hook, void* context) {
    hook_ = hook;
    hook_context_ = context;
  }

  // One frame (in_size x in_size x channels uint8, HWC). `extra` holds the k features of a
  // network with external inputs (and must be nullptr otherwise); they are quantised with the
  // concatenation's quantisation.
  Status run(const uint8_t* frame, const float* extra = nullptr);

  // Results of the last run().
  const int32_t* q_acc() const { return q_acc_; }          // exact head accumulators [actions]
  void q_values(float* q) const;                           // q_scale[a] * q_acc[a]; nothing before init() or for null q
  uint32_t greedy_action() const;                          // argmax of q_values (first on ties); 0 before init()
  const int8_t* hidden() const { return concat_; }         // the policy network's hidden layer
  const int8_t* features() const { return concat_ + model_->net.shape.hidden; }  // transfer / extra features
  // The frozen backbone's hidden layer: the source's in a transfer policy, else the network's.
  const int8_t* backbone_hidden() const { return model_->transfer ? src_hidden_ : concat_; }
  const ActQuant& backbone_hidden_quant() const {
    return model_->transfer ? model_->source.fc1.output : model_->net.fc1.output;
  }
  uint32_t backbone_hidden_size() const {
    return model_->transfer ? model_->source.shape.hidden : model_->net.shape.hidden;
  }
  const ArenaPlan& plan() const { return plan_; }
  const QuantPolicy& model() const { return *model_; }
  KernelPath path() const { return path_; }

 private:
  void run_backbone(const QuantCnn& n, int step0, const int8_t* frame, int8_t* const act[3], int8_t* hidden,
                    const char* const names[4]);
  void step_done(const char* name) {
    if (hook_) hook_(hook_context_, name);
  }

  const QuantPolicy* model_ = nullptr;
  KernelPath path_ = KernelPath::kPortable;
  ArenaPlan plan_{};
  uint8_t* base_ = nullptr;
  int8_t* frame_ = nullptr;
  int8_t* src_act_[3] = {};
  int8_t* src_hidden_ = nullptr;
  int8_t* act_[3] = {};
  int8_t* concat_ = nullptr;
  int32_t* q_acc_ = nullptr;
  StepHook hook_ = nullptr;
  void* hook_context_ = nullptr;
};

}  // namespace quant
}  // namespace sf
