#include "slowfeat/nn/gemm.h"

#include <algorithm>
#include <cstring>

#include "layer_checks.h"
#include "slowfeat/nn/precision.h"

#if SF_NN_EIGEN_GEMM
#include "eigen_nn.h"
#endif

namespace sf {
namespace nn {

Status GemmScratch::init(Arena& arena, size_t a_cap, size_t b_cap, size_t result_cap) {
  float* const a = a_cap ? arena.allocate_array<float>(a_cap).data() : nullptr;
  float* const b = b_cap ? arena.allocate_array<float>(b_cap).data() : nullptr;
  float* const r = result_cap ? arena.allocate_array<float>(result_cap).data() : nullptr;
  if ((a_cap && a == nullptr) || (b_cap && b == nullptr) || (result_cap && r == nullptr))
    return Status(StatusCode::kOutOfMemory, "gemm scratch: arena too small");
  block_a = a;
  block_b = b;
  result = r;
  a_floats = a_cap;
  b_floats = b_cap;
  result_floats = result_cap;
  return Status::ok();
}

namespace {

// The O(1) refusals of gemm_f32 (gemm.h): null operands it would touch, leading dimensions
// below the stored rows of a matrix with more than one column (layer_checks.h, shared with
// the bf16 kernels).
bool gemm_args_ok(Op op_a, Op op_b, uint32_t m, uint32_t n, uint32_t k, const float* a, uint32_t lda, const float* b,
                  uint32_t ldb, const float* c, uint32_t ldc) {
  if (m == 0 || n == 0) return true;  // C is empty: nothing is read or written
  if (!detail::lines_ok(c, n, ldc, m)) return false;
  if (k == 0) return true;
  const uint32_t a_rows = op_a == Op::kN ? m : k, a_cols = op_a == Op::kN ? k : m;
  const uint32_t b_rows = op_b == Op::kN ? k : n, b_cols = op_b == Op::kN ? n : k;
  return detail::lines_ok(a, a_cols, lda, a_rows) && detail::lines_ok(b, b_cols, ldb, b_rows);
}

}  // namespace

#if SF_NN_EIGEN_GEMM
namespace {

using Eigen::Index;
namespace ei = Eigen::internal;

Index round_down(Index v, Index multiple) { return v >= multiple ? v / multiple * multiple : (v > 0 ? v : 1); }

// level3_blocking whose panels point into our scratch. Sizes follow Eigen's cache-based
// heuristic, clamped to the scratch capacity (so results and speed match Eigen's product).
class ScratchBlocking : public ei::level3_blocking<float, float> {
 public:
  ScratchBlocking(Index m, Index n, Index k, GemmScratch& s) {
    Index kc = k, mc = m, nc = n;
    ei::computeProductBlockingSizes<float, float, 1>(kc, mc, nc, Index(1));
    // Clamp to capacity: shrink mc, then nc, keeping multiples of the register block.
    const Index a_cap = static_cast<Index>(s.a_floats), b_cap = static_cast<Index>(s.b_floats);
    if (kc > a_cap) kc = a_cap;
    if (kc > b_cap) kc = b_cap;
    if (mc * kc > a_cap) mc = round_down(a_cap / kc, 16);
    if (kc * nc > b_cap) nc = round_down(b_cap / kc, 4);
    m_kc = kc;
    m_mc = mc;
    m_nc = nc;
    m_blockA = s.block_a;
    m_blockB = s.block_b;
  }
};

template <int LhsOrder, int RhsOrder>
void run(Index m, Index n, Index k, const float* a, Index lda, const float* b, Index ldb, float* c, Index ldc,
         GemmScratch& s) {
  ScratchBlocking blocking(m, n, k, s);
  ei::general_matrix_matrix_product<Index, float, LhsOrder, false, float, RhsOrder, false, Eigen::ColMajor, 1>::run(
      m, n, k, a, lda, b, ldb, c, 1, ldc, 1.0f, blocking, nullptr);
}

}  // namespace

void gemm_f32(Op op_a, Op op_b, uint32_t m, uint32_t n, uint32_t k, const float* a, uint32_t lda, const float* b,
              uint32_t ldb, float* c, uint32_t ldc, bool accumulate, GemmScratch& s) {
  if (!gemm_args_ok(op_a, op_b, m, n, k, a, lda, b, ldb, c, ldc)) return;
  if (!accumulate) {
    for (uint32_t j = 0; j < n; ++j) std::memset(c + static_cast<size_t>(j) * ldc, 0, sizeof(float) * m);
  }
  if (m == 0 || n == 0 || k == 0) return;
  // n == 1 (batch-1 inference through a linear layer): a matrix-vector product. Eigen's GEMV
  // needs no panels and streams the matrix once.
  if (n == 1 && op_b == Op::kN) {
    Eigen::Map<Eigen::VectorXf> y(c, m);
    Eigen::Map<const Eigen::VectorXf> x(b, k);
    if (op_a == Op::kN) {
      Eigen::Map<const Eigen::MatrixXf, 0, Eigen::OuterStride<>> A(a, m, k, Eigen::OuterStride<>(lda));
      y.noalias() += A * x;
    } else {
      Eigen::Map<const Eigen::MatrixXf, 0, Eigen::OuterStride<>> At(a, k, m, Eigen::OuterStride<>(lda));
      y.noalias() += At.transpose() * x;
    }
    return;
  }
  const bool ta = op_a == Op::kT, tb = op_b == Op::kT;
  if (!ta && !tb) run<Eigen::ColMajor, Eigen::ColMajor>(m, n, k, a, lda, b, ldb, c, ldc, s);
  else if (ta && !tb) run<Eigen::RowMajor, Eigen::ColMajor>(m, n, k, a, lda, b, ldb, c, ldc, s);
  else if (!ta && tb) run<Eigen::ColMajor, Eigen::RowMajor>(m, n, k, a, lda, b, ldb, c, ldc, s);
  else run<Eigen::RowMajor, Eigen::RowMajor>(m, n, k, a, lda, b, ldb, c, ldc, s);
}

#else  // controller: loop kernel, column by column of C

void gemm_f32(Op op_a, Op op_b, uint32_t m, uint32_t n, uint32_t k, const float* a, uint32_t lda, const float* b,
              uint32_t ldb, float* c, uint32_t ldc, bool accumulate, GemmScratch&) {
  if (!gemm_args_ok(op_a, op_b, m, n, k, a, lda, b, ldb, c, ldc)) return;
  auto b_at = [&](uint32_t p, uint32_t j) {
    return op_b == Op::kN ? b[static_cast<size_t>(j) * ldb + p] : b[static_cast<size_t>(p) * ldb + j];
  };
  for (uint32_t j = 0; j < n; ++j) {
    float* cj = c + static_cast<size_t>(j) * ldc;
    if (!accumulate)
      for (uint32_t i = 0; i < m; ++i) cj[i] = 0.0f;
    if (op_a == Op::kN) {  // column p of A is contiguous: axpy per p
      for (uint32_t p = 0; p < k; ++p) {
        const float bpj = b_at(p, j);
        const float* ap = a + static_cast<size_t>(p) * lda;
        for (uint32_t i = 0; i < m; ++i) cj[i] += ap[i] * bpj;
      }
    } else {  // op(A)(i, p) = A(p, i): column i of the stored matrix is contiguous: dot per i
      for (uint32_t i = 0; i < m; ++i) {
        const float* ai = a + static_cast<size_t>(i) * lda;
        float acc = 0.0f;
        for (uint32_t p = 0; p < k; ++p) acc += ai[p] * b_at(p, j);
        cj[i] += acc;
      }
    }
  }
}

#endif

// Defined here, in a file compiled with the nn kernels' -march, so that it names their ISA.
const char* float_kernels_isa() {
#if defined(__AVX512F__)
  return "avx512f";
#elif defined(__AVX2__) && defined(__FMA__)
  return "avx2+fma";
#elif defined(__x86_64__)
  return "x86-64";
#elif defined(__arm__) || defined(__aarch64__)
  return "arm";
#else
  return "other";
#endif
}

}  // namespace nn
}  // namespace sf
