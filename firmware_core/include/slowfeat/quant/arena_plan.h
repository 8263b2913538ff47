// The inference arena of the int8 policy for batch 1: every activation and scratch buffer at a
// fixed offset inside one caller buffer, computed at compile time (constexpr) from the shapes,
// so that a firmware build can static_assert the arena against its RAM budget.
//
// Planning (TFLite Micro's idea, one step further): tensors live from the step that writes
// them to the last step that reads them; two tensors whose lives overlap must not overlap in
// memory, with one exception. A stride-2 convolution consumes its input rows faster than it
// produces output rows (or the other way round), so its output may be written over its own
// input where that input is already dead: ascending rows when the output starts below the
// input, descending rows when above (kernels.h RowOrder). The window of forbidden offsets is
// computed row by row (conv_overlap_window), so the plan is safe by construction; buffers that
// would be plain ping-pong elsewhere share rows here. Tensors are placed in creation order at
// the offset (among the edges of the tensors they conflict with) that keeps the arena
// smallest. Scratch buffers (partial im2col, widened fc inputs) live for one step.
//
// Steps of one network: conv1, conv2, conv3, fc1, head. Transfer policy: the source's conv1..
// fc1, the projection, then the new network's conv1.., fc1, head; the frame stays until the
// new network's conv1, the concatenation [hidden ; features] from the projection to the head,
// and the backbone hidden layer (what the on-device learner reads) to the end.
#pragma once

#include <cstddef>
#include <cstdint>

#include "slowfeat/nn/cnn_shape.h"
#include "slowfeat/quant/kernels.h"

namespace sf {
namespace quant {

constexpr size_t kPlanAlign = 8;  // every offset: word loads (LDRD) and int32 tensors
constexpr size_t align_up(size_t n) { return (n + kPlanAlign - 1) & ~(kPlanAlign - 1); }
constexpr long align_down_signed(long n) { return n >= 0 ? static_cast<long>(static_cast<size_t>(n) & ~(kPlanAlign - 1))
                                                         : -static_cast<long>(align_up(static_cast<size_t>(-n))); }
constexpr long align_up_signed(long n) { return n >= 0 ? static_cast<long>(align_up(static_cast<size_t>(n)))
                                                       : -static_cast<long>(static_cast<size_t>(-n) & ~(kPlanAlign - 1)); }

// Offsets d = out - in (bytes) at which a convolution may write its output over its input:
// d <= asc (ascending rows) or d >= desc (descending rows).
struct OverlapWindow {
  long asc;
  long desc;
};
constexpr OverlapWindow conv_overlap_window(const ConvS8Dims& d) {
  const long r_in = static_cast<long>(d.in_w) * d.in_c, r_out = static_cast<long>(d.out_w()) * d.out_c;
  long asc = 0, desc = 0;
  for (uint32_t oy = 0; oy < d.out_h(); ++oy) {
    const long first = static_cast<long>(oy * d.stride) - static_cast<long>(d.pad);   // first input row read
    const long last = first + static_cast<long>(d.kernel) - 1;                         // last input row read
    const long live_from = first < 0 ? 0 : first;                                      // ascending: rows >= live_from live
    const long live_to = last >= static_cast<long>(d.in_h) ? static_cast<long>(d.in_h) - 1 : last;
    const long a = r_in * live_from - r_out * (static_cast<long>(oy) + 1);  // out row ends before live input
    const long b = r_in * (live_to + 1) - r_out * static_cast<long>(oy);     // out row starts after live input
    if (oy == 0 || a < asc) asc = a;
    if (oy == 0 || b > desc) desc = b;
  }
  return OverlapWindow{align_down_signed(asc), align_up_signed(desc)};
}

constexpr int kPlanMaxTensors = 32;

// Tensor roles in a plan (index with tensor_index()).
enum class PlanTensor : int {
  kFrame = 0,      // the input, int8 HWC
  kSrcAct1, kSrcAct2, kSrcAct3, kSrcHidden,  // transfer only: the source backbone
  kAct1, kAct2, kAct3,                        // the policy network's conv outputs
  kConcat,         // [hidden ; k features] int8 (hidden only without extra inputs)
  kQAcc,           // head accumulators, int32 [actions]
  kScratchFirst,   // one scratch per step from here
};

struct ArenaPlan {
  bool ok = false;
  size_t total_bytes = 0;
  int steps = 0;
  size_t offset[kPlanMaxTensors] = {};
  size_t size[kPlanMaxTensors] = {};
  RowOrder order[kPlanMaxTensors] = {};  // per tensor written by a conv
  size_t scratch_bytes[16] = {};         // per step
  size_t offset_of(PlanTensor t) const { return offset[static_cast<int>(t)]; }
  size_t scratch_offset(int step) const { return offset[static_cast<int>(PlanTensor::kScratchFirst) + step]; }
};

namespace plan_detail {

struct Tensor {
  long size = 0;        // bytes, aligned
  int first = -1;       // step that writes it (-1: before step 0, the frame)
  int last = -1;        // last step that reads it
  int inplace_of = -1;  // tensor this one may overlap as a convolution's output
  OverlapWindow window{0, 0};
  bool used = false;
  bool placed = false;
  long offset = 0;
};

struct Builder {
  Tensor t[kPlanMaxTensors];
  int n = 0;

  constexpr void define(int index, size_t bytes, int first, int last) {
    t[index].size = static_cast<long>(align_up(bytes));
    t[index].first = first;
    t[index].last = last;
    t[index].used = true;
    if (index >= n) n = index + 1;
  }
  constexpr static bool lives_overlap(const Tensor& a, const Tensor& b) {
    return a.first <= b.last && b.first <= a.last;
  }
  // Forbidden open interval of (x.offset - y.offset).
  constexpr void forbidden(int xi, int yi, long* lo, long* hi) const {
    const Tensor& x = t[xi];
    const Tensor& y = t[yi];
    *lo = -x.size;
    *hi = y.size;
    if (x.inplace_of == yi) {
      if (x.window.asc > *lo) *lo = x.window.asc;
      if (x.window.desc < *hi) *hi = x.window.desc;
      if (*lo > *hi) *lo = *hi;  // a degenerate window: nothing forbidden between
    }
  }
  constexpr bool valid(int xi, long off) const {
    for (int j = 0; j < n; ++j) {
      if (j == xi || !t[j].used || !t[j].placed || !lives_overlap(t[xi], t[j])) continue;
      long lo = 0, hi = 0;
      forbidden(xi, j, &lo, &hi);
      const long d = off - t[j].offset;
      if (d > lo && d < hi) return false;
    }
    return true;
  }
  constexpr void extent(long* lo, long* hi) const {
    bool any = false;
    for (int j = 0; j < n; ++j) {
      if (!t[j].used || !t[j].placed) continue;
      const long a = t[j].offset, b = t[j].offset + t[j].size;
      if (!any || a < *lo) *lo = a;
      if (!any || b > *hi) *hi = b;
      any = true;
    }
    if (!any) *lo = *hi = 0;
  }
  constexpr void place(int xi) {
    long best = 0, best_span = -1;
    auto consider = [&](long off) {
      if (!valid(xi, off)) return;
      long lo = 0, hi = 0;
      extent(&lo, &hi);
      bool any = false;
      for (int j = 0; j < n; ++j) any = any || (t[j].used && t[j].placed);
      const long a = any ? (off < lo ? off : lo) : off;
      const long b = any ? (off + t[xi].size > hi ? off + t[xi].size : hi) : off + t[xi].size;
      const long span = b - a;
      if (best_span < 0 || span < best_span || (span == best_span && off < best)) {
        best = off;
        best_span = span;
      }
    };
    long lo = 0, hi = 0;
    extent(&lo, &hi);
    consider(lo);
    consider(hi);
    for (int j = 0; j < n; ++j) {
      if (j == xi || !t[j].used || !t[j].placed) continue;
      long flo = 0, fhi = 0;
      forbidden(xi, j, &flo, &fhi);
      consider(t[j].offset + flo);
      consider(t[j].offset + fhi);
      consider(t[j].offset + t[j].size);
    }
    t[xi].offset = best;
    t[xi].placed = true;
  }
};

constexpr ConvS8Dims conv_dims(const nn::CnnShape& s, int l) {
  ConvS8Dims d;
  d.in_h = d.in_w = s.size_before(l);
  d.in_c = s.conv_in(l);
  d.out_c = s.conv_out(l);
  d.kernel = nn::CnnShape::kKernel;
  d.stride = nn::CnnShape::kStride;
  d.pad = nn::CnnShape::kPad;
  return d;
}

}  // namespace plan_detail

constexpr int tensor_index(PlanTensor t) { return static_cast<int>(t); }

// The plan for `net` (with source backbone `source` when `transfer`), scratch sized for `path`.
// With `inplace` false no convolution writes over its input (plain liveness sharing), for tests.
constexpr ArenaPlan plan_policy(const nn::CnnShape& net, bool transfer, const nn::CnnShape& source, KernelPath path,
                                bool inplace = true) {
  using plan_detail::conv_dims;
  // Value-initialised ({}): with plain default-initialisation, GCC 12 evaluating this function
  // at run time (not in a constant expression) left some tensors' inplace_of at 0 instead of
  // their member initialiser -1, so a scratch buffer was placed over the live frame.
  // ArenaPlan.SafeAndWithinBudgetsForEveryConfiguration catches it.
  plan_detail::Builder b{};
  ArenaPlan plan{};
  const int src_steps = transfer ? 5 : 0;  // source conv1..fc1, projection
  const int net0 = src_steps;               // first step of the policy network
  const int steps = src_steps + 5;
  plan.steps = steps;
  const int end = steps;  // "read after the last step": outputs the caller looks at
  const int scratch0 = tensor_index(PlanTensor::kScratchFirst);
  if (scratch0 + steps > kPlanMaxTensors) return plan;
  b.define(tensor_index(PlanTensor::kFrame), net.frame_bytes(), -1, net0);
  if (transfer) {
    for (int l = 0; l < 3; ++l) {
      const ConvS8Dims d = conv_dims(source, l);
      b.define(tensor_index(PlanTensor::kSrcAct1) + l, d.out_bytes(), l, l + 1);
      const size_t sc = conv2d_s8_scratch_bytes_for(path, d);
      b.define(scratch0 + l, sc, l, l);
      if (l > 0 && inplace) {
        b.t[tensor_index(PlanTensor::kSrcAct1) + l].inplace_of = tensor_index(PlanTensor::kSrcAct1) + l - 1;
        b.t[tensor_index(PlanTensor::kSrcAct1) + l].window = conv_overlap_window(d);
      }
    }
    b.define(tensor_index(PlanTensor::kSrcHidden), source.hidden, 3, end);
    b.define(scratch0 + 3, fully_connected_s8_scratch_bytes_for(path, FcS8Dims{source.flat(), source.hidden}), 3, 3);
    b.define(scratch0 + 4, fully_connected_s8_scratch_bytes_for(path, FcS8Dims{source.hidden, net.extra}), 4, 4);
  }
  for (int l = 0; l < 3; ++l) {
    const ConvS8Dims d = conv_dims(net, l);
    const int idx = tensor_index(PlanTensor::kAct1) + l;
    b.define(idx, d.out_bytes(), net0 + l, net0 + l + 1);
    b.define(scratch0 + net0 + l, conv2d_s8_scratch_bytes_for(path, d), net0 + l, net0 + l);
    if (inplace) {
      b.t[idx].inplace_of = l == 0 ? tensor_index(PlanTensor::kFrame) : idx - 1;
      b.t[idx].window = conv_overlap_window(d);
    }
  }
  // The concatenation: written by the projection (features) or by the caller's extra features
  // (from step net0 + 3 on), read by the head; kept to the end (it holds the hidden layer).
  b.define(tensor_index(PlanTensor::kConcat), net.head_in(), transfer ? src_steps - 1 : net0 + 3, end);
  b.define(scratch0 + net0 + 3, fully_connected_s8_scratch_bytes_for(path, FcS8Dims{net.flat(), net.hidden}), net0 + 3,
           net0 + 3);
  b.define(tensor_index(PlanTensor::kQAcc), static_cast<size_t>(net.actions) * sizeof(int32_t), net0 + 4, end);
  b.define(scratch0 + net0 + 4, fully_connected_s8_scratch_bytes_for(path, FcS8Dims{net.head_in(), net.actions}),
           net0 + 4, net0 + 4);
  // Place in order of creation (by first step, then index).
  for (int step = -1; step <= steps; ++step)
    for (int i = 0; i < b.n; ++i)
      if (b.t[i].used && b.t[i].first == step && !b.t[i].placed) b.place(i);
  long lo = 0, hi = 0;
  b.extent(&lo, &hi);
  for (int i = 0; i < b.n; ++i) {
    if (!b.t[i].used) continue;
    plan.offset[i] = static_cast<size_t>(b.t[i].offset - lo);
    plan.size[i] = static_cast<size_t>(b.t[i].size);
    if (b.t[i].inplace_of >= 0) {
      long flo = 0, fhi = 0;
      b.forbidden(i, b.t[i].inplace_of, &flo, &fhi);
      const long d = b.t[i].offset - b.t[b.t[i].inplace_of].offset;
      plan.order[i] = d >= fhi ? RowOrder::kDescending : RowOrder::kAscending;
    }
  }
  for (int s = 0; s < steps; ++s) plan.scratch_bytes[s] = plan.size[scratch0 + s];
  plan.total_bytes = static_cast<size_t>(hi - lo);
  plan.ok = true;
  return plan;
}

constexpr ArenaPlan plan_policy(const nn::CnnShape& net, KernelPath path) {
  return plan_policy(net, false, net, path);
}

// Bytes of the inference arena (activations + scratch) for batch 1.
constexpr size_t inference_arena_bytes(const nn::CnnShape& net, KernelPath path) {
  return plan_policy(net, path).total_bytes;
}
constexpr size_t transfer_arena_bytes(const nn::CnnShape& net, const nn::CnnShape& source, KernelPath path) {
  return plan_policy(net, true, source, path).total_bytes;
}

}  // namespace quant
}  // namespace sf
