// The quantised Q-network as the kernels run it: views over const memory (a model blob, or the
// arrays that `slowfeat export` writes into a C++ source file for flash), never owning.
//
// A QuantPolicy is either one network (conv1..conv3, fc1 -> hidden, head -> Q) or the transfer
// path of SPEC section 5: a frozen source backbone (conv1..fc1 -> its hidden h), the SFA/PCA
// projection f = W (h - mean) as a fully connected int8 layer (bias = -W mean), and the new
// network whose head reads the concatenation [own hidden ; f]. The concatenation is one int8
// tensor with one quantisation (as TFLite's concat): the new network's fc1 and the projection
// both requantise straight into it. A network with extra inputs and no source takes its k
// features from the caller (float, quantised with that same quantisation).
//
// The head ends in int32 accumulators (fully_connected_s8_s32); Q[a] = q_scale[a] * acc[a],
// the exact dequantisation (per-action weight scales), so the greedy action is not blurred by
// an int8 output grid.
#pragma once

#include <cstddef>
#include <cstdint>

#include "slowfeat/core/blob.h"
#include "slowfeat/core/span.h"
#include "slowfeat/core/status.h"
#include "slowfeat/nn/cnn_shape.h"
#include "slowfeat/quant/kernels.h"
#include "slowfeat/quant/requant.h"

namespace sf {
namespace quant {

enum class LayerOp : uint32_t { kConv2d = 1, kFullyConnected = 2 };

struct QuantLayer {
  LayerOp op = LayerOp::kConv2d;
  ConvS8Dims conv{};               // kConv2d
  FcS8Dims fc{};                   // kFullyConnected
  S8Params params{};               // zero points, clamp (fused ReLU: act_min = output zero point)
  ActQuant input{}, output{};      // scales and zero points of the tensors around it
  const int8_t* weights = nullptr;     // k4-interleaved (kernels.h)
  const int32_t* bias = nullptr;       // [out]
  const int32_t* multiplier = nullptr; // [out] (unused by the head)
  const int32_t* shift = nullptr;      // [out]
  const float* weight_scale = nullptr; // [out]

  uint32_t out_channels() const { return op == LayerOp::kConv2d ? conv.out_c : fc.out; }
  size_t weight_bytes() const { return op == LayerOp::kConv2d ? conv.weight_bytes() : fc.weight_bytes(); }
  size_t macs() const { return op == LayerOp::kConv2d ? conv.macs() : fc.macs(); }
};

// One network. `shape` is the float network it came from (extra = k for a transfer target).
struct QuantCnn {
  nn::CnnShape shape{};
  QuantLayer conv[3];
  QuantLayer fc1;
  bool has_head = false;       // a source backbone has none
  QuantLayer head;             // fully_connected_s8_s32 over [hidden ; extra]
  const float* q_scale = nullptr;  // [actions]: input scale x head weight scale

  size_t weight_bytes() const;
  size_t macs() const;
};

struct QuantPolicy {
  QuantCnn net;
  bool transfer = false;       // true: source + projection feed net's extra inputs
  QuantCnn source;             // frozen backbone (no head)
  QuantLayer projection;       // fc, [k x source.hidden], output quantisation = net.fc1's
  uint32_t projection_method = 0;  // features::ProjectionMethod (informational)

  // Quantisation of the concatenation [hidden ; features] (= net.fc1.output).
  const ActQuant& concat() const { return net.fc1.output; }
  size_t weight_bytes() const;
  size_t macs() const;
};

// The input frame: uint8 pixels p as int8 q = p - 128 with scale 1/255 and zero point -128,
// i.e. exactly the float network's input p / 255.
constexpr ActQuant kFrameQuant{1.0f / 255.0f, -128};

// Everything a kernel would reject, checked once (init of the runner): dims consistent with
// the shapes, zero points, clamps and shifts in range, |bias| <= kMaxBiasMagnitude, no null
// pointer. Weight values are not scanned (2 M of them live in flash).
Status validate_policy(const QuantPolicy& p);

// --- blob (kind "cnn-int8") ---
// Records: "meta" u32[16] (format, net shape, transfer, source shape, method), then per layer
// "<net|source>.<conv1|conv2|conv3|fc1|head>." or "projection." followed by weight (i8), bias,
// mult, shift (i32), wscale (f32) and quant (f32[2]: input and output scale; i32 zero points
// and clamp in "zp": [in_zp, out_zp, act_min, act_max]); "net.qscale" f32[actions].
constexpr const char* kQuantBlobKind = "cnn-int8";
constexpr uint32_t kQuantFormat = 1;

size_t policy_blob_bytes(const QuantPolicy& p);
Result<size_t> save_policy(const QuantPolicy& p, Span<uint8_t> out);
// Views into `blob`, which must stay alive (and 16-byte aligned: every array is then aligned
// for the kernels' word loads). Validates as validate_policy().
Result<QuantPolicy> load_policy(Span<const uint8_t> blob);

// The layer names used in blobs and generated sources: "conv1".."conv3", "fc1", "head" for
// index 0..4; "" for any other index.
const char* layer_name(int index);

}  // namespace quant
}  // namespace sf
