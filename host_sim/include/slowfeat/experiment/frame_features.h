// FrameFeatures: k extra inputs computed from each camera frame and concatenated to the
// learning network's last hidden layer (SPEC section 5: the frozen source network's hidden
// layer through a frozen projection). The trainer (one frame per step) and the evaluated
// policy (batches of frames) call the same object, so a transfer run sees the same features
// in training and in evaluation, up to the float rounding of a batched network forward.
#pragma once

#include <cstdint>

namespace sf {
namespace experiment {

class FrameFeatures {
 public:
  virtual ~FrameFeatures() = default;
  virtual uint32_t k() const = 0;
  // out: [n][k] for n frames (each 64x64x3 uint8 HWC). n <= max_batch().
  virtual void compute(const uint8_t* const* frames, uint32_t n, float* out) = 0;
  virtual uint32_t max_batch() const = 0;
};

}  // namespace experiment
}  // namespace sf
