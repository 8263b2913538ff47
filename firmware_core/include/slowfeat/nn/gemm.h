// Single-precision GEMM over caller buffers: Eigen's packed kernels (gebp) driven with
// packing panels that live in caller memory, so that a product never allocates (Eigen's own
// product operator allocates its panels on the heap once they exceed 128 KiB).
//
// All matrices are column-major with a leading dimension, BLAS style:
//   C[m x n] = (accumulate ? C : 0) + op(A)[m x k] * op(B)[k x n]
// where op(X) = X or X^T. A row-major R x C array is a column-major C x R matrix, which is
// how the layers map their row-major tensors.
#pragma once

#include <cstddef>
#include <cstdint>

#include "slowfeat/core/arena.h"
#include "slowfeat/core/status.h"

namespace sf {
namespace nn {

// Packing panel capacities (floats). Eigen's cache-derived block sizes are clamped to these,
// so the scratch is a compile-time constant: 1 MiB for the A panel (an L2-sized block) and
// 1 MiB for the B panel, or less when every product of the network is smaller.
constexpr size_t kGemmPanelCapFloats = 256u * 1024u;

struct GemmScratch {
  float* block_a = nullptr;
  float* block_b = nullptr;
  size_t a_floats = 0;
  size_t b_floats = 0;

  // Bytes to reserve in an arena for panels of the given capacities.
  static constexpr size_t arena_bytes(size_t a_floats, size_t b_floats) {
    return Arena::worst_case_bytes(a_floats * sizeof(float)) + Arena::worst_case_bytes(b_floats * sizeof(float));
  }
  Status init(Arena& arena, size_t a_cap, size_t b_cap);
};

enum class Op : uint8_t { kN, kT };

void gemm_f32(Op op_a, Op op_b, uint32_t m, uint32_t n, uint32_t k, const float* a, uint32_t lda,
              const float* b, uint32_t ldb, float* c, uint32_t ldc, bool accumulate, GemmScratch& scratch);

}  // namespace nn
}  // namespace sf
