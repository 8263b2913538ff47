// The Q-network with bf16 products (precision bf16, see precision.h and bf16.h): the bf16
// copy of a network's weights in the layouts the kernels read, the bf16 scratch of a
// workspace, and forward / backward over a CnnWorkspace. Activations, biases, the head
// (fc2: 0.1% of the MACs, and it produces the Q-values the loss and targets see), gradients
// and everything after them stay float32.
//
// The sizes are constexpr on every target; the functions exist on SF_NN_BF16 builds only.
#pragma once

#include <cstddef>
#include <cstdint>

#include "slowfeat/core/arena.h"
#include "slowfeat/core/status.h"
#include "slowfeat/nn/bf16.h"
#include "slowfeat/nn/cnn.h"
#include "slowfeat/nn/optim.h"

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
  Status init(const CnnShape& s, uint32_t batch, bool learning, Arena& arena);
};

#if SF_NN_BF16

// The bf16 copy of the weights in `params` (every tensor `w` holds).
void cnn_bf16_convert(const CnnShape& s, const float* params, CnnBf16Weights& w);
// Copies the tensors both hold (the forward ones at least) from `from` to `to`.
void cnn_bf16_copy(const CnnShape& s, const CnnBf16Weights& from, CnnBf16Weights& to);

// As cnn_forward / cnn_backward, the conv and fc1 products in bf16 from `w`; `params` gives
// the biases and fc2. Backward needs `w.backward`; grad_sq as in cnn_backward.
// The forward keeps conv1 in float32 (its k/255 inputs are not bf16 numbers), and fc1 too
// when `fc1_f32`: the pass whose gradient is taken (the online forward) sets it, because
// fc1's bf16 rounding flips hidden ReLUs near 0 and with them whole rows of the gradient
// (Bf16Golden measures both effects); the target pass, whose error reaches the gradient
// only through the targets' values, leaves it off.
void cnn_forward_bf16(const CnnShape& s, const float* params, const CnnBf16Weights& w, uint32_t n, const float* extra,
                      CnnWorkspace& ws, CnnBf16Scratch& scratch, bool fc1_f32 = false);
void cnn_backward_bf16(const CnnShape& s, const float* params, const CnnBf16Weights& w, uint32_t n, CnnWorkspace& ws,
                       CnnBf16Scratch& scratch, float* grads, bool accumulate = false, double* grad_sq = nullptr);

// One Adam step over the parameter block (bit-identical to adam_f32_step_and_clear, grads
// zeroed) that writes the bf16 copy `w` of the updated weights in the same pass: fc1 is
// updated two rows at a time, a few hundred columns at a time, and each piece is converted
// while it is in L1; the small tensors are converted after their update. Task `task` of
// `tasks` (1 or 2) takes its share of fc1's row pairs; task 0 also takes the other tensors.
void adam_f32_step_bf16(const AdamCoefficients& k, float grad_scale, const CnnShape& s, float* params, float* grads,
                        float* m, float* v, CnnBf16Weights& w, uint32_t task = 0, uint32_t tasks = 1);

#endif  // SF_NN_BF16

}  // namespace nn
}  // namespace sf
