// Forward passes of a CnnModel over many frames on the host: batches of up to `batch` frames
// through one CnnWorkspace, with denormals flushed for the duration of the call (as the
// learner computes) and the caller's floating-point mode restored afterwards. The
// `slowfeat net forward` command and the Python module's QNetwork both use it, so their
// Q-values and hidden activations are the same bits.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "slowfeat/host/net_io.h"
#include "slowfeat/nn/cnn.h"

namespace sf {
namespace host {

class CnnRunner {
 public:
  static constexpr uint32_t kDefaultBatch = 32;

  // Keeps a reference to `model` (which must outlive the runner) and carves the workspace.
  explicit CnnRunner(const CnnModel& model, uint32_t batch = kDefaultBatch);
  CnnRunner(const CnnRunner&) = delete;
  CnnRunner& operator=(const CnnRunner&) = delete;

  // n frames (each in_size x in_size x in_channels uint8, HWC, back to back), `features` n x
  // extra floats (nullptr when the network takes none). Writes q (n x actions) and, unless
  // null, hidden (n x hidden, the last hidden layer after ReLU).
  void forward(const uint8_t* frames, size_t n, const float* features, float* q, float* hidden);

  const nn::CnnShape& shape() const { return model_.shape; }

 private:
  const CnnModel& model_;
  uint32_t batch_;
  std::vector<uint8_t> memory_;
  nn::CnnWorkspace ws_;
  std::vector<const uint8_t*> frame_ptrs_;
};

}  // namespace host
}  // namespace sf
