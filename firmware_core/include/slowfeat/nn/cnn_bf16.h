// What a Q-network needs for bf16 products (precision bf16, precision.h; the pass itself is
// cnn_forward / cnn_backward with CnnProducts, cnn.h): the bf16 copy of its weights in the
// layouts the kernels read, and the bf16 scratch of a workspace. Activations, biases, the
// head (fc2: 0.1% of the MACs, and it produces the Q-values the loss and targets see),
// gradients and everything after them stay float32.
//
// The sizes are constexpr on every target. On a build without bf16 (SF_NN_BF16 0) the
// functions do nothing: precision_supported(kBf16) is false there, so no learner calls them.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>

#include "slowfeat/core/arena.h"
#include "slowfeat/core/status.h"
#include "slowfeat/nn/cnn.h"
#include "slowfeat/nn/layers_bf16.h"

namespace sf {
namespace nn {

// bf16 copy of one network's weight tensors (biases and fc2 are read from the float32
// block). `backward` adds the transposed-pairs copies the backward products read.
struct CnnBf16Weights {
  uint32_t* conv[3] = {};     // [O][bf16_words(K)] row words of conv weight l (OIHW rows)
  uint32_t* conv_t[3] = {};   // backward: [bf16_words(O)][K] pair words
  uint32_t* fc1 = nullptr;    // [hidden][bf16_words(flat)] row words
  uint32_t* fc1_t = nullptr;  // backward: [bf16_words(hidden)][flat] pair words
  bool backward = false;
  CnnShape shape{};           // what init() made the copies for (all zero before a successful init)

  // Holds every copy of shape `s` (init(s, ...) succeeded), the backward ones too with `with_backward`.
  bool ready_for(const CnnShape& s, bool with_backward) const {
    if (std::memcmp(&shape, &s, sizeof(CnnShape)) != 0 || fc1 == nullptr || (with_backward && fc1_t == nullptr))
      return false;
    for (int l = 0; l < 3; ++l)
      if (conv[l] == nullptr || (with_backward && conv_t[l] == nullptr)) return false;
    return true;
  }

  static constexpr size_t conv_words(const CnnShape& s, int l) {
    return static_cast<size_t>(s.conv_out(l)) * bf16_words(s.conv_in(l) * 9u);
  }
  static constexpr size_t conv_t_words(const CnnShape& s, int l) {
    return static_cast<size_t>(bf16_words(s.conv_out(l))) * s.conv_in(l) * 9u;
  }
  static constexpr size_t fc1_words(const CnnShape& s) { return static_cast<size_t>(s.hidden) * bf16_words(s.flat()); }
  static constexpr size_t fc1_t_words(const CnnShape& s) { return static_cast<size_t>(bf16_words(s.hidden)) * s.flat(); }
  static constexpr size_t arena_bytes(const CnnShape& s, bool backward) {
    size_t b = Arena::worst_case_bytes(fc1_words(s) * 4);
    for (int l = 0; l < 3; ++l) b += Arena::worst_case_bytes(conv_words(s, l) * 4);
    if (backward) {
      b += Arena::worst_case_bytes(fc1_t_words(s) * 4);
      for (int l = 0; l < 3; ++l) b += Arena::worst_case_bytes(conv_t_words(s, l) * 4);
    }
    return b;
  }
  // kInvalidArgument for a shape check_cnn_shape() refuses, kOutOfMemory when the arena is too
  // small; on either this object is left empty (not ready_for() any shape).
  Status init(const CnnShape& s, bool with_backward, Arena& arena);
};

// bf16 scratch of one workspace of `batch` frames (with the learning buffers or not).
struct CnnBf16Scratch {
  uint32_t* words = nullptr;  // packed operands, reused layer by layer
  float* dw = nullptr;        // learning: one conv layer's dW while accumulating
  size_t capacity = 0;

  static constexpr size_t words_needed(const CnnShape& s, uint32_t batch, bool learning) {
    size_t w = 0;
    for (int l = 0; l < CnnShape::kConvLayers; ++l) w = cmax(w, conv_bf16_scratch_words(conv_dims(s, l, batch), learning));
    return cmax(w, linear_bf16_scratch_words(LinearDims{batch, s.flat(), s.hidden, 0, s.head_in()}, learning));
  }
  static constexpr size_t dw_floats(const CnnShape& s) {
    size_t f = 0;
    for (int l = 0; l < CnnShape::kConvLayers; ++l) f = cmax(f, s.tensor_count(2 * l));
    return f;
  }
  static constexpr size_t arena_bytes(const CnnShape& s, uint32_t batch, bool learning) {
    return Arena::worst_case_bytes(words_needed(s, batch, learning) * 4) +
           (learning ? Arena::worst_case_bytes(dw_floats(s) * sizeof(float)) : 0);
  }
  // Refuses what CnnWorkspace::init refuses (kInvalidArgument: a shape check_cnn_shape()
  // refuses, batch 0 or too large; kOutOfMemory: the arena is too small) and is then left empty.
  Status init(const CnnShape& s, uint32_t batch, bool learning, Arena& arena);
};

// The bf16 copy of the weights in `params` (every tensor `w` holds). Does nothing (w untouched)
// for null params or weights not ready_for(s, w.backward).
void cnn_bf16_convert(const CnnShape& s, const float* params, CnnBf16Weights& w);
// Copies the tensors both hold (the forward ones at least) from `from` to `to`. Does nothing
// when either is not ready_for(s, false).
void cnn_bf16_copy(const CnnShape& s, const CnnBf16Weights& from, CnnBf16Weights& to);

}  // namespace nn
}  // namespace sf
