// A linear layer's Adam step with its weight gradient formed inside the step.
//
// The weight gradient of y = x W^T + b over a batch is a sum of outer products,
//   dW[o][i] = sum_n dy[n][o] x[n][i],
// a product with a reduction of only `batch` terms over a large output (fc1 of the paper
// network: 32 terms, 512 x 4096 = 8 MB). Written out, that gradient costs a store of the
// whole tensor in the backward, and a load (and a clearing store) in Adam: three passes over
// 8 MB for 64 multiply-adds per element. Here each register tile of dW is computed from the
// batch's x and dy (which stay in L1/L2) and Adam updates the weights from the registers, so
// the gradient never reaches memory and the product runs while Adam streams W, m and v.
//
// The gradient-norm clip needs ||dW|| before the update: linear_weight_grad_sq gives it from
// the batch's Gram matrices, ||dY^T X||_F^2 = sum_{n,k} (dy_n . dy_k)(x_n . x_k), in
// O(batch^2 (in + out)) instead of a pass over the tensor. It equals the sum of squares of
// the stored gradient up to rounding (relative differences ~1e-7, tests/nn/linear_adam_test.cpp).
//
// The samples may come in up to kMaxParts parts (the tasks of a split train step, each with
// its own workspace); the sum runs over part 0's samples, then part 1's, in order. On the
// AVX-512 host build the per-element summation order is that of linear_f32_backward's dW, so
// the one-part update gives the bits of "backward, then adam_f32_apply".
//
// The DQN's fp32 train step uses it for fc1. Its bf16 step does not: there the stored dW is a
// bf16 product at half the multiply-adds, and forming it in float32 here measured ~10%
// slower over the whole step (docs/network.md).
#pragma once

#include <cstddef>
#include <cstdint>

#include "slowfeat/nn/optim.h"

namespace sf {
namespace nn {

// The samples of a weight gradient: part p has n[p] rows x [n][ldx] (in floats used) and
// dy [n][ldy] (out floats used).
struct LinearGradFactors {
  static constexpr uint32_t kMaxParts = 2;
  uint32_t in = 0, out = 0;
  uint32_t ldx = 0, ldy = 0;  // row strides (0 = in / out)
  uint32_t parts = 0;
  const float* x[kMaxParts] = {};
  const float* dy[kMaxParts] = {};
  uint32_t n[kMaxParts] = {};
  uint32_t x_stride() const { return ldx ? ldx : in; }
  uint32_t y_stride() const { return ldy ? ldy : out; }
};

// Argument checks (O(1)): both functions refuse factors with in or out 0, parts outside
// 1..kMaxParts, a null x or dy in a part with n > 0, or a row stride below the row length;
// linear_weight_grad_sq then returns NaN, linear_adam_f32 does nothing (weights and moments
// untouched), as it does for null w/m/v, rows outside [0, out), a NaN/Inf grad_scale, or the
// NaN coefficients AdamCoefficients::at gives a refused config.

// ||sum_n dy[n] x[n]^T||_F^2 (double accumulation of the Gram products).
double linear_weight_grad_sq(const LinearGradFactors& f);

// Rows [row0, row1) of W [out][in] (row stride in): g = the factors' dW, then the update of
// adam_f32_apply (g scaled by grad_scale) on w, m, v. Rows are independent: running a row
// range piece by piece gives the same bits.
void linear_adam_f32(const AdamCoefficients& k, float grad_scale, const LinearGradFactors& f, float* w, float* m,
                     float* v, uint32_t row0, uint32_t row1);

}  // namespace nn
}  // namespace sf
