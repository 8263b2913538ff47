// Built against the installed package only: frames from the twin, a forward pass of the
// compact Q-network on them and IncSFA updates with its hidden activations. Prints "ok" and
// exits 0 when every number is finite and IncSFA took every sample.
#include <cmath>
#include <cstdio>
#include <vector>

#include "slowfeat/core/arena.h"
#include "slowfeat/core/rng.h"
#include "slowfeat/features/incsfa.h"
#include "slowfeat/nn/cnn.h"
#include "slowfeat/sim/config_sampler.h"
#include "slowfeat/sim/env.h"

namespace {

int fail(const char* what, const sf::Status& s) {
  std::fprintf(stderr, "consumer: %s: %s\n", what, s.message());
  return 1;
}

}  // namespace

int main() {
  using namespace sf;
  constexpr uint32_t kFrames = 24;
  const nn::CnnShape s = nn::kCompactCnn;

  Pcg32 config_rng(7), policy(3);
  const sim::Config config = sim::sample_configs(sim::Task::kPrimary, 1, config_rng)[0];
  sim::Env env;
  env.reset(config, 0);
  std::vector<uint8_t> frames(kFrames * sim::kFrameBytes);
  std::vector<const uint8_t*> frame_ptrs(kFrames);
  for (uint32_t i = 0; i < kFrames; ++i) {
    std::copy(env.frame().begin(), env.frame().end(), frames.begin() + i * sim::kFrameBytes);
    frame_ptrs[i] = frames.data() + i * sim::kFrameBytes;
    if (!env.done()) env.step(static_cast<int>(policy.below(sim::kNumActions)));
  }

  std::vector<float> params(s.param_floats(), 0.0f);
  Pcg32 weight_rng(1234);
  nn::cnn_init_params(s, params.data(), weight_rng);
  std::vector<uint8_t> net_memory(nn::CnnWorkspace::arena_bytes(s, kFrames, false));
  Arena net_arena(net_memory.data(), net_memory.size());
  nn::CnnWorkspace ws;
  if (const Status st = ws.init(s, kFrames, false, net_arena); !st.is_ok()) return fail("workspace", st);
  nn::cnn_load_frames(s, frame_ptrs.data(), kFrames, ws.x0);
  nn::cnn_forward(s, params.data(), kFrames, nullptr, ws);

  features::IncSfaParams p;
  p.input_dim = s.hidden;
  p.output_dim = 4;
  std::vector<uint8_t> inc_memory(features::IncSfa::arena_bytes(p));
  Arena inc_arena(inc_memory.data(), inc_memory.size());
  Pcg32 inc_rng(1);
  features::IncSfa inc;
  if (const Status st = inc.init(p, inc_arena, inc_rng); !st.is_ok()) return fail("incsfa init", st);
  for (uint32_t i = 0; i < kFrames; ++i) {
    if (const Status st = inc.update(ws.z + static_cast<size_t>(i) * s.head_in()); !st.is_ok())
      return fail("incsfa update", st);
  }

  bool finite = std::isfinite(inc.deltas()[0]);
  for (size_t i = 0; i < static_cast<size_t>(kFrames) * s.actions; ++i) finite = finite && std::isfinite(ws.q[i]);
  const bool ok = finite && inc.samples() == kFrames;
  std::printf("consumer: %u frames from the twin, forward q[0] = %.6f, incsfa: %llu samples, delta[0] = %.6g: %s\n",
              kFrames, ws.q[0], static_cast<unsigned long long>(inc.samples()), inc.deltas()[0], ok ? "ok" : "FAILED");
  return ok ? 0 : 1;
}
