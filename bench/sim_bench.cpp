// Environment throughput (benchmark, not a test): full env steps (physics + IK + geometry +
// rendering) and the split into its parts, on states from a random-action episode.
// Argument task: 0 = primary, 1 = secondary.
//   build/host/bench/sim_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <memory>
#include <vector>

#include "slowfeat/sim/config_sampler.h"
#include "slowfeat/sim/env.h"
#include "slowfeat/sim/world.h"

namespace {

using namespace sf::sim;

std::vector<Config> bench_configs(Task task) {
  sf::Pcg32 rng(2024);
  return sample_configs(task, 16, rng);
}

// Full Env::step with random actions, resetting on episode end.
void BM_EnvStep(benchmark::State& state) {
  const Task task = state.range(0) == 0 ? Task::kPrimary : Task::kSecondary;
  const std::vector<Config> configs = bench_configs(task);
  Env env;
  sf::Pcg32 rng(1);
  size_t c = 0;
  env.reset(configs[0], 0);
  for (auto _ : state) {
    if (env.done()) {
      state.PauseTiming();
      ++c;
      env.reset(configs[c % configs.size()], c);
      state.ResumeTiming();
    }
    const StepResult r = env.step(static_cast<int>(rng.below(kNumActions)));
    benchmark::DoNotOptimize(r.obs.data());
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()));
}
BENCHMARK(BM_EnvStep)->Arg(0)->Arg(1)->ArgName("task");

// Physics alone: World::step (exact tip motion + Box2D distractors) with random actions.
void BM_Physics(benchmark::State& state) {
  const Task task = state.range(0) == 0 ? Task::kPrimary : Task::kSecondary;
  const std::vector<Config> configs = bench_configs(task);
  auto world = std::make_unique<World>(configs[0]);
  sf::Pcg32 rng(1);
  int n = 0;
  size_t episode = 0;
  for (auto _ : state) {
    world->step(static_cast<int>(rng.below(kNumActions)));
    if (++n == kMaxSteps) {  // keep the tip in typical places: restart like an episode
      state.PauseTiming();
      world = std::make_unique<World>(configs[++episode % configs.size()]);
      n = 0;
      state.ResumeTiming();
    }
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()));
}
BENCHMARK(BM_Physics)->Arg(0)->Arg(1)->ArgName("task");

// Tip states of a random episode, for the per-part benchmarks.
struct Trace {
  std::vector<Info> infos;
  std::vector<DynamicScene> scenes;
  ObstacleShape obstacle;
  Rasterizer rasterizer;
};

Trace make_trace(Task task) {
  Trace t;
  const std::vector<Config> configs = bench_configs(task);
  Env env;
  sf::Pcg32 rng(3);
  env.reset(configs[1], 0);
  t.obstacle = env.obstacle();
  t.rasterizer.set_static_scene(t.obstacle, configs[1].goal);
  while (!env.done()) {
    const StepResult r = env.step(static_cast<int>(rng.below(kNumActions)));
    t.infos.push_back(r.info);
    DynamicScene s;
    s.tip = r.info.tip;
    s.distractors = r.info.distractors;
    s.joints = r.info.joints;
    for (Rgb& c : s.distractor_colours) c = {static_cast<uint8_t>(rng.below(256)), 0, static_cast<uint8_t>(rng.below(256))};
    t.scenes.push_back(s);
  }
  return t;
}

// Geometry queries of one step: path_blocked (libccd) + clearance (b2Distance).
void BM_Geometry(benchmark::State& state) {
  const Trace t = make_trace(state.range(0) == 0 ? Task::kPrimary : Task::kSecondary);
  size_t i = 0;
  for (auto _ : state) {
    const Info& info = t.infos[i++ % t.infos.size()];
    benchmark::DoNotOptimize(capsule_intersects(info.tip, info.goal, kTipRadius, t.obstacle));
    benchmark::DoNotOptimize(disc_clearance(info.tip, kTipRadius, t.obstacle));
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()));
}
BENCHMARK(BM_Geometry)->Arg(0)->Arg(1)->ArgName("task");

// Inverse kinematics of one tip position.
void BM_InverseKinematics(benchmark::State& state) {
  const Trace t = make_trace(Task::kPrimary);
  size_t i = 0;
  JointAngles q;
  for (auto _ : state) {
    benchmark::DoNotOptimize(ur10_inverse_tool_down(t.infos[i++ % t.infos.size()].tip, &q));
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()));
}
BENCHMARK(BM_InverseKinematics);

// Rendering of one frame (background copy, distractors, arm from FK, tip).
void BM_Render(benchmark::State& state) {
  const Trace t = make_trace(state.range(0) == 0 ? Task::kPrimary : Task::kSecondary);
  Frame frame;
  size_t i = 0;
  for (auto _ : state) {
    t.rasterizer.render(t.scenes[i++ % t.scenes.size()], &frame);
    benchmark::DoNotOptimize(frame.data());
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()));
}
BENCHMARK(BM_Render)->Arg(0)->Arg(1)->ArgName("task");

}  // namespace

BENCHMARK_MAIN();
