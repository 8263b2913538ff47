// Compile-time shapes of the Q-network (SPEC section 3) and the exact byte count of every
// buffer it needs, as constexpr functions of the shape, so that a firmware build can
// static_assert them against its budget and nobody sizes an arena by trial.
//
// Network (the paper's): input 3x64x64 (pixels/255) -> Conv 3->c1 -> Conv c1->c2 -> Conv c2->c3
// (each 3x3, stride 2, pad 1, ReLU) -> flatten c3*8*8 -> FC -> hidden, ReLU (the "last hidden
// layer") -> [concat k external features] -> FC (hidden+k) -> actions (Q-values).
//
// Parameter block: the ten tensors in PyTorch state_dict order of the equivalent
// nn.Sequential (0.weight, 0.bias, 2.weight, 2.bias, 4.weight, 4.bias, 7.weight, 7.bias,
// 9.weight, 9.bias), conv weights OIHW, linear weights out x in, each tensor starting at a
// multiple of 16 floats (64 bytes) so that every tensor is cache-line aligned; the padding is
// zero and stays zero (its gradient is zero). Gradients and Adam moments use the same layout.
#pragma once

#include <cstddef>
#include <cstdint>

#include "slowfeat/core/span.h"
#include "slowfeat/core/status.h"

namespace sf {
namespace nn {

struct CnnShape {
  uint32_t in_channels;  // 3 (RGB)
  uint32_t in_size;      // 64: input is in_size x in_size
  uint32_t conv1;        // output channels of the three convolutions
  uint32_t conv2;
  uint32_t conv3;
  uint32_t hidden;       // units of the last hidden layer
  uint32_t extra;        // k external features concatenated to the hidden layer (0 = none)
  uint32_t actions;      // Q-values

  static constexpr uint32_t kKernel = 3;
  static constexpr uint32_t kStride = 2;
  static constexpr uint32_t kPad = 1;
  static constexpr int kConvLayers = 3;
  static constexpr int kTensors = 10;

  // Spatial size after conv layer l (0-based): each stride-2, pad-1, 3x3 conv halves it.
  constexpr uint32_t size_after(int l) const { return (in_size + 1u) >> (l + 1); }
  constexpr uint32_t size_before(int l) const { return l == 0 ? in_size : size_after(l - 1); }
  constexpr uint32_t conv_in(int l) const { return l == 0 ? in_channels : l == 1 ? conv1 : conv2; }
  constexpr uint32_t conv_out(int l) const { return l == 0 ? conv1 : l == 1 ? conv2 : conv3; }
  constexpr uint32_t frame_pixels() const { return in_size * in_size; }
  constexpr size_t frame_bytes() const { return static_cast<size_t>(frame_pixels()) * in_channels; }
  constexpr uint32_t input_floats() const { return in_channels * frame_pixels(); }
  constexpr uint32_t flat() const { return conv3 * size_after(2) * size_after(2); }
  constexpr uint32_t head_in() const { return hidden + extra; }

  // Element count of tensor t in state_dict order, and its shape.
  constexpr size_t tensor_count(int t) const {
    if (t < 6) {
      const int l = t / 2;
      return t % 2 == 0 ? static_cast<size_t>(conv_out(l)) * conv_in(l) * kKernel * kKernel : conv_out(l);
    }
    if (t == 6) return static_cast<size_t>(hidden) * flat();
    if (t == 7) return hidden;
    if (t == 8) return static_cast<size_t>(actions) * head_in();
    return actions;
  }
  constexpr Shape tensor_shape(int t) const {
    if (t < 6) {
      const int l = t / 2;
      return t % 2 == 0 ? Shape(conv_out(l), conv_in(l), kKernel, kKernel) : Shape(conv_out(l));
    }
    if (t == 6) return Shape(hidden, flat());
    if (t == 7) return Shape(hidden);
    if (t == 8) return Shape(actions, head_in());
    return Shape(actions);
  }
  static constexpr size_t pad16(size_t n) { return (n + 15u) & ~static_cast<size_t>(15u); }
  // Offset (in floats) of tensor t inside the parameter block.
  constexpr size_t tensor_offset(int t) const {
    size_t off = 0;
    for (int i = 0; i < t; ++i) off += pad16(tensor_count(i));
    return off;
  }
  // Floats in the parameter block (padding included) and true parameter count.
  constexpr size_t param_floats() const { return tensor_offset(kTensors); }
  constexpr size_t param_count() const {
    size_t n = 0;
    for (int i = 0; i < kTensors; ++i) n += tensor_count(i);
    return n;
  }
  constexpr size_t param_bytes() const { return param_floats() * sizeof(float); }
  // Multiply-accumulates of one forward pass of one frame.
  constexpr size_t macs_per_frame() const {
    size_t m = 0;
    for (int l = 0; l < kConvLayers; ++l)
      m += static_cast<size_t>(size_after(l)) * size_after(l) * conv_out(l) * conv_in(l) * kKernel * kKernel;
    return m + static_cast<size_t>(hidden) * flat() + static_cast<size_t>(actions) * head_in();
  }
};

// kInvalidArgument unless every size is positive (extra may be 0), the input survives the
// three stride-2 convolutions (in_size >= 1) and the parameter block's byte count fits size_t
// (32 bits on the controller; the constexpr sizes above would wrap silently).
// CnnWorkspace::init and DqnAgent::init call it.
Status check_cnn_shape(const CnnShape& s);

// PyTorch state_dict names of the ten tensors (index as in CnnShape::tensor_count); "" for
// an index outside 0..9.
const char* cnn_tensor_name(int t);

// The paper's network: 2,125,865 parameters, 4.9 M MACs per frame.
constexpr CnnShape kPaperCnn{3, 64, 16, 32, 64, 512, 0, 9};
// Compact configuration for a 1 MiB-flash controller: half/quarter channels and a 64-unit
// hidden layer (69,897 parameters: 280 KB as float32, 70 KB as int8), 0.73 M MACs per frame.
constexpr CnnShape kCompactCnn{3, 64, 8, 16, 16, 64, 0, 9};

constexpr CnnShape with_extra(CnnShape s, uint32_t k) {
  s.extra = k;
  return s;
}

static_assert(kPaperCnn.flat() == 4096, "paper CNN flattens 64x8x8");
static_assert(kPaperCnn.param_count() == 2125865, "paper CNN parameter count");
static_assert(kCompactCnn.param_count() == 69897, "compact CNN parameter count");

}  // namespace nn
}  // namespace sf
