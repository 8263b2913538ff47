// Instruction-count benchmark of the int8 forward on the emulated Cortex-M7: a policy of the
// paper's (or, with SF_BENCH_COMPACT, the compact) shape with random int8 weights in PSRAM
// (the kernels' cost does not depend on the values), `runs` inferences on a random frame with
// a mark after every layer. tools/qemu_icount/icount.py turns the marks into a per-layer table:
//
//   tools/qemu_icount/icount.py build/cortex-m7/.../quant_bench.elf
//
// The command line (semihosting) may name the kernel path: "portable" (default: arm-dsp).
#include <cstring>

#include "icount.h"
#include "semihosting.h"
#include "slowfeat/core/arena.h"
#include "slowfeat/core/rng.h"
#include "slowfeat/quant/policy_runner.h"

namespace {

using sf::quant::KernelPath;
using sf::quant::QuantLayer;

#ifdef SF_BENCH_COMPACT
constexpr sf::nn::CnnShape kShape = sf::nn::kCompactCnn;
#else
constexpr sf::nn::CnnShape kShape = sf::nn::kPaperCnn;
#endif
constexpr int kRuns = 3;
constexpr size_t kArenaBytes = sf::quant::inference_arena_bytes(kShape, KernelPath::kArmDsp);

alignas(16) uint8_t g_weights[2400 * 1024] __attribute__((section(".psram")));
alignas(16) uint8_t g_arena[kArenaBytes];
uint8_t g_frame[kShape.frame_bytes()];

// Random int8 weights, zero biases and multipliers that keep activations mid-range.
bool make_layer(QuantLayer& l, sf::Arena& a, sf::Pcg32& rng, uint32_t out, uint32_t k, bool head) {
  int8_t* w = a.allocate_array<int8_t>(static_cast<size_t>(out) * sf::quant::pad4(k), 16).data();
  int32_t* b = a.allocate_array<int32_t>(out).data();
  int32_t* m = a.allocate_array<int32_t>(out).data();
  int32_t* s = a.allocate_array<int32_t>(out).data();
  float* ws = a.allocate_array<float>(out).data();
  if (!w || !b || !m || !s || !ws) return false;
  for (size_t i = 0; i < static_cast<size_t>(out) * sf::quant::pad4(k); ++i) w[i] = static_cast<int8_t>(rng.next_u32());
  int shift = -8;
  for (uint32_t kk = k; kk > 1; kk >>= 2) --shift;  // ~ 1 / (sqrt(k) * 16)
  for (uint32_t o = 0; o < out; ++o) b[o] = 0, m[o] = 1 << 30, s[o] = shift, ws[o] = 1.0f / 128;
  l.weights = w, l.bias = b, l.multiplier = m, l.shift = s, l.weight_scale = ws;
  l.input = sf::quant::ActQuant{1.0f / 64, -128};
  l.output = head ? sf::quant::ActQuant{} : sf::quant::ActQuant{1.0f / 64, -128};
  l.params = sf::quant::S8Params{-128, head ? 0 : -128, -128, 127};
  return true;
}

bool make_policy(sf::quant::QuantPolicy& p, sf::Arena& a, sf::Pcg32& rng) {
  sf::quant::QuantCnn& n = p.net;
  n.shape = kShape;
  for (int l = 0; l < 3; ++l) {
    QuantLayer& c = n.conv[l];
    c.op = sf::quant::LayerOp::kConv2d;
    c.conv = sf::quant::ConvS8Dims{kShape.size_before(l), kShape.size_before(l), kShape.conv_in(l), kShape.conv_out(l), 3, 2, 1};
    if (!make_layer(c, a, rng, c.conv.out_c, c.conv.k(), false)) return false;
  }
  n.conv[0].input = sf::quant::kFrameQuant;
  n.fc1.op = sf::quant::LayerOp::kFullyConnected;
  n.fc1.fc = sf::quant::FcS8Dims{kShape.flat(), kShape.hidden};
  if (!make_layer(n.fc1, a, rng, kShape.hidden, kShape.flat(), false)) return false;
  n.has_head = true;
  n.head.op = sf::quant::LayerOp::kFullyConnected;
  n.head.fc = sf::quant::FcS8Dims{kShape.head_in(), kShape.actions};
  if (!make_layer(n.head, a, rng, kShape.actions, kShape.head_in(), true)) return false;
  float* qs = a.allocate_array<float>(kShape.actions).data();
  if (!qs) return false;
  for (uint32_t i = 0; i < kShape.actions; ++i) qs[i] = 1e-3f;
  n.q_scale = qs;
  return true;
}

void mark_layer(void*, const char* step) { sf_icount_mark(step); }

}  // namespace

int main() {
  using sf::board::semihost_write;
  char cmdline[128] = {};
  const bool have_args = sf::board::semihost_command_line(cmdline, sizeof(cmdline));
  const KernelPath path = have_args && std::strstr(cmdline, "portable") ? KernelPath::kPortable : KernelPath::kArmDsp;
  sf::board::icount_enable(have_args && std::strstr(cmdline, "--icount") != nullptr);
  sf::Arena weights(g_weights, sizeof(g_weights));
  sf::Pcg32 rng(42);
  sf::quant::QuantPolicy policy;
  if (!make_policy(policy, weights, rng)) {
    semihost_write("quant_bench: weight arena too small\n");
    return 1;
  }
  for (uint8_t& v : g_frame) v = static_cast<uint8_t>(rng.next_u32());
  sf::quant::PolicyRunner runner;
  const sf::Status st = runner.init(policy, sf::Span<uint8_t>(g_arena, sizeof(g_arena)), path);
  if (!st.is_ok()) {
    semihost_write("quant_bench: ");
    semihost_write(st.message());
    semihost_write("\n");
    return 1;
  }
  semihost_write("quant_bench: kernel path ");
  semihost_write(sf::quant::kernel_path_name(path));
  semihost_write("\n");
  sf_icount_mark("setup");
  for (int r = 0; r < kRuns; ++r) {
    runner.set_step_hook(mark_layer, nullptr);
    sf_icount_mark("idle");  // an empty region: the cost of marking itself
    (void)runner.run(g_frame);
    runner.set_step_hook(nullptr, nullptr);
    sf_icount_mark("frame_load_and_tail");
    (void)runner.run(g_frame);
    sf_icount_mark("inference");
  }
  semihost_write("quant_bench: done\n");
  return 0;
}
