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
// so the scratch is a compile-time constant: on the host 1 MiB per panel (an L2-sized
// block), or less when every product of the network is smaller.
// On the controller (no SIMD, no cache to block for) gemm_f32 is a plain loop kernel that
// needs no panels: Eigen's packed product keeps a heap fallback for missing panels, and the
// firmware image must not even link an allocator (tools/check_no_allocator.sh).
#if defined(__arm__) && !defined(__linux__)
#define SF_NN_EIGEN_GEMM 0
constexpr size_t kGemmPanelCapFloats = 0;
#else
#define SF_NN_EIGEN_GEMM 1
constexpr size_t kGemmPanelCapFloats = 256u * 1024u;
#endif

struct GemmScratch {
  float* block_a = nullptr;
  float* block_b = nullptr;
  float* result = nullptr;  // small product computed transposed (see layers.cpp), then copied
  size_t a_floats = 0;
  size_t b_floats = 0;
  size_t result_floats = 0;

  // Bytes to reserve in an arena for panels of the given capacities.
  static constexpr size_t arena_bytes(size_t a_floats, size_t b_floats, size_t result_floats = 0) {
    return (a_floats ? Arena::worst_case_bytes(a_floats * sizeof(float)) : 0) +
           (b_floats ? Arena::worst_case_bytes(b_floats * sizeof(float)) : 0) +
           (result_floats ? Arena::worst_case_bytes(result_floats * sizeof(float)) : 0);
  }
  // kOutOfMemory when the arena cannot hold the panels; this object is then left as it was.
  Status init(Arena& arena, size_t a_cap, size_t b_cap, size_t result_cap = 0);
};

enum class Op : uint8_t { kN, kT };

// Does nothing (C untouched) for a null A, B or C where the product reads or writes them, or
// a leading dimension smaller than the rows of a stored matrix with more than one column
// (BLAS's rule, which the callers in layers.cpp meet). The panel capacities are planned once
// by GemmScratch::init (too small panels only cost Eigen's heap fallback on the host).

void gemm_f32(Op op_a, Op op_b, uint32_t m, uint32_t n, uint32_t k, const float* a, uint32_t lda,
              const float* b, uint32_t ldb, float* c, uint32_t ldc, bool accumulate, GemmScratch& scratch);

}  // namespace nn
}  // namespace sf
