// The set-up check CnnWorkspace::init (cnn.cpp) and CnnBf16Scratch::init (cnn_bf16.cpp)
// share, so that the float32 and the bf16 network accept the same shapes and batches (cnn.h,
// cnn_bf16.h).
#pragma once

#include <cstddef>
#include <cstdint>

#include "slowfeat/core/status.h"
#include "slowfeat/nn/cnn.h"

namespace sf {
namespace nn {
namespace detail {

// A shape check_cnn_shape() accepts and a batch of 1 or more frames whose input block
// (batch x input_floats, the largest per-batch buffer's factor) stays far from wrapping size_t.
inline Status check_cnn_batch(const CnnShape& s, uint32_t batch) {
  SF_RETURN_IF_ERROR(check_cnn_shape(s));
  if (batch == 0) return Status(StatusCode::kInvalidArgument, "cnn: batch must be >= 1");
  if (static_cast<uint64_t>(batch) * s.input_floats() > static_cast<uint64_t>(static_cast<size_t>(-1)) / 16u)
    return Status(StatusCode::kInvalidArgument, "cnn: batch too large for this address space");
  return Status::ok();
}

}  // namespace detail
}  // namespace nn
}  // namespace sf
