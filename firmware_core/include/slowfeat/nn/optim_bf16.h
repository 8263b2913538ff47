// Adam with the bf16 weight copy written in the same pass (precision bf16): the update of
// optim.h, then each updated piece converted while it is in L1 (defined in optim_bf16.cpp).
#pragma once

#include <cstdint>

#include "slowfeat/nn/cnn_bf16.h"
#include "slowfeat/nn/optim.h"

namespace sf {
namespace nn {

// One Adam step over the parameter block (bit-identical to adam_f32_step_and_clear, grads
// zeroed) that writes the bf16 copy `w` of the updated weights in the same pass: fc1 is
// updated two rows at a time, a few hundred columns at a time, and each piece is converted
// while it is in L1; the small tensors are converted after their update. Task `task` of
// `tasks` (1 or 2) takes its share of fc1's row pairs; task 0 also takes the other tensors.
// Does nothing for what adam_f32_step_and_clear refuses (null blocks, a NaN/Inf grad_scale,
// the NaN coefficients AdamCoefficients::at gives a refused config or t = 0), weights not
// w.ready_for(s, w.backward), or task >= tasks.
void adam_f32_step_bf16(const AdamCoefficients& k, float grad_scale, const CnnShape& s, float* params, float* grads,
                        float* m, float* v, CnnBf16Weights& w, uint32_t task = 0, uint32_t tasks = 1);

}  // namespace nn
}  // namespace sf
