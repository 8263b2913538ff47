// The fixed-order dot product behind every gradient norm of the train step: 16 float partial
// sums over the full blocks of 16 (lane j takes elements j, j + 16, ...: vectorisable without
// reassociation), the remainder added in double, then the 16 partial sums in lane order.
// One out-of-line definition (optim.cpp), so that every caller, whatever its translation
// unit's instruction set, gets the same bits for the same input: the clip scale of a step,
// and with it the whole run, depends on them.
#pragma once

#include <cstddef>

namespace sf {
namespace nn {
namespace detail {

double fixed_order_dot(const float* a, const float* b, size_t n);
inline double fixed_order_sum_squares(const float* x, size_t n) { return fixed_order_dot(x, x, n); }

}  // namespace detail
}  // namespace nn
}  // namespace sf
