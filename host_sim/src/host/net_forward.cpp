#include "slowfeat/host/net_forward.h"

#include <stdexcept>
#include <string>

#include "slowfeat/core/arena.h"
#include "slowfeat/host/fp_mode.h"

namespace sf {
namespace host {

CnnRunner::CnnRunner(const CnnModel& model, uint32_t batch)
    : model_(model), batch_(batch < 1 ? 1 : batch), frame_ptrs_(batch_) {
  const nn::CnnShape& s = model_.shape;
  if (model_.params.size() != s.param_floats())
    throw std::invalid_argument("CnnRunner: the model holds " + std::to_string(model_.params.size()) +
                                " floats, its shape needs " + std::to_string(s.param_floats()));
  memory_.resize(nn::CnnWorkspace::arena_bytes(s, batch_, false) + 64);
  Arena arena(memory_.data(), memory_.size());
  const Status st = ws_.init(s, batch_, false, arena);
  if (!st.is_ok()) throw std::runtime_error(std::string("net forward: ") + st.message());
}

void CnnRunner::forward(const uint8_t* frames, size_t n, const float* features, float* q, float* hidden) {
  const nn::CnnShape& s = model_.shape;
  if (s.extra > 0 && features == nullptr)
    throw std::invalid_argument("net forward: the network takes " + std::to_string(s.extra) + " external features");
  const ScopedFlushToZero ftz;
  for (size_t i0 = 0; i0 < n; i0 += batch_) {
    const uint32_t b = static_cast<uint32_t>(n - i0 < batch_ ? n - i0 : batch_);
    for (uint32_t i = 0; i < b; ++i) frame_ptrs_[i] = frames + (i0 + i) * s.frame_bytes();
    nn::cnn_load_frames(s, frame_ptrs_.data(), b, ws_.x0);
    nn::cnn_forward(s, model_.params.data(), b, s.extra ? features + i0 * s.extra : nullptr, ws_);
    for (uint32_t i = 0; i < b; ++i) {
      for (uint32_t a = 0; a < s.actions; ++a) q[(i0 + i) * s.actions + a] = ws_.q[i * s.actions + a];
      if (hidden == nullptr) continue;
      for (uint32_t k = 0; k < s.hidden; ++k)
        hidden[(i0 + i) * s.hidden + k] = ws_.z[static_cast<size_t>(i) * s.head_in() + k];
    }
  }
}

}  // namespace host
}  // namespace sf
