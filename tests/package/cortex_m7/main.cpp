// Firmware built against the installed package only: the compact Q-network on synthetic
// camera frames (a disc crossing the image), one frame at a time from static memory, and an
// IncSFA update per frame with the hidden activations. The heap trap is linked, so any
// allocation ends the run with status 99. Prints "ok" and exits 0 when every number is finite.
#include <cmath>
#include <cstdint>

#include "semihosting.h"
#include "slowfeat/core/arena.h"
#include "slowfeat/core/rng.h"
#include "slowfeat/features/incsfa.h"
#include "slowfeat/nn/cnn.h"

namespace {

constexpr sf::nn::CnnShape kShape = sf::nn::kCompactCnn;
constexpr uint32_t kFrames = 16;

float g_params[kShape.param_floats()];
alignas(64) uint8_t g_net_arena[sf::nn::CnnWorkspace::arena_bytes(kShape, 1, false)];
alignas(64) uint8_t g_incsfa_arena[16 * 1024];
uint8_t g_frame[kShape.frame_bytes()];

// No printf: newlib's stdio would allocate its buffer. Decimal digits of v into text.
char* put_uint(char* text, uint32_t v) {
  char digits[12];
  int d = 0;
  do {
    digits[d++] = static_cast<char>('0' + v % 10);
    v /= 10;
  } while (v > 0);
  while (d > 0) *text++ = digits[--d];
  *text = '\0';
  return text;
}

// label, then v with six decimals.
void write_number(const char* label, double v) {
  char text[48];
  char* t = text;
  if (v < 0) *t++ = '-', v = -v;
  const uint32_t whole = static_cast<uint32_t>(v);
  t = put_uint(t, whole);
  *t++ = '.';
  const uint32_t frac = static_cast<uint32_t>((v - whole) * 1e6 + 0.5);
  for (uint32_t div = 100000; div > 0; div /= 10) *t++ = static_cast<char>('0' + frac / div % 10);
  *t = '\0';
  sf::board::semihost_write(label);
  sf::board::semihost_write(text);
}

void draw_frame(uint32_t f) {
  const float cx = 8.0f + 3.0f * static_cast<float>(f), cy = 32.0f;
  for (uint32_t r = 0; r < kShape.in_size; ++r) {
    for (uint32_t c = 0; c < kShape.in_size; ++c) {
      const float dx = static_cast<float>(c) - cx, dy = static_cast<float>(r) - cy;
      const bool inside = dx * dx + dy * dy < 36.0f;
      uint8_t* px = g_frame + (r * kShape.in_size + c) * 3;
      px[0] = inside ? 255 : 200;
      px[1] = inside ? 200 : 180;
      px[2] = inside ? 0 : 140;
    }
  }
}

}  // namespace

int main() {
  sf::Pcg32 weight_rng(1234);
  sf::nn::cnn_init_params(kShape, g_params, weight_rng);
  sf::Arena net_arena(g_net_arena, sizeof(g_net_arena));
  sf::nn::CnnWorkspace ws;
  if (!ws.init(kShape, 1, false, net_arena).is_ok()) return 2;

  sf::features::IncSfaParams p;
  p.input_dim = kShape.hidden;
  p.output_dim = 4;
  if (sf::features::IncSfa::arena_bytes(p) > sizeof(g_incsfa_arena)) return 3;
  sf::Arena inc_arena(g_incsfa_arena, sizeof(g_incsfa_arena));
  sf::Pcg32 inc_rng(1);
  sf::features::IncSfa inc;
  if (!inc.init(p, inc_arena, inc_rng).is_ok()) return 4;

  bool finite = true;
  for (uint32_t f = 0; f < kFrames; ++f) {
    draw_frame(f);
    const uint8_t* frame = g_frame;
    sf::nn::cnn_load_frames(kShape, &frame, 1, ws.x0);
    sf::nn::cnn_forward(kShape, g_params, 1, nullptr, ws);
    if (!inc.update(ws.z).is_ok()) return 5;
    for (uint32_t a = 0; a < kShape.actions; ++a) finite = finite && std::isfinite(ws.q[a]);
  }
  char samples[12];
  put_uint(samples, static_cast<uint32_t>(inc.samples()));
  write_number("consumer: forward q[0] = ", ws.q[0]);
  sf::board::semihost_write(", incsfa: ");
  sf::board::semihost_write(samples);
  write_number(" samples, delta[0] = ", inc.deltas()[0]);
  const bool ok = finite && inc.samples() == kFrames && std::isfinite(inc.deltas()[0]);
  sf::board::semihost_write(ok ? ": ok\n" : ": FAILED\n");
  return ok ? 0 : 1;
}
