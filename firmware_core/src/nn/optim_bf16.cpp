// Adam with the bf16 weight copy fused into its pass (slowfeat/nn/optim_bf16.h). Compiled
// for AVX512-BF16 by a target pragma, as layers_bf16.cpp.
#include "slowfeat/nn/optim_bf16.h"

#include <cmath>

#include "optim_checks.h"

#if SF_NN_BF16
#include <immintrin.h>

#pragma GCC push_options
#pragma GCC target("avx512f,avx512bw,avx512vl,avx512dq,avx512bf16,fma")
#include "adam_avx512.h"
#include "bf16_lanes.h"

namespace sf {
namespace nn {

void adam_f32_step_bf16(const AdamCoefficients& k, float grad_scale, const CnnShape& s, float* params, float* grads,
                        float* m, float* v, CnnBf16Weights& w, uint32_t task, uint32_t tasks) {
  // What adam_f32_step_and_clear refuses (optim.h), weights not made for `s`, or a task
  // outside 0..tasks-1: nothing written.
  if (params == nullptr || grads == nullptr || m == nullptr || v == nullptr || !std::isfinite(grad_scale) ||
      !detail::adam_coefficients_ok(k) || !w.ready_for(s, w.backward) || tasks == 0 || task >= tasks)
    return;
  if (task == 0) {
    // Everything but fc1's weight: the convolutions and all biases, then fc2; then the
    // (small) conv weights' copies from the updated values.
    adam_f32_apply(k, grad_scale, params, grads, m, v, s.tensor_offset(6), true);
    const size_t rest = s.tensor_offset(7);
    adam_f32_apply(k, grad_scale, params + rest, grads + rest, m + rest, v + rest, s.param_floats() - rest, true);
    for (int l = 0; l < 3; ++l) {
      const float* t = cnn_tensor(s, params, 2 * l);
      const uint32_t kk = s.conv_in(l) * 9u, o = s.conv_out(l);
      bf16_pack_rows(t, kk, o, kk, w.conv[l], bf16_words(kk));
      if (w.backward) bf16_pack_row_pairs(t, kk, o, kk, w.conv_t[l], kk);
    }
  }
  // fc1, one row pair at a time: Adam on each row writes the row's words for the forward
  // (row words) from the registers; then the pair words for dx come from the two updated
  // rows while they are in L1 (32 KiB for the paper network). One pass over the float32
  // state. (Both rows lane by lane in registers measured slower: eleven store streams.)
  // The tensor's zero padding after its last row stays zero either way.
  const AdamLanes lanes(k, grad_scale);
  const uint32_t flat = s.flat(), fw = bf16_words(flat), pairs = bf16_words(s.hidden);
  const uint32_t j0 = static_cast<uint32_t>(static_cast<uint64_t>(pairs) * task / tasks);
  const uint32_t j1 = static_cast<uint32_t>(static_cast<uint64_t>(pairs) * (task + 1) / tasks);
  const size_t base = s.tensor_offset(6);
  for (uint32_t j = j0; j < j1; ++j) {
    const uint32_t r0 = 2 * j, rows = r0 + 1 < s.hidden ? 2 : 1;
    for (uint32_t r = 0; r < rows; ++r) {
      const size_t at = base + static_cast<size_t>(r0 + r) * flat;
      float *p = params + at, *g = grads + at, *mm = m + at, *vv = v + at;
      uint32_t* words = w.fc1 + static_cast<size_t>(r0 + r) * fw;
      uint32_t c = 0;
      for (; c + 32 <= flat; c += 32) {
        const __m512 lo = adam_lanes(lanes, p + c, g + c, mm + c, vv + c, g + c);
        const __m512 hi = adam_lanes(lanes, p + c + 16, g + c + 16, mm + c + 16, vv + c + 16, g + c + 16);
        _mm512_storeu_si512(words + c / 2, bf16_row_words(lo, hi));
      }
      if (c < flat) {
        const uint32_t left = flat - c;
        adam_range(lanes, p + c, g + c, mm + c, vv + c, g + c, left);
        const __m512 lo = _mm512_maskz_loadu_ps(bf16_lane_mask(left), p + c);
        const __m512 hi = _mm512_maskz_loadu_ps(bf16_lane_mask(left > 16 ? left - 16 : 0), p + c + 16);
        _mm512_mask_storeu_epi32(words + c / 2, bf16_lane_mask((left + 1) / 2), bf16_row_words(lo, hi));
      }
    }
    if (w.fc1_t) {
      const float* p0 = params + base + static_cast<size_t>(r0) * flat;
      bf16_pack_row_pairs(p0, flat, rows, flat, w.fc1_t + static_cast<size_t>(j) * flat, flat);
    }
  }
}

}  // namespace nn
}  // namespace sf

#pragma GCC pop_options

#else  // no bf16 on this build: precision_supported(kBf16) is false, so nothing calls these.

namespace sf {
namespace nn {

void adam_f32_step_bf16(const AdamCoefficients&, float, const CnnShape&, float*, float*, float*, float*, CnnBf16Weights&,
                        uint32_t, uint32_t) {}

}  // namespace nn
}  // namespace sf

#endif  // SF_NN_BF16
