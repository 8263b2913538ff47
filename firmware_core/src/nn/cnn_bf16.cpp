// The Q-network with bf16 products (slowfeat/nn/cnn_bf16.h). The arena set-up is plain
// code for every target; the network itself calls the bf16 layers (SF_NN_BF16 builds only)
// and the float32 steps between them.
#include "slowfeat/nn/cnn_bf16.h"

#include <cstring>

#include "slowfeat/nn/layers.h"

namespace sf {
namespace nn {

namespace {

uint32_t* take_words(Arena& arena, size_t words) { return arena.allocate_array<uint32_t>(words).data(); }

}  // namespace

Status CnnBf16Weights::init(const CnnShape& s, bool with_backward, Arena& arena) {
  backward = with_backward;
  bool ok = (fc1 = take_words(arena, fc1_words(s))) != nullptr;
  for (int l = 0; l < 3; ++l) ok = (conv[l] = take_words(arena, conv_words(s, l))) != nullptr && ok;
  fc1_t = nullptr;
  for (int l = 0; l < 3; ++l) conv_t[l] = nullptr;
  if (with_backward) {
    ok = (fc1_t = take_words(arena, fc1_t_words(s))) != nullptr && ok;
    for (int l = 0; l < 3; ++l) ok = (conv_t[l] = take_words(arena, conv_t_words(s, l))) != nullptr && ok;
  }
  return ok ? Status::ok() : Status(StatusCode::kOutOfMemory, "bf16 weights: arena too small");
}

Status CnnBf16Scratch::init(const CnnShape& s, uint32_t batch, bool learning, Arena& arena) {
  capacity = words_needed(s, batch, learning);
  words = take_words(arena, capacity);
  dw = learning ? arena.allocate_array<float>(dw_floats(s)).data() : nullptr;
  if (words == nullptr || (learning && dw == nullptr))
    return Status(StatusCode::kOutOfMemory, "bf16 scratch: arena too small");
  return Status::ok();
}

#if SF_NN_BF16

void cnn_bf16_convert(const CnnShape& s, const float* params, CnnBf16Weights& w) {
  for (int l = 0; l < 3; ++l) {
    const float* t = cnn_tensor(s, params, 2 * l);
    const uint32_t k = s.conv_in(l) * 9u, o = s.conv_out(l);
    bf16_pack_rows(t, k, o, k, w.conv[l], bf16_words(k));
    if (w.backward) bf16_pack_row_pairs(t, k, o, k, w.conv_t[l], k);
  }
  const float* fc1 = cnn_tensor(s, params, 6);
  bf16_pack_rows(fc1, s.flat(), s.hidden, s.flat(), w.fc1, bf16_words(s.flat()));
  if (w.backward) bf16_pack_row_pairs(fc1, s.flat(), s.hidden, s.flat(), w.fc1_t, s.flat());
}

void cnn_bf16_copy(const CnnShape& s, const CnnBf16Weights& from, CnnBf16Weights& to) {
  for (int l = 0; l < 3; ++l) {
    std::memcpy(to.conv[l], from.conv[l], CnnBf16Weights::conv_words(s, l) * 4);
    if (to.backward && from.backward) std::memcpy(to.conv_t[l], from.conv_t[l], CnnBf16Weights::conv_t_words(s, l) * 4);
  }
  std::memcpy(to.fc1, from.fc1, CnnBf16Weights::fc1_words(s) * 4);
  if (to.backward && from.backward) std::memcpy(to.fc1_t, from.fc1_t, CnnBf16Weights::fc1_t_words(s) * 4);
}

void cnn_forward_bf16(const CnnShape& s, const float* params, const CnnBf16Weights& w, uint32_t n, const float* extra,
                      CnnWorkspace& ws, CnnBf16Scratch& scratch, bool fc1_f32) {
  // conv1 always in float32: its inputs k/255 are not bf16 numbers (8 significant bits), and
  // rounding them and the weights moves pre-activations near 0 across the ReLU, which
  // changes which units pass gradient in every layer below it. Measured on the golden
  // batches (Bf16Golden): with conv1 in bf16 the worst per-tensor gradient cosine is 0.995;
  // the conv1 product is 9% of the forward's MACs.
  const float* in = ws.x0;
  for (int l = 0; l < 3; ++l) {
    const Conv2dDims d = conv_dims(s, l, n);
    if (l == 0) {
      conv2d_f32_forward(d, in, cnn_tensor(s, params, 0), cnn_tensor(s, params, 1), ws.col[0], ws.block, ws.act[0],
                         ws.gemm, true);
    } else {
      conv2d_bf16_forward(d, in, w.conv[l], cnn_tensor(s, params, 2 * l + 1), ws.block, scratch.words, ws.act[l], true);
    }
    in = ws.act[l];
  }
  cnn_flatten(s, n, ws.act[2], ws.flat);
  const uint32_t ld = s.head_in();
  if (fc1_f32) {
    linear_f32_forward(LinearDims{n, s.flat(), s.hidden, 0, ld}, ws.flat, cnn_tensor(s, params, 6),
                       cnn_tensor(s, params, 7), ws.z, ws.gemm);
  } else {
    linear_bf16_forward(LinearDims{n, s.flat(), s.hidden, 0, ld}, ws.flat, w.fc1, cnn_tensor(s, params, 7), ws.z,
                        scratch.words);
  }
  cnn_hidden_forward(s, n, extra, ws.z);
  linear_f32_forward(LinearDims{n, ld, s.actions, 0, 0}, ws.z, cnn_tensor(s, params, 8), cnn_tensor(s, params, 9),
                     ws.q, ws.gemm);
}

void cnn_backward_bf16(const CnnShape& s, const float* params, const CnnBf16Weights& w, uint32_t n, CnnWorkspace& ws,
                       CnnBf16Scratch& scratch, float* grads, bool accumulate, double* grad_sq) {
  const uint32_t ld = s.head_in();
  double sq[5] = {};
  double* const want = grad_sq ? sq : nullptr;
  linear_f32_backward(LinearDims{n, ld, s.actions, 0, 0}, ws.z, cnn_tensor(s, params, 8), ws.dq,
                      cnn_tensor(s, grads, 8), cnn_tensor(s, grads, 9), ws.dz, ws.gemm, accumulate,
                      want ? &sq[4] : nullptr);
  cnn_hidden_backward(s, n, ws.z, ws.dz);
  linear_bf16_backward(LinearDims{n, s.flat(), s.hidden, 0, ld}, ws.flat, w.fc1_t, ws.dz, cnn_tensor(s, grads, 6),
                       cnn_tensor(s, grads, 7), ws.dflat, scratch.words, accumulate, want ? &sq[3] : nullptr);
  cnn_unflatten(s, n, ws.dflat, ws.dact[2]);
  for (int l = 2; l >= 0; --l) {
    const Conv2dDims d = conv_dims(s, l, n);
    relu_f32_backward(ws.act[l], ws.dact[l], d.out_floats());
    conv2d_bf16_backward(d, l == 0 ? ws.x0 : ws.act[l - 1], w.conv_t[l], ws.dact[l], cnn_tensor(s, grads, 2 * l),
                         cnn_tensor(s, grads, 2 * l + 1), ws.block, scratch.words, l > 0 ? ws.dact[l - 1] : nullptr,
                         accumulate, want ? &sq[l] : nullptr, scratch.dw);
  }
  if (grad_sq) *grad_sq = sq[0] + sq[1] + sq[2] + sq[3] + sq[4];
}

#endif  // SF_NN_BF16

}  // namespace nn
}  // namespace sf
