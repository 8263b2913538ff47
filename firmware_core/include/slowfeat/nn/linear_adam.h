// Adam on a linear layer's weight whose gradient is never stored: dW = dy^T x (summed over
// the batch) is computed tile by tile inside the Adam pass and applied at once, and its
// squared norm (for the clip factor, needed before the update) comes from the batch's Gram
// matrices instead of the 2 M-element gradient. For fc1 of the paper network this removes
// the 8 MB gradient's write, read and clearing from every train step.
//
//   ||dy^T x||_F^2 = sum_{n,m} (x_n . x_m) (dy_n . dy_m)        (n, m over the batch)
//
// The batch may come in slices (one per task of a split train step); results do not depend
// on where it is cut.
#pragma once

#include <cstddef>
#include <cstdint>

#include "slowfeat/nn/optim.h"
#include "slowfeat/nn/precision.h"

namespace sf {
namespace nn {

// Rows [0, rows) of x [.][in] (row stride ldx) and of dy [.][out] (row stride ldy): a part
// of the batch.
struct LinearBatchSlice {
  const float* x;
  size_t ldx;
  const float* dy;
  size_t ldy;
  uint32_t rows;
};

// ||dy^T x||_F^2 over all slices, through the Gram matrices (sums in double).
double linear_weight_grad_sq(const LinearBatchSlice* slices, uint32_t count, uint32_t in, uint32_t out);

// One Adam step (as adam_f32_apply with grad_scale) on rows [row0, row1) of w [out][in] and
// of its moments m, v, with the gradient dy^T x of the slices. On AVX-512 hosts the same
// bits as linear_f32_backward's dW (one slice) followed by adam_f32_apply; elsewhere a plain
// loop (also the reference of the tests).
void adam_linear_f32(const AdamCoefficients& k, float grad_scale, const LinearBatchSlice* slices, uint32_t count,
                     uint32_t in, uint32_t out, uint32_t row0, uint32_t row1, float* w, float* m, float* v);
void adam_linear_f32_reference(const AdamCoefficients& k, float grad_scale, const LinearBatchSlice* slices,
                               uint32_t count, uint32_t in, uint32_t out, uint32_t row0, uint32_t row1, float* w,
                               float* m, float* v);
// True when adam_linear_f32 runs the AVX-512 tiles (the nn sources built with AVX-512).
bool adam_linear_f32_fused();

#if SF_NN_BF16
// A slice's bf16 operands as pair words (slowfeat/nn/bf16.h): x ([bf16_words(rows)][in])
// and dy ([bf16_words(rows)][out]), samples paired.
struct LinearBf16Slice {
  const uint32_t* x_pairs;
  const uint32_t* dy_pairs;
  uint32_t pairs;
};
// Packs a slice's operands (x_pairs: bf16_words(rows) * in words, dy_pairs: * out words).
void linear_bf16_pack_slice(const LinearBatchSlice& slice, uint32_t in, uint32_t out, uint32_t* x_pairs,
                            uint32_t* dy_pairs);
// linear_weight_grad_sq of the slices' bf16 operands (what the bf16 product sees).
double linear_weight_grad_sq_bf16(const LinearBf16Slice* slices, uint32_t count, uint32_t in, uint32_t out);
// adam_linear_f32 with the gradient from the bf16 operands (VDPBF16PS, float32
// accumulation), writing the updated rows' bf16 copies too: row words ([out][bf16_words(in)])
// and pair words ([bf16_words(out)][in]; nullptr: none). row0 and row1 even (or row1 = out).
void adam_linear_bf16(const AdamCoefficients& k, float grad_scale, const LinearBf16Slice* slices, uint32_t count,
                      uint32_t in, uint32_t out, uint32_t row0, uint32_t row1, float* w, float* m, float* v,
                      uint32_t* w_rows, uint32_t* w_pairs);
#endif

}  // namespace nn
}  // namespace sf
