#include "slowfeat/experiment/policy.h"

#include <cmath>
#include <stdexcept>

namespace sf {
namespace experiment {

void RandomPolicy::act(uint32_t n, const uint8_t* const*, const sim::Info* const*, Pcg32* rngs, uint32_t* actions) {
  for (uint32_t i = 0; i < n; ++i) actions[i] = rngs[i].below(sim::kNumActions);
}

uint32_t ScriptedPolicy::toward(sim::Vec2 from, sim::Vec2 to) {
  return static_cast<uint32_t>(sim::toward_goal_action(from, to));
}

void ScriptedPolicy::act(uint32_t n, const uint8_t* const*, const sim::Info* const* infos, Pcg32*,
                         uint32_t* actions) {
  for (uint32_t i = 0; i < n; ++i) actions[i] = toward(infos[i]->tip, infos[i]->goal);
}

QNetworkPolicy::QNetworkPolicy(const nn::CnnShape& shape, std::vector<float> params, uint32_t max_batch,
                               FrameFeatures* features, std::string name)
    : shape_(shape), params_(std::move(params)), max_batch_(max_batch), features_(features), name_(std::move(name)) {
  if (params_.size() != shape_.param_floats())
    throw std::invalid_argument("QNetworkPolicy: " + std::to_string(params_.size()) + " parameters for a network of " +
                                std::to_string(shape_.param_floats()));
  if (shape_.extra > 0 && (!features_ || features_->k() != shape_.extra))
    throw std::invalid_argument("QNetworkPolicy: the network takes " + std::to_string(shape_.extra) +
                                " transfer features but none (or another number) are given");
  if (features_ && features_->max_batch() < max_batch_) max_batch_ = features_->max_batch();
  memory_.resize(nn::CnnWorkspace::arena_bytes(shape_, max_batch_, false));
  Arena arena(memory_.data(), memory_.size());
  const Status st = ws_.init(shape_, max_batch_, false, arena);
  if (!st.is_ok()) throw std::runtime_error(std::string("QNetworkPolicy: ") + st.message());
  extra_.resize(static_cast<size_t>(max_batch_) * shape_.extra);
}

void QNetworkPolicy::act(uint32_t n, const uint8_t* const* frames, const sim::Info* const*, Pcg32*,
                         uint32_t* actions) {
  if (n > max_batch_) throw std::invalid_argument("QNetworkPolicy::act: batch above max_batch");
  if (shape_.extra) features_->compute(frames, n, extra_.data());
  nn::cnn_load_frames(shape_, frames, n, ws_.x0);
  nn::cnn_forward(shape_, params_.data(), n, shape_.extra ? extra_.data() : nullptr, ws_);
  for (uint32_t i = 0; i < n; ++i) {
    const float* q = ws_.q + static_cast<size_t>(i) * shape_.actions;
    uint32_t best = 0;
    for (uint32_t a = 1; a < shape_.actions; ++a)
      if (q[a] > q[best]) best = a;
    actions[i] = best;
  }
}

}  // namespace experiment
}  // namespace sf
