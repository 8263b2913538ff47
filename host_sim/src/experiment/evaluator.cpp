#include "slowfeat/experiment/evaluator.h"

#include <algorithm>
#include <memory>

#include "slowfeat/experiment/seeds.h"
#include "slowfeat/sim/geometry.h"

namespace sf {
namespace experiment {
namespace {

struct Running {
  std::unique_ptr<sim::Env> env;
  Pcg32 explore;  // epsilon decisions (the protocol's)
  Pcg32 own;      // the policy's draws (the random policy's actions)
  EpisodeOutcome out;
  std::vector<sim::Vec2> tips;  // tip after every step (index = step), for the stuck test
  bool done = false;
};

bool is_stuck(const std::vector<sim::Vec2>& tips) {
  if (tips.size() <= static_cast<size_t>(kStuckWindow)) return false;
  const sim::Vec2 anchor = tips[tips.size() - 1 - kStuckWindow];
  for (size_t t = tips.size() - kStuckWindow; t < tips.size(); ++t)
    if (sim::distance(tips[t], anchor) > kStuckRadius) return false;
  return true;
}

}  // namespace

std::vector<EpisodeOutcome> run_result(BatchPolicy& policy, const std::vector<sim::Config>& configs,
                                       uint64_t result_seed, float epsilon) {
  std::vector<EpisodeOutcome> outcomes(configs.size());
  const size_t batch = std::max<size_t>(1, std::min<size_t>(policy.max_batch(), configs.size()));
  std::vector<Running> run(batch);
  std::vector<const uint8_t*> frames(batch);
  std::vector<const sim::Info*> infos(batch);
  std::vector<Pcg32> rngs(batch);  // gathered `own` generators of the live environments
  std::vector<uint32_t> actions(batch), live(batch);
  for (size_t first = 0; first < configs.size(); first += batch) {
    const size_t n = std::min(batch, configs.size() - first);
    for (size_t j = 0; j < n; ++j) {
      const uint64_t i = first + j;
      Running& r = run[j];
      if (!r.env) r.env = std::make_unique<sim::Env>();
      const sim::ResetResult start = r.env->reset(configs[i], derive_seed(result_seed, Purpose::kEvalEpisode, 3 * i));
      r.explore = derive_generator(result_seed, Purpose::kEvalEpisode, 3 * i + 1);
      r.own = derive_generator(result_seed, Purpose::kEvalEpisode, 3 * i + 2);
      r.out = EpisodeOutcome();
      r.out.blocked = start.info.path_blocked;
      r.out.d_start = start.info.d_tip_goal;
      r.tips.assign(1, start.info.tip);
      r.done = false;
    }
    for (;;) {
      // Gather the environments still running and let the policy act on all of them at once.
      uint32_t m = 0;
      for (size_t j = 0; j < n; ++j) {
        if (run[j].done) continue;
        live[m] = static_cast<uint32_t>(j);
        frames[m] = run[j].env->frame().data();
        infos[m] = &run[j].env->info();
        rngs[m] = run[j].own;
        ++m;
      }
      if (m == 0) break;
      // The policy's own draws come from a generator separate from the exploration one, so
      // the epsilon decisions are the same for every policy evaluated with this seed.
      policy.act(m, frames.data(), infos.data(), rngs.data(), actions.data());
      for (uint32_t k = 0; k < m; ++k) {
        Running& r = run[live[k]];
        r.own = rngs[k];
        uint32_t a = actions[k];
        // One uniform draw per decision whatever the outcome (aligned streams).
        if (r.explore.uniform() < epsilon) a = r.explore.below(sim::kNumActions);
        const sim::StepResult s = r.env->step(static_cast<int>(a));
        r.out.ret += s.reward;
        r.tips.push_back(s.info.tip);
        if (s.terminated || s.truncated) {
          r.done = true;
          r.out.reached = s.terminated;
          r.out.steps = static_cast<uint32_t>(s.info.step);
          r.out.d_end = s.info.d_tip_goal;
          const double covered = r.out.d_start > 0 ? 100.0 * (r.out.d_start - r.out.d_end) / r.out.d_start : 0.0;
          r.out.path_pct = r.out.reached ? 100.0 : std::clamp(covered, 0.0, 100.0);
          r.out.stuck = s.truncated && is_stuck(r.tips);
          outcomes[first + live[k]] = r.out;
        }
      }
    }
  }
  return outcomes;
}

ResultSummary summarize(const std::vector<EpisodeOutcome>& outcomes, uint64_t result_seed) {
  ResultSummary s;
  s.seed = result_seed;
  for (const EpisodeOutcome& o : outcomes) {
    for (int g : {0, o.blocked ? 1 : 2}) {
      ++s.count[g];
      s.path_pct[g] += o.path_pct;
      s.success_pct[g] += o.reached ? 100.0 : 0.0;
      s.length[g] += o.steps;
      s.stuck_pct[g] += o.stuck ? 100.0 : 0.0;
      s.ret[g] += o.ret;
    }
  }
  for (int g = 0; g < 3; ++g) {
    if (!s.count[g]) continue;
    const double c = s.count[g];
    s.path_pct[g] /= c, s.success_pct[g] /= c, s.length[g] /= c, s.stuck_pct[g] /= c, s.ret[g] /= c;
  }
  return s;
}

}  // namespace experiment
}  // namespace sf
