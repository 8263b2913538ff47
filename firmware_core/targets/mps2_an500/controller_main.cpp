// The controller program for the emulated Cortex-M7: the quantised policy exported by
// `slowfeat export` (const arrays in flash, policy_model.h) runs on a stream of camera frames
// read from the host over semihosting, prints each frame's Q-values and greedy action, and
// keeps learning while it runs: IncSFA on the frozen backbone's hidden activations and a small
// DQN head on the k slowest features, trained from a transition ring in RAM
// (rl/slow_feature_learner.h). The stream is a directory as `slowfeat quant record` (or
// `slowfeat rollout`) writes it: frames.npy, episode.npy, action.npy, reward.npy, terminated.npy;
// action[i], reward[i], terminated[i] describe the step that led to frame i.
//
//   qemu ... -semihosting-config enable=on,target=native,arg=controller,arg=STREAM_DIR,arg=OUT.bin
//            [,arg=--icount] [,arg=--quiet]
//
// OUT.bin receives, per frame, the int8 policy's exact head accumulators (int32 x actions), the
// backbone's hidden layer (int8) and the transfer features (int8), in the format of
// `slowfeat quant forward --raw`, so the host can check the board bit for bit.
// Exit status 0 when the stream was processed; 2 for a bad command line or stream.
//
// Memory (stated here, checked by static_assert and by the budget test): the inference arena
// (quant/arena_plan.h, sized at compile time), the learner arena (SF_LEARNER_ARENA_BYTES, its
// high-water mark printed), one frame buffer and the stack. Everything is static.
#include <cstring>

#include "icount.h"
#include "policy_model.h"
#include "semihosting.h"
#include "stack_guard.h"
#include "npy_stream.h"
#include "slowfeat/core/arena.h"
#include "slowfeat/core/rng.h"
#include "slowfeat/quant/policy_runner.h"
#include "slowfeat/rl/slow_feature_learner.h"

#ifndef SF_ARENA_BUDGET_BYTES
#error "SF_ARENA_BUDGET_BYTES: the inference arena budget of this configuration"
#endif
#ifndef SF_LEARNER_ARENA_BYTES
#error "SF_LEARNER_ARENA_BYTES: the on-device learner's arena"
#endif
#ifndef SF_LEARNER_K
#define SF_LEARNER_K 16
#endif
#ifndef SF_LEARNER_REPLAY
#define SF_LEARNER_REPLAY 1000
#endif
// Batch 8: the compact learning step then fits its 1 ms target at 600 MHz (batch 32 does not,
// models/README.md), and the head still learns the corridor task at batch 8 on every seed tried
// (tests/quant/learner_test.cpp).
#ifndef SF_LEARNER_BATCH
#define SF_LEARNER_BATCH 8
#endif

namespace {

using sf::board::semihost_write;
using sf::quant::KernelPath;

constexpr KernelPath kPath = KernelPath::kArmDsp;
constexpr sf::quant::ArenaPlan kPlan =
    sf::quant::plan_policy(sf_model::kNetShape, sf_model::kTransfer, sf_model::kSourceShape, kPath);
static_assert(kPlan.ok, "no arena plan for the exported model");
static_assert(kPlan.total_bytes <= SF_ARENA_BUDGET_BYTES, "the inference arena exceeds this configuration's budget");

constexpr uint32_t kActions = sf_model::kNetShape.actions;
constexpr uint32_t kStateDim = sf_model::kTransfer ? sf_model::kSourceShape.hidden : sf_model::kNetShape.hidden;
constexpr uint32_t kFeatures = sf_model::kNetShape.extra;  // transfer features (0 without)
constexpr size_t kFrameBytes = sf_model::kNetShape.frame_bytes();
constexpr size_t kRecordBytes = kActions * sizeof(int32_t) + kStateDim + kFeatures;

alignas(16) uint8_t g_inference_arena[kPlan.total_bytes];
alignas(16) uint8_t g_learner_arena[SF_LEARNER_ARENA_BYTES];
alignas(16) uint8_t g_frame[kFrameBytes];
uint8_t g_record[kRecordBytes];

bool g_quiet = false;

void put(const char* s) {
  if (!g_quiet) semihost_write(s);
}

// Decimal text of v into a small buffer (no stdio on the controller).
const char* fmt_int(int64_t v) {
  static char b[24];
  char tmp[24];
  int n = 0;
  const bool neg = v < 0;
  uint64_t u = neg ? static_cast<uint64_t>(-v) : static_cast<uint64_t>(v);
  do {
    tmp[n++] = static_cast<char>('0' + u % 10);
    u /= 10;
  } while (u);
  int i = 0;
  if (neg) b[i++] = '-';
  while (n) b[i++] = tmp[--n];
  b[i] = '\0';
  return b;
}

// v with 4 decimals.
const char* fmt_fixed(float v) {
  static char b[32];
  const bool neg = v < 0.0f;
  double a = neg ? -static_cast<double>(v) : static_cast<double>(v);
  if (!(a < 1e9)) return neg ? "-big" : "big";
  const uint64_t scaled = static_cast<uint64_t>(a * 10000.0 + 0.5);
  const char* whole = fmt_int(static_cast<int64_t>(scaled / 10000));
  int i = 0;
  if (neg) b[i++] = '-';
  while (*whole) b[i++] = *whole++;
  b[i++] = '.';
  uint32_t frac = static_cast<uint32_t>(scaled % 10000);
  for (int d = 3; d >= 0; --d) {
    b[i + d] = static_cast<char>('0' + frac % 10);
    frac /= 10;
  }
  b[i + 4] = '\0';
  return b;
}

void say(const char* a, int64_t v, const char* end = "\n") {
  semihost_write(a);
  semihost_write(fmt_int(v));
  semihost_write(end);
}

void mark_step(void*, const char* step) { sf_icount_mark(step); }

struct Stream {
  sf::board::NpyStream frames, episode, action, reward, terminated;
  char path[256];

  bool open_one(sf::board::NpyStream& s, const char* dir, const char* name) {
    size_t n = 0;
    for (const char* p = dir; *p && n + 1 < sizeof(path); ++p) path[n++] = *p;
    if (n + 1 < sizeof(path)) path[n++] = '/';
    for (const char* p = name; *p && n + 1 < sizeof(path); ++p) path[n++] = *p;
    path[n] = '\0';
    if (s.open(path)) return true;
    semihost_write("controller: ");
    semihost_write(path);
    semihost_write(": ");
    semihost_write(s.error());
    semihost_write("\n");
    return false;
  }
  bool open(const char* dir) {
    if (!open_one(frames, dir, "frames.npy") || !open_one(episode, dir, "episode.npy") ||
        !open_one(action, dir, "action.npy") || !open_one(reward, dir, "reward.npy") ||
        !open_one(terminated, dir, "terminated.npy"))
      return false;
    const uint32_t n = frames.rows();
    if (frames.row_bytes() != kFrameBytes || frames.type() != sf::board::NpyType::kU8) {
      semihost_write("controller: frames.npy is not N x 64 x 64 x 3 uint8 for this network\n");
      return false;
    }
    if (episode.rows() != n || action.rows() != n || reward.rows() != n || terminated.rows() != n) {
      semihost_write("controller: the stream's arrays disagree in length\n");
      return false;
    }
    return true;
  }
};

}  // namespace

int main() {
  char cmdline[512] = {};
  char* argv[8] = {};
  const int argc = sf::board::semihost_args(cmdline, sizeof(cmdline), argv, 8);
  const char* stream_dir = nullptr;
  const char* out_path = nullptr;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--icount") == 0) sf::board::icount_enable(true);
    else if (std::strcmp(argv[i], "--quiet") == 0) g_quiet = true;
    else if (!stream_dir) stream_dir = argv[i];
    else if (!out_path) out_path = argv[i];
  }
  if (!stream_dir || !out_path) {
    semihost_write("usage: controller STREAM_DIR OUT.bin [--icount] [--quiet]\n");
    return 2;
  }
  semihost_write("controller: int8 policy ");
  semihost_write(sf_model::kTransfer ? "(transfer) " : "");
  say("on mps2-an500, weights in flash: ", static_cast<int64_t>(sf_model::kWeightBytes), " bytes");
  say(", MACs per frame: ", static_cast<int64_t>(sf_model::kMacs));

  // The policy.
  sf::quant::PolicyRunner runner;
  sf::Status st = runner.init(sf_model::kPolicy, sf::Span<uint8_t>(g_inference_arena, sizeof(g_inference_arena)), kPath);
  if (!st.is_ok()) {
    semihost_write("controller: policy: ");
    semihost_write(st.message());
    semihost_write("\n");
    return 1;
  }
  // The learner on the backbone's hidden layer.
  sf::rl::SlowFeatureLearnerConfig lc;
  lc.state_dim = kStateDim;
  lc.state_quant = runner.backbone_hidden_quant();
  lc.incsfa.input_dim = kStateDim;
  lc.incsfa.output_dim = SF_LEARNER_K;
  lc.incsfa.whitening_dim = 2 * SF_LEARNER_K;
  lc.head.features = SF_LEARNER_K;
  lc.head.hidden = 32;
  lc.head.actions = kActions;
  lc.head.batch = SF_LEARNER_BATCH;
  lc.replay_capacity = SF_LEARNER_REPLAY;
  sf::Arena learner_arena(g_learner_arena, sizeof(g_learner_arena));
  sf::Pcg32 init_rng(11), rng(12), act_rng(13);
  sf::rl::SlowFeatureLearner learner;
  st = learner.init(lc, learner_arena, init_rng, rng, act_rng);
  if (!st.is_ok()) {
    semihost_write("controller: learner: ");
    semihost_write(st.message());
    semihost_write("\n");
    return 1;
  }
  say("memory: inference arena ", static_cast<int64_t>(kPlan.total_bytes), " bytes (planned at compile time)\n");
  say("memory: learner arena ", static_cast<int64_t>(learner_arena.high_water()), " bytes used of ");
  say("", static_cast<int64_t>(sizeof(g_learner_arena)), " reserved\n");
  say("learner: IncSFA D=", kStateDim, "");
  say(" K=", 2 * SF_LEARNER_K, "");
  say(" k=", SF_LEARNER_K, "");
  say(", head k->32->actions, batch ", SF_LEARNER_BATCH, "");
  say(", ring of ", SF_LEARNER_REPLAY, " transitions\n");

  Stream stream;  // a local: no static destructor (and no atexit) in the image
  if (!stream.open(stream_dir)) return 2;
  const int out = sf::board::semihost_open(out_path, "wb");
  if (out < 0) {
    semihost_write("controller: cannot write ");
    semihost_write(out_path);
    semihost_write("\n");
    return 2;
  }
  if (sf::board::icount_enabled()) runner.set_step_hook(mark_step, nullptr);
  sf_icount_mark("setup");
  const uint32_t n = stream.frames.rows();
  double prev_episode = -1.0;
  uint32_t agree_with_head = 0, grad_steps = 0;
  for (uint32_t i = 0; i < n; ++i) {
    double episode = 0, action = 0, reward = 0, terminated = 0;
    if (!stream.frames.read_row(g_frame) || !stream.episode.read_scalar(&episode) ||
        !stream.action.read_scalar(&action) || !stream.reward.read_scalar(&reward) ||
        !stream.terminated.read_scalar(&terminated)) {
      say("controller: the stream ended early at frame ", i);
      return 2;
    }
    sf_icount_mark("io");
    st = runner.run(g_frame);
    if (!st.is_ok()) {
      semihost_write("controller: inference: ");
      semihost_write(st.message());
      semihost_write("\n");
      return 1;
    }
    sf_icount_mark("inference_tail");
    // Learning: a new episode starts a trajectory, else the step from the previous frame.
    const int8_t* state = runner.backbone_hidden();
    bool trained = false;
    if (episode != prev_episode) {
      st = learner.begin_episode(state);
    } else {
      const uint32_t a = action >= 0 && action < kActions ? static_cast<uint32_t>(action) : 0;
      st = learner.observe(a, static_cast<float>(reward), state, terminated != 0.0, false, &trained);
    }
    if (!st.is_ok()) {
      semihost_write("controller: learning: ");
      semihost_write(st.message());
      semihost_write("\n");
      return 1;
    }
    sf_icount_mark(trained ? "learn_step_grad" : "learn_step");
    grad_steps += trained ? 1 : 0;
    prev_episode = episode;
    // Report: the int8 policy's greedy action and Q-values, the on-device head's action.
    float q[kActions];
    runner.q_values(q);
    const uint32_t greedy = runner.greedy_action();
    float hq[kActions];
    const uint32_t head_greedy = learner.greedy(state, hq);
    agree_with_head += learner.has_snapshot() && head_greedy == greedy ? 1 : 0;
    if (!g_quiet) {
      put("frame ");
      put(fmt_int(i));
      put(" a=");
      put(fmt_int(greedy));
      put(" q=");
      for (uint32_t a = 0; a < kActions; ++a) {
        put(fmt_fixed(q[a]));
        put(a + 1 < kActions ? "," : "");
      }
      put(" head a=");
      put(fmt_int(head_greedy));
      put(learner.has_snapshot() ? "" : " (learning not started)");
      put("\n");
    }
    std::memcpy(g_record, runner.q_acc(), kActions * sizeof(int32_t));
    std::memcpy(g_record + kActions * sizeof(int32_t), state, kStateDim);
    if (kFeatures) std::memcpy(g_record + kActions * sizeof(int32_t) + kStateDim, runner.features(), kFeatures);
    if (sf::board::semihost_write_file(out, g_record, kRecordBytes) != 0) {
      semihost_write("controller: short write to the output file\n");
      return 2;
    }
  }
  (void)sf::board::semihost_close(out);
  sf_icount_mark("io");
  say("controller: ", n, " frames\n");
  say("controller: head gradient steps ", grad_steps);
  say("controller: head last loss x1e4 ", static_cast<int64_t>(learner.head().last_loss() * 1e4f));
  say("controller: head agrees with the int8 policy on ", agree_with_head, " frames\n");
  say("budget: inference_arena_bytes ", static_cast<int64_t>(kPlan.total_bytes));
  say("budget: learner_arena_high_water_bytes ", static_cast<int64_t>(learner_arena.high_water()));
  say("budget: stack_high_water_bytes ", static_cast<int64_t>(sf::board::stack_high_water_bytes()));
  return 0;
}
