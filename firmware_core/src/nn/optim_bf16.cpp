// Adam with the bf16 weight copy fused into its pass (slowfeat/nn/cnn_bf16.h). Compiled
// for AVX512-BF16 by a target pragma, as layers_bf16.cpp.
#include "slowfeat/nn/cnn_bf16.h"

#if SF_NN_BF16
#include <immintrin.h>

#pragma GCC push_options
#pragma GCC target("avx512f,avx512bw,avx512vl,avx512dq,avx512bf16,fma")
#include "adam_avx512.h"
#include "bf16_lanes.h"
#include "linear_grad_tile.h"

namespace sf {
namespace nn {

namespace {

// fc1's rows r0 (and r0 + 1 when `rows` is 2), pair j = r0 / 2, with the gradient formed
// from the factors: whole 128-column pieces of a row pair from the registers of one
// gradient tile (Adam, then the row words of both rows and their pair words); the rest (a
// partial last piece, a lone last row) through a small buffer, element by element.
void fc1_pair_fused(const AdamLanes& lanes, const LinearGradFactors& f, const CnnShape& s, float* params, float* m,
                    float* v, CnnBf16Weights& w, uint32_t r0, uint32_t rows) {
  constexpr uint32_t kPiece = 128;
  const uint32_t flat = s.flat(), fw = bf16_words(flat);
  const size_t base = s.tensor_offset(6);
  const size_t at0 = base + static_cast<size_t>(r0) * flat, at1 = at0 + flat;
  uint32_t* words0 = w.fc1 + static_cast<size_t>(r0) * fw;
  uint32_t* words1 = words0 + fw;
  uint32_t* pairs = w.fc1_t ? w.fc1_t + static_cast<size_t>(r0 / 2) * flat : nullptr;
  uint32_t c = 0;
  if (rows == 2) {
    for (; c + kPiece <= flat; c += kPiece) {
      __m512 acc[2][8];
      linear_grad_tile<2, 8>(f, r0, c, 0xffff, acc);
      __m512 p0[8], p1[8];
#pragma GCC unroll 8
      for (int q = 0; q < 8; ++q) {
        p0[q] = adam_lanes_of(lanes, params + at0 + c + 16 * q, acc[0][q], m + at0 + c + 16 * q, v + at0 + c + 16 * q);
        p1[q] = adam_lanes_of(lanes, params + at1 + c + 16 * q, acc[1][q], m + at1 + c + 16 * q, v + at1 + c + 16 * q);
      }
#pragma GCC unroll 4
      for (int q = 0; q < 4; ++q) {
        _mm512_storeu_si512(words0 + c / 2 + 16 * q, bf16_row_words(p0[2 * q], p0[2 * q + 1]));
        _mm512_storeu_si512(words1 + c / 2 + 16 * q, bf16_row_words(p1[2 * q], p1[2 * q + 1]));
      }
      if (pairs)
#pragma GCC unroll 8
        for (int q = 0; q < 8; ++q) _mm512_storeu_si512(pairs + c + 16 * q, bf16_pair_words(p0[q], p1[q]));
    }
  }
  const size_t ldx = f.x_stride(), ldy = f.y_stride();
  for (; c < flat; c += kPiece) {
    const uint32_t cnt = flat - c < kPiece ? flat - c : kPiece;
    for (uint32_t r = 0; r < rows; ++r) {
      float g[kPiece];
      for (uint32_t e = 0; e < cnt; ++e) {
        float sum = 0.0f;
        for (uint32_t p = 0; p < f.parts; ++p)
          for (uint32_t n = 0; n < f.n[p]; ++n)  // (one rounding per term, as the tile's FMAs)
            sum = __builtin_fmaf(f.dy[p][n * ldy + r0 + r], f.x[p][n * ldx + c + e], sum);
        g[e] = sum;
      }
      const size_t at = (r == 0 ? at0 : at1) + c;
      adam_range(lanes, params + at, g, m + at, v + at, nullptr, cnt);
      bf16_pack_rows(params + at, flat, 1, cnt, (r == 0 ? words0 : words1) + c / 2, fw);
    }
    if (pairs) bf16_pack_row_pairs(params + at0 + c, flat, rows, cnt, pairs + c, flat);
  }
}

}  // namespace

void adam_f32_step_bf16(const AdamCoefficients& k, float grad_scale, const CnnShape& s, float* params, float* grads,
                        float* m, float* v, CnnBf16Weights& w, uint32_t task, uint32_t tasks,
                        const LinearGradFactors* fc1) {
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
    if (fc1) {
      fc1_pair_fused(lanes, *fc1, s, params, m, v, w, r0, rows);
      continue;
    }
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
#endif  // SF_NN_BF16
