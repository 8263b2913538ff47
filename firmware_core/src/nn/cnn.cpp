#include "slowfeat/nn/cnn.h"

#include <cmath>
#include <cstring>

#include "cnn_checks.h"
#include "slowfeat/nn/cnn_bf16.h"
#include "slowfeat/nn/layers.h"
#include "slowfeat/nn/precision.h"

#if defined(__AVX512VBMI__)
#include <immintrin.h>
#endif

namespace sf {
namespace nn {

namespace {

const char* const kTensorNames[CnnShape::kTensors] = {"0.weight", "0.bias", "2.weight", "2.bias", "4.weight",
                                                      "4.bias",   "7.weight", "7.bias", "9.weight", "9.bias"};

float* take(Arena& arena, size_t floats) { return arena.allocate_array<float>(floats).data(); }

uint32_t fan_in(const CnnShape& s, int t) {
  const int layer = t / 2;
  if (layer < 3) return s.conv_in(layer) * CnnShape::kKernel * CnnShape::kKernel;
  return layer == 3 ? s.flat() : s.head_in();
}

}  // namespace

const char* cnn_tensor_name(int t) { return t >= 0 && t < CnnShape::kTensors ? kTensorNames[t] : ""; }

Status check_cnn_shape(const CnnShape& s) {
  if (s.in_channels == 0 || s.in_size == 0 || s.conv1 == 0 || s.conv2 == 0 || s.conv3 == 0 || s.hidden == 0 ||
      s.actions == 0)
    return Status(StatusCode::kInvalidArgument, "cnn shape: channels, input size, hidden units and actions must be > 0");
  // The parameter count in 64 bits, each factor < 2^32: the constexpr size_t sizes of
  // CnnShape wrap on a 32-bit controller long before this does.
  const uint64_t k2 = static_cast<uint64_t>(CnnShape::kKernel) * CnnShape::kKernel;
  const uint64_t after = (static_cast<uint64_t>(s.in_size) + 1u) >> 3;
  const uint64_t flat = s.conv3 * after * after;
  const uint64_t head = static_cast<uint64_t>(s.hidden) + s.extra;
  const uint64_t params = k2 * (static_cast<uint64_t>(s.in_channels) * s.conv1 + static_cast<uint64_t>(s.conv1) * s.conv2 +
                                static_cast<uint64_t>(s.conv2) * s.conv3) +
                          flat * s.hidden + head * s.actions + 10u * 16u;
  const uint64_t frame = static_cast<uint64_t>(s.in_size) * s.in_size * s.in_channels;
  const uint64_t limit = static_cast<uint64_t>(static_cast<size_t>(-1)) / 16u;
  if (s.in_size > 0xFFFFu || flat > 0xFFFFFFFFu || head > 0xFFFFFFFFu || params > limit || frame > limit)
    return Status(StatusCode::kInvalidArgument, "cnn shape: too large for this address space");
  return Status::ok();
}

Status cnn_check_call(const CnnShape& s, const float* params, uint32_t n, const float* extra, const CnnWorkspace& ws,
                      bool backward, const float* grads, const CnnProducts& products) {
  if (ws.x0 == nullptr || ws.capacity == 0) return Status(StatusCode::kInvalidArgument, "cnn: workspace not initialised");
  if (std::memcmp(&ws.shape, &s, sizeof(CnnShape)) != 0)
    return Status(StatusCode::kInvalidArgument, "cnn: workspace initialised for another shape");
  if (n == 0) return Status(StatusCode::kInvalidArgument, "cnn: batch of 0 frames");
  if (n > ws.capacity) return Status(StatusCode::kOutOfMemory, "cnn: batch larger than the workspace's capacity");
  if (params == nullptr) return Status(StatusCode::kInvalidArgument, "cnn: null parameter block");
  if (s.extra != 0 && extra == nullptr && !backward)
    return Status(StatusCode::kInvalidArgument, "cnn: null extra features for a shape with extra > 0");
  if (backward && !ws.learning) return Status(StatusCode::kInvalidArgument, "cnn: backward on an acting workspace");
  if (backward && grads == nullptr) return Status(StatusCode::kInvalidArgument, "cnn: null gradient block");
  if (products.bf16 != nullptr) {
    SF_RETURN_IF_ERROR(precision_supported(Precision::kBf16));
    const CnnBf16Weights& w = *products.bf16;
    if (!w.ready_for(s, false))
      return Status(StatusCode::kInvalidArgument, "cnn: bf16 weights not initialised, or for another shape");
    if (backward && !w.ready_for(s, true))
      return Status(StatusCode::kInvalidArgument, "cnn: bf16 backward needs the weights' backward copy");
    const CnnBf16Scratch* sc = products.scratch;
    if (sc == nullptr || sc->words == nullptr) return Status(StatusCode::kInvalidArgument, "cnn: bf16 products without scratch");
    if (sc->capacity < CnnBf16Scratch::words_needed(s, n, backward) || (backward && sc->dw == nullptr))
      return Status(StatusCode::kOutOfMemory, "cnn: bf16 scratch too small for this batch");
  }
  return Status::ok();
}

Status CnnWorkspace::init(const CnnShape& s, uint32_t batch, bool learn, Arena& arena, bool keep_col) {
  SF_RETURN_IF_ERROR(detail::check_cnn_batch(s, batch));
  shape = CnnShape{};  // valid only once every buffer is in place
  capacity = batch;
  learning = learn;
  x0 = take(arena, static_cast<size_t>(batch) * s.input_floats());
  bool ok = x0 != nullptr;
  ok = (block = take(arena, col_floats(s, batch))) != nullptr && ok;
  for (int l = 0; l < 3; ++l) col[l] = nullptr;
  if (learn && keep_col)
    for (int l = 0; l < 3; ++l) ok = (col[l] = take(arena, conv_dims(s, l, batch).col_floats())) != nullptr && ok;
  for (int l = 0; l < 3; ++l) ok = (act[l] = take(arena, conv_out_floats(s, l, batch))) != nullptr && ok;
  ok = (flat = take(arena, static_cast<size_t>(batch) * s.flat())) != nullptr && ok;
  ok = (z = take(arena, static_cast<size_t>(batch) * s.head_in())) != nullptr && ok;
  ok = (q = take(arena, static_cast<size_t>(batch) * s.actions)) != nullptr && ok;
  if (learn) {
    ok = (dq = take(arena, static_cast<size_t>(batch) * s.actions)) != nullptr && ok;
    ok = (dz = take(arena, static_cast<size_t>(batch) * s.head_in())) != nullptr && ok;
    ok = (dflat = take(arena, static_cast<size_t>(batch) * s.flat())) != nullptr && ok;
    for (int l = 0; l < 3; ++l) ok = (dact[l] = take(arena, conv_out_floats(s, l, batch))) != nullptr && ok;
  }
  if (!ok) return Status(StatusCode::kOutOfMemory, "cnn workspace: arena too small");
  const GemmPanels p = gemm_panels(s, batch, learn);
  SF_RETURN_IF_ERROR(gemm.init(arena, p.a, p.b, p.result));
  shape = s;
  return Status::ok();
}

void cnn_init_params(const CnnShape& s, float* block, Pcg32& rng) {
  if (block == nullptr || !check_cnn_shape(s).is_ok()) return;
  std::memset(block, 0, s.param_bytes());
  for (int t = 0; t < CnnShape::kTensors; ++t) {
    const float bound = 1.0f / std::sqrt(static_cast<float>(fan_in(s, t)));
    float* p = cnn_tensor(s, block, t);
    const size_t n = s.tensor_count(t);
    for (size_t i = 0; i < n; ++i) {
      // 2u - 1 is exact in float, so this is one rounding whatever the compiler contracts.
      const float centred = 2.0f * rng.uniform() - 1.0f;
      p[i] = centred * bound;
    }
  }
}

void cnn_load_frames(const CnnShape& s, const uint8_t* const* frames, uint32_t n, float* x0) {
  if (frames == nullptr || x0 == nullptr) return;
  for (uint32_t i = 0; i < n; ++i)
    if (frames[i] == nullptr) return;
  const uint32_t pixels = s.frame_pixels(), c_n = s.in_channels;
  const float scale = 1.0f / 255.0f;
  for (uint32_t i = 0; i < n; ++i) {
    const uint8_t* f = frames[i];
    if (c_n == 3) {  // RGB: one pass over the interleaved frame into the three planes
      float* r = x0 + (0 * static_cast<size_t>(n) + i) * pixels;
      float* g = x0 + (1 * static_cast<size_t>(n) + i) * pixels;
      float* b = x0 + (2 * static_cast<size_t>(n) + i) * pixels;
      uint32_t p = 0;
#if defined(__AVX512VBMI__)
      // 16 pixels per step: one byte permute splits 48 interleaved bytes into the R, G and B
      // lanes; then u8 -> i32 -> float (exact) times the scale, the same bits as the loop.
      const __m512i split = _mm512_set_epi8(
          0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 47, 44, 41, 38, 35, 32, 29, 26, 23, 20, 17, 14, 11, 8, 5,
          2, 46, 43, 40, 37, 34, 31, 28, 25, 22, 19, 16, 13, 10, 7, 4, 1, 45, 42, 39, 36, 33, 30, 27, 24, 21, 18, 15,
          12, 9, 6, 3, 0);
      const __m512 vs = _mm512_set1_ps(scale);
      for (; p + 16 <= pixels; p += 16) {
        const __m512i raw = _mm512_maskz_loadu_epi8(0xffffffffffffull, f + 3 * p);
        const __m512i planar = _mm512_permutexvar_epi8(split, raw);
        _mm512_storeu_ps(r + p, _mm512_mul_ps(_mm512_cvtepi32_ps(_mm512_cvtepu8_epi32(_mm512_castsi512_si128(planar))), vs));
        _mm512_storeu_ps(g + p, _mm512_mul_ps(_mm512_cvtepi32_ps(_mm512_cvtepu8_epi32(_mm512_extracti32x4_epi32(planar, 1))), vs));
        _mm512_storeu_ps(b + p, _mm512_mul_ps(_mm512_cvtepi32_ps(_mm512_cvtepu8_epi32(_mm512_extracti32x4_epi32(planar, 2))), vs));
      }
#endif
      for (; p < pixels; ++p) {
        r[p] = static_cast<float>(f[3 * p]) * scale;
        g[p] = static_cast<float>(f[3 * p + 1]) * scale;
        b[p] = static_cast<float>(f[3 * p + 2]) * scale;
      }
      continue;
    }
    for (uint32_t c = 0; c < c_n; ++c) {
      float* dst = x0 + (static_cast<size_t>(c) * n + i) * pixels;
      for (uint32_t p = 0; p < pixels; ++p) dst[p] = static_cast<float>(f[static_cast<size_t>(p) * c_n + c]) * scale;
    }
  }
}

void cnn_flatten(const CnnShape& s, uint32_t n, const float* act3, float* flat) {
  if (act3 == nullptr || flat == nullptr) return;
  // [C][N][HW] -> [N][C*HW] (PyTorch's flatten order of NCHW).
  const uint32_t c3 = s.conv3, hw = s.size_after(2) * s.size_after(2);
  for (uint32_t c = 0; c < c3; ++c)
    for (uint32_t i = 0; i < n; ++i)
      std::memcpy(flat + static_cast<size_t>(i) * s.flat() + static_cast<size_t>(c) * hw,
                  act3 + (static_cast<size_t>(c) * n + i) * hw, sizeof(float) * hw);
}

void cnn_unflatten(const CnnShape& s, uint32_t n, const float* dflat, float* dact3) {
  if (dflat == nullptr || dact3 == nullptr) return;
  const uint32_t c3 = s.conv3, hw = s.size_after(2) * s.size_after(2);
  for (uint32_t c = 0; c < c3; ++c)
    for (uint32_t i = 0; i < n; ++i)
      std::memcpy(dact3 + (static_cast<size_t>(c) * n + i) * hw,
                  dflat + static_cast<size_t>(i) * s.flat() + static_cast<size_t>(c) * hw, sizeof(float) * hw);
}

void cnn_hidden_forward(const CnnShape& s, uint32_t n, const float* extra, float* z) {
  if (z == nullptr || (s.extra != 0 && extra == nullptr)) return;
  const uint32_t ld = s.head_in();
  for (uint32_t i = 0; i < n; ++i) {
    float* row = z + static_cast<size_t>(i) * ld;
    relu_f32_forward(row, s.hidden);
    if (s.extra) std::memcpy(row + s.hidden, extra + static_cast<size_t>(i) * s.extra, sizeof(float) * s.extra);
  }
}

void cnn_hidden_backward(const CnnShape& s, uint32_t n, const float* z, float* dz) {
  if (z == nullptr || dz == nullptr) return;
  const uint32_t ld = s.head_in();
  for (uint32_t i = 0; i < n; ++i)
    relu_f32_backward(z + static_cast<size_t>(i) * ld, dz + static_cast<size_t>(i) * ld, s.hidden);
}

void cnn_forward(const CnnShape& s, const float* params, uint32_t n, const float* extra, CnnWorkspace& ws,
                 const CnnProducts& p) {
  if (!cnn_check_call(s, params, n, extra, ws, false, nullptr, p).is_ok()) return;
  const CnnBf16Weights* w = p.bf16;
  const float* in = ws.x0;
  for (int l = 0; l < 3; ++l) {
    const Conv2dDims d = conv_dims(s, l, n);
    const float* bias = cnn_tensor(s, params, 2 * l + 1);
    if (w && l > 0)  // conv1 stays float32 (CnnProducts)
      conv2d_bf16_forward(d, in, w->conv[l], bias, ws.block, p.scratch->words, ws.act[l], true);
    else
      conv2d_f32_forward(d, in, cnn_tensor(s, params, 2 * l), bias, ws.col[l], ws.block, ws.act[l], ws.gemm, true);
    in = ws.act[l];
  }
  cnn_flatten(s, n, ws.act[2], ws.flat);
  const uint32_t ld = s.head_in();
  const LinearDims fc1{n, s.flat(), s.hidden, 0, ld};
  if (w && !p.fc1_f32)
    linear_bf16_forward(fc1, ws.flat, w->fc1, cnn_tensor(s, params, 7), ws.z, p.scratch->words);
  else
    linear_f32_forward(fc1, ws.flat, cnn_tensor(s, params, 6), cnn_tensor(s, params, 7), ws.z, ws.gemm);
  cnn_hidden_forward(s, n, extra, ws.z);
  linear_f32_forward(LinearDims{n, ld, s.actions, 0, 0}, ws.z, cnn_tensor(s, params, 8), cnn_tensor(s, params, 9),
                     ws.q, ws.gemm);
}

void cnn_backward(const CnnShape& s, const float* params, uint32_t n, CnnWorkspace& ws, float* grads,
                  bool accumulate, double* grad_sq, bool fc1_weight_grad, const CnnProducts& p) {
  if (!cnn_check_call(s, params, n, nullptr, ws, true, grads, p).is_ok()) return;
  const CnnBf16Weights* w = p.bf16;
  const uint32_t ld = s.head_in();
  // Squared norms per layer, added in a fixed order (the padding between tensors is zero).
  double sq[5] = {};
  double* const want = grad_sq ? sq : nullptr;
  linear_f32_backward(LinearDims{n, ld, s.actions, 0, 0}, ws.z, cnn_tensor(s, params, 8), ws.dq,
                      cnn_tensor(s, grads, 8), cnn_tensor(s, grads, 9), ws.dz, ws.gemm, accumulate,
                      want ? &sq[4] : nullptr);
  cnn_hidden_backward(s, n, ws.z, ws.dz);
  const LinearDims fc1{n, s.flat(), s.hidden, 0, ld};
  if (w)
    linear_bf16_backward(fc1, ws.flat, w->fc1_t, ws.dz, cnn_tensor(s, grads, 6), cnn_tensor(s, grads, 7), ws.dflat,
                         p.scratch->words, accumulate, want ? &sq[3] : nullptr);
  else if (fc1_weight_grad)
    linear_f32_backward(fc1, ws.flat, cnn_tensor(s, params, 6), ws.dz, cnn_tensor(s, grads, 6),
                        cnn_tensor(s, grads, 7), ws.dflat, ws.gemm, accumulate, want ? &sq[3] : nullptr);
  else
    linear_f32_backward_input(fc1, cnn_tensor(s, params, 6), ws.dz, cnn_tensor(s, grads, 7), ws.dflat, ws.gemm,
                              accumulate, want ? &sq[3] : nullptr);
  cnn_unflatten(s, n, ws.dflat, ws.dact[2]);
  for (int l = 2; l >= 0; --l) {
    const Conv2dDims d = conv_dims(s, l, n);
    relu_f32_backward(ws.act[l], ws.dact[l], d.out_floats());
    const float* in = l == 0 ? ws.x0 : ws.act[l - 1];
    float* const din = l > 0 ? ws.dact[l - 1] : nullptr;
    float* const dw = cnn_tensor(s, grads, 2 * l);
    float* const db = cnn_tensor(s, grads, 2 * l + 1);
    if (w)  // every conv's gradient in bf16, conv1's too (only its forward stays float32)
      conv2d_bf16_backward(d, in, w->conv_t[l], ws.dact[l], dw, db, ws.block, p.scratch->words, din, accumulate,
                           want ? &sq[l] : nullptr, p.scratch->dw);
    else
      conv2d_f32_backward(d, in, ws.col[l], cnn_tensor(s, params, 2 * l), ws.dact[l], dw, db, ws.block, din, ws.gemm,
                          accumulate, want ? &sq[l] : nullptr);
  }
  if (grad_sq) *grad_sq = sq[0] + sq[1] + sq[2] + sq[3] + sq[4];
}

}  // namespace nn
}  // namespace sf
