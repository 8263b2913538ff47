// SourceFeatures: the transfer map of SPEC section 5 as FrameFeatures. The frozen source
// network's 512-d hidden activation of a frame, either as it is (mode "full", k = 512) or
// through a frozen projection (PCA / SFA / IncSFA, k outputs). Nothing here learns or is
// differentiated; the weights and the projection are read once and never written.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "slowfeat/experiment/frame_features.h"
#include "slowfeat/features/projection.h"
#include "slowfeat/nn/cnn.h"

namespace sf {
namespace experiment {

class SourceFeatures final : public FrameFeatures {
 public:
  // `projection_path` empty: the hidden layer itself (k = hidden units).
  SourceFeatures(const std::string& source_model_path, const std::string& projection_path, uint32_t max_batch);
  ~SourceFeatures() override;

  uint32_t k() const override { return k_; }
  uint32_t max_batch() const override { return max_batch_; }
  void compute(const uint8_t* const* frames, uint32_t n, float* out) override;

  const nn::CnnShape& source_shape() const { return shape_; }
  // The hidden activations of the last compute() ([n][hidden], row stride hidden).
  const float* hidden() const { return hidden_.data(); }

 private:
  nn::CnnShape shape_{};
  std::vector<float> params_;
  uint32_t max_batch_;
  uint32_t k_ = 0;
  std::vector<uint8_t> ws_memory_;
  nn::CnnWorkspace ws_;
  std::vector<float> hidden_;
  std::vector<uint8_t> projection_memory_;
  features::Projection projection_{};
  bool has_projection_ = false;
};

// Reads a projection blob (projection.sfb, or a `features fit` directory holding one) into
// `memory`; throws std::runtime_error naming the file.
features::Projection read_projection(const std::string& path, std::vector<uint8_t>* memory);

}  // namespace experiment
}  // namespace sf
