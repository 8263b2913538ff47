// The controller image for hardware in the loop (`slowfeat hil`, docs/controller.md): the
// exported int8 source network in flash (policy_model.h, as `slowfeat export` writes it) is the
// frozen backbone, and the on-device learner (rl::SlowFeatureAgent: IncSFA online from the first
// step, a float head learning from a transition ring) lives in this image's RAM. The twin runs
// on the host; each step the host sends the frame and the reward, the board answers the action
// and learns. Messages: slowfeat/rl/hil_wire.h, over two host files opened through semihosting
// (named pipes that `slowfeat hil` creates):
//
//   qemu ... -semihosting-config enable=on,target=native,arg=hil,arg=TO_BOARD,arg=FROM_BOARD[,arg=--icount]
//
// With --icount every step is marked for tools/qemu_icount (regions "backbone" and "learn"),
// so the host can log instructions per step. Exit status 0 after a 'Q', 1 for an error the
// board reported ('E'), 2 for a bad command line or a broken stream.
//
// Memory (static, checked by the budget test): the inference arena (planned at compile time),
// the learner arena (SF_LEARNER_ARENA_BYTES; the host's settings must fit it), one frame, one
// message buffer and the stack.
#include <cstring>
#include <initializer_list>

#include "icount.h"
#include "policy_model.h"
#include "semihosting.h"
#include "stack_guard.h"
#include "slowfeat/core/arena.h"
#include "slowfeat/core/rng.h"
#include "slowfeat/quant/policy_runner.h"
#include "slowfeat/rl/hil_wire.h"
#include "slowfeat/rl/slow_feature_learner.h"

#ifndef SF_LEARNER_ARENA_BYTES
#error "SF_LEARNER_ARENA_BYTES: the on-device learner's arena"
#endif

namespace {

using sf::board::semihost_write;
using sf::quant::KernelPath;

constexpr KernelPath kPath = KernelPath::kArmDsp;
static_assert(!sf_model::kTransfer && sf_model::kNetShape.extra == 0, "the backbone is a plain source network");
constexpr sf::quant::ArenaPlan kPlan =
    sf::quant::plan_policy(sf_model::kNetShape, false, sf_model::kNetShape, kPath);
static_assert(kPlan.ok, "no arena plan for the exported model");
constexpr size_t kFrameBytes = sf_model::kNetShape.frame_bytes();

alignas(16) uint8_t g_inference_arena[kPlan.total_bytes];
alignas(16) uint8_t g_learner_arena[SF_LEARNER_ARENA_BYTES];
alignas(16) uint8_t g_frame[kFrameBytes];
uint8_t g_message[sf::rl::kHilConfigBytes];
sf::rl::SlowFeatureAgent g_agent;  // trivially destructible members only: no atexit

int g_in = -1, g_out = -1;

// Reads exactly n bytes (a pipe may deliver them in pieces); false at the end of the stream.
bool read_all(void* buffer, unsigned n) {
  uint8_t* p = static_cast<uint8_t*>(buffer);
  while (n) {
    const int missing = sf::board::semihost_read(g_in, p, n);
    if (missing < 0 || static_cast<unsigned>(missing) > n) return false;
    const unsigned got = n - static_cast<unsigned>(missing);
    if (got == 0) return false;  // end of file: the host went away
    p += got;
    n -= got;
  }
  return true;
}

bool write_all(const void* buffer, unsigned n) {
  const uint8_t* p = static_cast<const uint8_t*>(buffer);
  while (n) {
    const int missing = sf::board::semihost_write_file(g_out, p, n);
    if (missing < 0 || static_cast<unsigned>(missing) > n) return false;
    const unsigned sent = n - static_cast<unsigned>(missing);
    if (sent == 0) return false;
    p += sent;
    n -= sent;
  }
  return true;
}

int fail(const char* what, const char* why) {
  uint8_t head[5];
  unsigned len = 0;
  char text[160];
  for (const char* s : {what, ": ", why})
    for (; *s && len + 1 < sizeof(text); ++s) text[len++] = *s;
  head[0] = sf::rl::kHilError;
  sf::rl::put_u32(head + 1, len);
  if (g_out >= 0) (void)(write_all(head, 5) && write_all(text, len));
  text[len] = '\0';
  semihost_write("hil: ");
  semihost_write(text);
  semihost_write("\n");
  return 1;
}

void mark(void*, const char* region) { sf_icount_mark(region); }

bool send_action(uint32_t action, bool trained) {
  const uint8_t m[3] = {sf::rl::kHilAction, static_cast<uint8_t>(action), static_cast<uint8_t>(trained ? 1 : 0)};
  return write_all(m, 3);
}

// 'P': the greedy policy's arrays (mean, matrix, values, head) and the counters.
bool send_policy() {
  const sf::rl::SlowFeatureLearner& l = g_agent.learner();
  const sf::rl::SlowFeatureLearnerConfig& c = l.config();
  const uint32_t d = c.state_dim, k = c.head.features;
  const uint32_t np = static_cast<uint32_t>(sf::rl::FeatureDqn::param_floats(c.head));
  const uint32_t bytes = 4 * d + 4 * k * d + 8 * k + 4 * np + 8 + 8 + 4;
  uint8_t head[5];
  head[0] = sf::rl::kHilPolicy;
  sf::rl::put_u32(head + 1, bytes);
  uint8_t tail[20];
  const uint64_t env = l.env_steps(), grad = l.head().grad_steps();
  sf::rl::put_u32(tail, static_cast<uint32_t>(env));
  sf::rl::put_u32(tail + 4, static_cast<uint32_t>(env >> 32));
  sf::rl::put_u32(tail + 8, static_cast<uint32_t>(grad));
  sf::rl::put_u32(tail + 12, static_cast<uint32_t>(grad >> 32));
  sf::rl::put_u32(tail + 16, l.incsfa().whitening_rank());
  return write_all(head, 5) && write_all(l.snapshot().mean.data(), 4 * d) &&
         write_all(l.snapshot().matrix.data(), 4 * k * d) && write_all(l.snapshot().values.data(), 8 * k) &&
         write_all(l.head().online(), 4 * np) && write_all(tail, 20);
}

}  // namespace

int main() {
  char cmdline[512] = {};
  char* argv[8] = {};
  const int argc = sf::board::semihost_args(cmdline, sizeof(cmdline), argv, 8);
  const char* in_path = nullptr;
  const char* out_path = nullptr;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--icount") == 0) sf::board::icount_enable(true);
    else if (!in_path) in_path = argv[i];
    else if (!out_path) out_path = argv[i];
  }
  if (!in_path || !out_path) {
    semihost_write("usage: hil TO_BOARD FROM_BOARD [--icount]\n");
    return 2;
  }
  // The host opens the pipe to the board first, then the one back: the same order here.
  g_in = sf::board::semihost_open(in_path, "rb");
  if (g_in < 0) return fail("cannot open", in_path), 2;
  g_out = sf::board::semihost_open(out_path, "wb");
  if (g_out < 0) return fail("cannot open", out_path), 2;

  // The configuration and the generators, then the learner.
  if (!read_all(g_message, 1) || g_message[0] != sf::rl::kHilConfig ||
      !read_all(g_message + 1, sf::rl::kHilConfigBytes - 1))
    return fail("stream", "expected a config message first");
  sf::rl::SlowFeatureLearnerConfig c;
  sf::Pcg32State gens[3];
  sf::Status st = sf::rl::decode_hil_config(g_message, sizeof(g_message), &c, gens);
  if (!st.is_ok()) return fail("config", st.message());
  if (sf::rl::SlowFeatureLearner::arena_bytes(c) > sizeof(g_learner_arena))
    return fail("config", "the learner does not fit this image's learner arena (SF_LEARNER_ARENA_BYTES)");
  sf::Pcg32 init_rng, rng, act_rng;
  init_rng.set_state(gens[0]);
  rng.set_state(gens[1]);
  act_rng.set_state(gens[2]);
  sf::Arena arena(g_learner_arena, sizeof(g_learner_arena));
  st = g_agent.init(sf_model::kPolicy, sf::Span<uint8_t>(g_inference_arena, sizeof(g_inference_arena)), kPath, c, arena,
                    init_rng, rng, act_rng);
  if (!st.is_ok()) return fail("learner", st.message());
  uint8_t ready[17];
  ready[0] = sf::rl::kHilReady;
  sf::rl::put_u32(ready + 1, sf_model::kBlobId);
  sf::rl::put_u32(ready + 5, g_agent.learner().config().state_dim);
  sf::rl::put_u32(ready + 9, static_cast<uint32_t>(arena.high_water()));
  sf::rl::put_u32(ready + 13, static_cast<uint32_t>(sizeof(g_learner_arena)));
  if (!write_all(ready, sizeof(ready))) return 2;
  if (sf::board::icount_enabled()) g_agent.set_step_hook(mark, nullptr);
  sf_icount_mark("setup");

  for (;;) {
    uint8_t tag = 0;
    if (!read_all(&tag, 1)) return fail("stream", "ended without a quit message"), 2;
    sf_icount_mark("io");
    uint32_t action = 0;
    bool trained = false;
    if (tag == sf::rl::kHilBegin) {
      if (!read_all(g_frame, kFrameBytes)) return 2;
      sf_icount_mark("io");
      st = g_agent.begin_episode(g_frame, &action);
    } else if (tag == sf::rl::kHilStep) {
      uint8_t h[sf::rl::kHilStepHeaderBytes - 1];
      if (!read_all(h, sizeof(h)) || !read_all(g_frame, kFrameBytes)) return 2;
      sf_icount_mark("io");
      float reward;
      const uint32_t bits = sf::rl::get_u32(h);
      std::memcpy(&reward, &bits, 4);
      st = g_agent.step(reward, g_frame, h[4] != 0, h[5] != 0, &action, &trained);
    } else if (tag == sf::rl::kHilQuit) {
      if (!send_policy()) return 2;
      (void)sf::board::semihost_close(g_out);
      (void)sf::board::semihost_close(g_in);
      sf_icount_mark("io");
      semihost_write("hil: done\n");
      semihost_write("budget: stack_high_water_bytes ");
      char n[12];
      int len = 0;
      char tmp[12];
      for (uint32_t v = static_cast<uint32_t>(sf::board::stack_high_water_bytes()); len == 0 || v; v /= 10) tmp[len++] = static_cast<char>('0' + v % 10);
      for (int i = 0; i < len; ++i) n[i] = tmp[len - 1 - i];
      n[len] = '\0';
      semihost_write(n);
      semihost_write("\n");
      return 0;
    } else {
      return fail("stream", "unknown message tag");
    }
    if (!st.is_ok()) return fail("learner", st.message());
    if (!send_action(action, trained)) return 2;
  }
}
