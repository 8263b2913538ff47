// The Q-network: forward and backward of the whole CNN over a parameter block laid out as in
// cnn_shape.h, with every activation and scratch buffer carved once from an Arena.
#pragma once

#include <cstddef>
#include <cstdint>

#include "slowfeat/core/arena.h"
#include "slowfeat/core/rng.h"
#include "slowfeat/core/status.h"
#include "slowfeat/nn/cnn_shape.h"
#include "slowfeat/nn/gemm.h"
#include "slowfeat/nn/layers.h"

namespace sf {
namespace nn {

constexpr Conv2dDims conv_dims(const CnnShape& s, int l, uint32_t batch) {
  return Conv2dDims{batch, s.conv_in(l), s.conv_out(l), s.size_before(l), s.size_before(l),
                    CnnShape::kKernel, CnnShape::kStride, CnnShape::kPad};
}
constexpr size_t conv_out_floats(const CnnShape& s, int l, uint32_t batch) {
  return static_cast<size_t>(batch) * s.conv_out(l) * s.size_after(l) * s.size_after(l);
}
constexpr size_t cmax(size_t a, size_t b) { return a > b ? a : b; }
constexpr size_t cmin(size_t a, size_t b) { return a < b ? a : b; }

// Largest packing panels any product of this network needs (m*k for A, k*n for B), capped.
struct GemmPanels {
  size_t a, b, result;
};
constexpr GemmPanels gemm_panels(const CnnShape& s, uint32_t batch, bool learning) {
  size_t a = 0, b = 0, r = 0;
  for (int l = 0; l < CnnShape::kConvLayers; ++l) {
    const Conv2dDims d = conv_dims(s, l, batch);
    const size_t m = d.col_cols(), k = d.col_rows(), o = d.out_c;
    a = cmax(a, m * k), b = cmax(b, k * o);  // forward
    if (learning) {
      a = cmax(a, o * m), b = cmax(b, m * k), r = cmax(r, o * k);  // dW^T = dout^T col
      a = cmax(a, m * o), b = cmax(b, o * k);                      // dcol = dout W^T
    }
  }
  const size_t lin[2][2] = {{s.flat(), s.hidden}, {s.head_in(), s.actions}};
  for (const auto& io : lin) {
    const size_t in = io[0], out = io[1], n = batch;
    if (batch > 1) a = cmax(a, n * in), b = cmax(b, in * out), r = cmax(r, n * out);  // y^T = x W^T
    // (batch 1 is a GEMV: no panels)
    if (learning) {
      a = cmax(a, in * n), b = cmax(b, n * out);
      a = cmax(a, in * out), b = cmax(b, out * n);
    }
  }
  // The transposed-result buffer is needed only with Eigen's GEMM (the loop kernel writes
  // results in place).
  return GemmPanels{cmin(a, kGemmPanelCapFloats), cmin(b, kGemmPanelCapFloats), SF_NN_EIGEN_GEMM ? r : 0};
}

// Activations and scratch for batches of up to `batch` frames. Both modes keep one im2col
// block buffer for all layers (conv2d_f32_* work block by block); learning adds the gradient
// buffers and, with `keep_col`, each layer's whole im2col for backward (without it, backward
// recomputes each im2col block from the layer's input while the block is in cache).
//
// Argument checks: init() checks the shape (check_cnn_shape), the batch (>= 1) and the arena
// once and records the shape; the per-call functions below (void: they run every step) then
// check in O(1) what can differ per call (n in 1..capacity, the same shape, non-null
// buffers, a learning workspace for backward) and do nothing, leaving every output
// untouched, when a check fails. The layer kernels (layers.h, gemm.h) take raw pointers and
// trust these checks; see their header comments.
struct CnnWorkspace {
  uint32_t capacity = 0;
  CnnShape shape{};         // what init() planned for (all zero before init)
  bool learning = false;
  float* x0 = nullptr;        // input [C][N][H][W], pixels/255
  float* col[3] = {};         // learning with keep_col: each conv layer's whole im2col, for backward
  float* block = nullptr;     // im2col / dcol block scratch shared by the conv layers
  float* act[3] = {};         // conv outputs after ReLU, [C][N][H][W]
  float* flat = nullptr;      // [N][flat]
  float* z = nullptr;         // [N][hidden + extra]: last hidden layer (after ReLU), then the features
  float* q = nullptr;         // [N][actions]
  float* dq = nullptr;        // learning only, from here on
  float* dz = nullptr;
  float* dflat = nullptr;
  float* dact[3] = {};
  GemmScratch gemm;

  static constexpr size_t col_floats(const CnnShape& s, uint32_t batch) {
    size_t m = 0;
    for (int l = 0; l < CnnShape::kConvLayers; ++l) m = cmax(m, conv_block_floats(conv_dims(s, l, batch)));
    return m;
  }
  // Exact floats of every buffer, in allocation order (see arena_bytes / init).
  static constexpr size_t activation_floats(const CnnShape& s, uint32_t batch, bool learning, bool keep_col = true) {
    size_t f = static_cast<size_t>(batch) * s.input_floats() + col_floats(s, batch);
    for (int l = 0; l < 3; ++l) f += learning && keep_col ? conv_dims(s, l, batch).col_floats() : 0;
    for (int l = 0; l < 3; ++l) f += conv_out_floats(s, l, batch);
    f += static_cast<size_t>(batch) * (s.flat() + s.head_in() + s.actions);
    if (learning) {
      f += static_cast<size_t>(batch) * (s.actions + s.head_in() + s.flat());
      for (int l = 0; l < 3; ++l) f += conv_out_floats(s, l, batch);
    }
    return f;
  }
  static constexpr int buffer_count(bool learning, bool keep_col = true) {
    return learning ? (keep_col ? 17 : 14) : 8;
  }
  // Arena bytes init() needs, alignment slack included.
  static constexpr size_t arena_bytes(const CnnShape& s, uint32_t batch, bool learning, bool keep_col = true) {
    const GemmPanels p = gemm_panels(s, batch, learning);
    return activation_floats(s, batch, learning, keep_col) * sizeof(float) +
           static_cast<size_t>(buffer_count(learning, keep_col)) * (Arena::kDefaultAlign - 1) +
           GemmScratch::arena_bytes(p.a, p.b, p.result);
  }

  Status init(const CnnShape& s, uint32_t batch, bool learning, Arena& arena, bool keep_col = true);
};

// Parameter tensor t inside a block.
inline float* cnn_tensor(const CnnShape& s, float* block, int t) { return block + s.tensor_offset(t); }
inline const float* cnn_tensor(const CnnShape& s, const float* block, int t) { return block + s.tensor_offset(t); }

// PyTorch's default initialisation (kaiming_uniform(a=sqrt(5)) for weights and the matching
// bias rule): every value uniform in [-1/sqrt(fan_in), 1/sqrt(fan_in)), drawn in state_dict
// order as (2u - 1) * bound with u = rng.uniform(); padding set to zero.
// tools/reference/make_cnn_reference.py reproduces these bits exactly. Does nothing for a
// null block or a shape check_cnn_shape() refuses.
void cnn_init_params(const CnnShape& s, float* block, Pcg32& rng);

// Converts `n` frames (each H x W x C uint8, HWC as a camera delivers) to ws.x0 (pixels/255,
// CNHW); x0 holds n * s.input_floats(). Does nothing (x0 untouched) when frames, x0 or any
// frame pointer is null.
void cnn_load_frames(const CnnShape& s, const uint8_t* const* frames, uint32_t n, float* x0);

struct CnnBf16Weights;
struct CnnBf16Scratch;

// How a pass multiplies (precision.h). By default every product is float32. With `bf16` (a
// bf16 copy of the same weights, cnn_bf16.h) conv2, conv3 and fc1 multiply in bf16 with
// float32 accumulation; conv1 stays float32 (its k/255 inputs are not bf16 numbers), and fc1
// too in a forward with `fc1_f32` (the pass whose gradient is taken: fc1's bf16 rounding flips
// hidden ReLUs near 0, and with them whole rows of the gradient; Bf16Golden measures both).
// Biases, the head, activations and gradients are float32 either way. The layer sequence is
// one: the products are chosen layer by layer inside it.
struct CnnProducts {
  const CnnBf16Weights* bf16 = nullptr;  // nullptr: float32
  CnnBf16Scratch* scratch = nullptr;     // the bf16 operands' scratch (with bf16)
  bool fc1_f32 = false;                  // forward with bf16: fc1 in float32
};

// The checks of cnn_forward / cnn_backward as a Status, for callers that want the reason
// (call it once when setting up a loop: nothing it checks changes between steps).
// kInvalidArgument: n = 0, null params/extra/grads, a workspace never initialised or
// initialised for another shape, backward on an acting workspace, bf16 products on a build or
// host without them, without scratch, or a backward without the weights' backward copy;
// kOutOfMemory: n > capacity, bf16 scratch too small for n.
Status cnn_check_call(const CnnShape& s, const float* params, uint32_t n, const float* extra,
                      const CnnWorkspace& ws, bool backward, const float* grads = nullptr,
                      const CnnProducts& products = CnnProducts{});
// The steps between the layers, shared by the float32 and the bf16 network: conv3's output
// [C][N][HW] to fc1's input [N][C*HW] (PyTorch's flatten order) and back for the gradient;
// ReLU of the hidden units of z ([N][head_in]) and the copy of the features after them;
// the ReLU mask of dz. Like the layer kernels (layers.h) they trust the sizes cnn_check_call
// checked and do nothing (outputs untouched) for a null buffer, or null extra when s.extra > 0.
void cnn_flatten(const CnnShape& s, uint32_t n, const float* act3, float* flat);
void cnn_unflatten(const CnnShape& s, uint32_t n, const float* dflat, float* dact3);
void cnn_hidden_forward(const CnnShape& s, uint32_t n, const float* extra, float* z);
void cnn_hidden_backward(const CnnShape& s, uint32_t n, const float* z, float* dz);

// Forward of n <= ws.capacity inputs already in ws.x0; `extra` is [n][s.extra] (nullptr if
// s.extra == 0). Results: ws.q [n][actions], hidden layer in ws.z (row stride head_in()).
// Does nothing when cnn_check_call(s, params, n, extra, ws, false, nullptr, products) fails.
void cnn_forward(const CnnShape& s, const float* params, uint32_t n, const float* extra, CnnWorkspace& ws,
                 const CnnProducts& products = CnnProducts{});
// Backward of the last forward (same n) from ws.dq into `grads` (same layout as params):
// overwritten, or added to with `accumulate`. With `grad_sq`, *grad_sq receives the squared
// L2 norm of the resulting block, taken as the kernels write it (no extra pass over it).
// Without `fc1_weight_grad`, fc1's weight gradient (tensor 6) is left untouched and out of
// grad_sq: the caller forms it inside Adam from ws.flat and ws.dz (linear_adam.h).
// With bf16 products fc1's weight gradient is always formed (a bf16 product, stored), whatever
// `fc1_weight_grad`. Does nothing when cnn_check_call(..., true, grads, products) fails.
void cnn_backward(const CnnShape& s, const float* params, uint32_t n, CnnWorkspace& ws, float* grads,
                  bool accumulate = false, double* grad_sq = nullptr, bool fc1_weight_grad = true,
                  const CnnProducts& products = CnnProducts{});

}  // namespace nn
}  // namespace sf
