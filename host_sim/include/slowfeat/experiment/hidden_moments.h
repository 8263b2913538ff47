// A fingerprint of the activation dataset's hidden.npy that survives a change of float kernels.
//
// The hidden activations are float32 outputs of the source network, whose products sum in a
// different order on each instruction set the float kernels are built for (nn/precision.h,
// float_kernels_isa): the same source, settings and decisions give an avx512f build and an
// avx2+fma build hidden arrays that differ in their last bits (measured on the paper's
// dataset, 7,739 x 512: at most 1.9e-6 with a largest activation of 10.7, every other array
// identical). A CRC cannot tell that from a changed network, so collect.json also records each
// unit's sum and sum of squares and the largest magnitude, and a dataset regenerated with other
// float kernels is accepted when they agree within what rounding of every element by at most
// kRoundingBound of the largest magnitude can change.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace sf {
namespace experiment {

// Per-element bound, relative to the largest magnitude: 50x the difference measured above.
inline constexpr double kRoundingBound = 1e-5;

struct HiddenMoments {
  std::vector<double> sum, sum_sq;  // per unit, accumulated in row order
  double max_abs = 0.0;
};

// Of `rows` x `units` row-major activations.
HiddenMoments hidden_moments(const float* hidden, size_t rows, size_t units);

nlohmann::json to_json(const HiddenMoments& m);
// Throws std::runtime_error naming `what` when `j` is not a to_json() object.
HiddenMoments hidden_moments_from_json(const nlohmann::json& j, const std::string& what);

// Empty when `got` may be `recorded` with each of its `rows` x units elements rounded by at most
// kRoundingBound x the largest magnitude; else what differs beyond that (the first unit, its
// difference and the bound).
std::string beyond_rounding(const HiddenMoments& recorded, const HiddenMoments& got, size_t rows);

}  // namespace experiment
}  // namespace sf
