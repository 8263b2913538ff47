// bf16 numbers as the learner's products use them (precision bf16, see precision.h): the
// rounding, and the two packed layouts the AVX512-BF16 kernels read (gemm_bf16.h, the kernels;
// layers_bf16.h, the layers built on them). The packing runs on bf16 builds (SF_NN_BF16) and
// does nothing elsewhere: call it only after precision_supported().
//
// A bf16 value is the upper half of a float32 (8 exponent bits, 7 mantissa bits). The
// kernels read 32-bit words holding two bf16 values adjacent along the reduction (the
// lower half first), and VDPBF16PS adds both products to a float32 lane:
//   row words    a row of n floats -> ceil(n/2) words (x[2j], x[2j+1]); the pairs run
//                along the row (for reductions over the row)
//   pair words   two rows r0, r1 of n floats -> n words (r0[j], r1[j]); the pairs run
//                across rows (for reductions down the columns)
// An odd count is padded with a zero (which adds nothing).
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>

#include "slowfeat/nn/precision.h"

namespace sf {
namespace nn {

// float -> bf16 as VCVTNE2PS2BF16 does it: round to nearest even, denormal inputs to
// (signed) zero, NaN stays a quiet NaN. The reference for tests and scalar code.
inline uint16_t bf16_from_float(float f) {
  uint32_t u;
  std::memcpy(&u, &f, sizeof(u));
  if ((u & 0x7fffffffu) > 0x7f800000u) return static_cast<uint16_t>((u >> 16) | 0x0040u);  // quiet NaN
  if ((u & 0x7f800000u) == 0u) return static_cast<uint16_t>((u >> 16) & 0x8000u);         // zero, denormal
  u += 0x7fffu + ((u >> 16) & 1u);
  return static_cast<uint16_t>(u >> 16);
}
inline float bf16_to_float(uint16_t h) {
  const uint32_t u = static_cast<uint32_t>(h) << 16;
  float f;
  std::memcpy(&f, &u, sizeof(f));
  return f;
}
// The float nearest to f that bf16 represents (what a bf16 product sees of f).
inline float bf16_round(float f) { return bf16_to_float(bf16_from_float(f)); }

constexpr uint32_t bf16_words(uint32_t n) { return (n + 1u) / 2u; }

// Both do nothing (out untouched) for a null x or out, or a row stride below its row length
// where there is more than one row (ld < n; ld_out below the words of one output row).
// Row words: `rows` rows of n floats (row stride ld) -> rows x bf16_words(n) words (row
// stride ld_out words).
void bf16_pack_rows(const float* x, size_t ld, uint32_t rows, uint32_t n, uint32_t* out, size_t ld_out);
// Pair words: rows (2j, 2j+1) of x -> row j of out (n words, row stride ld_out); an odd
// last row pairs with zeros. Produces bf16_words(rows) rows.
void bf16_pack_row_pairs(const float* x, size_t ld, uint32_t rows, uint32_t n, uint32_t* out, size_t ld_out);

}  // namespace nn
}  // namespace sf
