// The bf16 GEMM kernels (slowfeat/nn/gemm_bf16.h) over the tiles of tile_kernels.h.
// Compiled for AVX512-BF16 by a target pragma whatever -march the build uses (callers check
// precision_supported() first); every header is included before the pragma so that nothing
// outside this file is compiled for that instruction set.
#include "slowfeat/nn/gemm_bf16.h"

#include <cstring>

#include "layer_checks.h"

#if SF_NN_BF16
#include <immintrin.h>

#pragma GCC push_options
#pragma GCC target("avx512f,avx512bw,avx512vl,avx512dq,avx512bf16,fma")
#define SF_NN_TILES_BF16 1
#include "tile_kernels.h"

namespace sf {
namespace nn {

using tiles::Bf16;

void gemm_bf16_bcast(const Bf16Bcast& g) {
  // What gemm_f32 refuses (gemm.h, the same check): a null operand, a row stride below the
  // row length of a matrix with more than one row. A's strides are free. C untouched.
  if (g.a == nullptr || !detail::lines_ok(g.b, g.steps, g.ldb, g.cols) || !detail::lines_ok(g.c, g.rows, g.ldc, g.cols))
    return;
  tiles::gemm_bcast<Bf16, 4, 6>(tiles::BcastArgs<Bf16>{g.rows, g.cols, g.steps, g.a, g.a_row, g.a_step, g.b, g.ldb,
                                                       g.c, g.ldc},
                                tiles::Epilogue{g.row_bias, g.relu, g.accumulate, nullptr});
}

void gemm_bf16_dot(uint32_t rows, uint32_t cols, uint32_t words, const uint32_t* a, size_t lda, const uint32_t* b,
                   size_t ldb, float* c, size_t ldc) {
  if (!detail::lines_ok(a, rows, lda, words) || !detail::lines_ok(b, cols, ldb, words) ||
      !detail::lines_ok(c, rows, ldc, cols))
    return;
  tiles::gemm_dot<Bf16, 4, 6>(tiles::DotArgs<Bf16>{rows, cols, words, a, lda, b, ldb, c, ldc}, 512, 1u << 30);
}

}  // namespace nn
}  // namespace sf

#pragma GCC pop_options

#else  // no bf16 on this build: precision_supported(kBf16) is false, so nothing calls these.

namespace sf {
namespace nn {

void gemm_bf16_bcast(const Bf16Bcast&) {}
void gemm_bf16_dot(uint32_t, uint32_t, uint32_t, const uint32_t*, size_t, const uint32_t*, size_t, float*, size_t) {}

}  // namespace nn
}  // namespace sf

#endif  // SF_NN_BF16
