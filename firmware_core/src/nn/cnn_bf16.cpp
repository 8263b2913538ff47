// The bf16 copy of a Q-network's weights and the bf16 scratch of a workspace
// (slowfeat/nn/cnn_bf16.h); the network's one layer sequence is in cnn.cpp.
#include "slowfeat/nn/cnn_bf16.h"

#include <cstring>

#include "cnn_checks.h"

namespace sf {
namespace nn {

namespace {

uint32_t* take_words(Arena& arena, size_t words) { return arena.allocate_array<uint32_t>(words).data(); }

}  // namespace

Status CnnBf16Weights::init(const CnnShape& s, bool with_backward, Arena& arena) {
  *this = CnnBf16Weights{};  // usable only once every copy is in place (as CnnWorkspace::init)
  SF_RETURN_IF_ERROR(check_cnn_shape(s));
  backward = with_backward;
  bool ok = (fc1 = take_words(arena, fc1_words(s))) != nullptr;
  for (int l = 0; l < 3; ++l) ok = (conv[l] = take_words(arena, conv_words(s, l))) != nullptr && ok;
  fc1_t = nullptr;
  for (int l = 0; l < 3; ++l) conv_t[l] = nullptr;
  if (with_backward) {
    ok = (fc1_t = take_words(arena, fc1_t_words(s))) != nullptr && ok;
    for (int l = 0; l < 3; ++l) ok = (conv_t[l] = take_words(arena, conv_t_words(s, l))) != nullptr && ok;
  }
  if (!ok) {
    *this = CnnBf16Weights{};
    return Status(StatusCode::kOutOfMemory, "bf16 weights: arena too small");
  }
  shape = s;
  return Status::ok();
}

Status CnnBf16Scratch::init(const CnnShape& s, uint32_t batch, bool learning, Arena& arena) {
  *this = CnnBf16Scratch{};
  SF_RETURN_IF_ERROR(detail::check_cnn_batch(s, batch));  // what CnnWorkspace::init refuses
  const size_t need = words_needed(s, batch, learning);
  uint32_t* const w = take_words(arena, need);
  float* const d = learning ? arena.allocate_array<float>(dw_floats(s)).data() : nullptr;
  if (w == nullptr || (learning && d == nullptr)) return Status(StatusCode::kOutOfMemory, "bf16 scratch: arena too small");
  words = w;
  dw = d;
  capacity = need;
  return Status::ok();
}

#if SF_NN_BF16

void cnn_bf16_convert(const CnnShape& s, const float* params, CnnBf16Weights& w) {
  if (params == nullptr || !w.ready_for(s, w.backward)) return;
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
  if (!from.ready_for(s, false) || !to.ready_for(s, false)) return;
  for (int l = 0; l < 3; ++l) {
    std::memcpy(to.conv[l], from.conv[l], CnnBf16Weights::conv_words(s, l) * 4);
    if (to.backward && from.backward) std::memcpy(to.conv_t[l], from.conv_t[l], CnnBf16Weights::conv_t_words(s, l) * 4);
  }
  std::memcpy(to.fc1, from.fc1, CnnBf16Weights::fc1_words(s) * 4);
  if (to.backward && from.backward) std::memcpy(to.fc1_t, from.fc1_t, CnnBf16Weights::fc1_t_words(s) * 4);
}

#else  // no bf16 on this build: precision_supported(kBf16) is false, so nothing calls these.

void cnn_bf16_convert(const CnnShape&, const float*, CnnBf16Weights&) {}
void cnn_bf16_copy(const CnnShape&, const CnnBf16Weights&, CnnBf16Weights&) {}

#endif  // SF_NN_BF16

}  // namespace nn
}  // namespace sf
