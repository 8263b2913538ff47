// Rejection sampler for configurations; see config_sampler.h.
#include "slowfeat/sim/config_sampler.h"

#include <cmath>
#include <stdexcept>

#include "slowfeat/sim/geometry.h"

namespace sf {
namespace sim {
namespace {

constexpr double kTwoPi = 6.28318530717958647692;
constexpr int kMaxAttempts = 100000;

Vec2 uniform_on_table(Pcg32& rng, double margin) {
  return {rng.uniform_double(-kTableHalfX + margin, kTableHalfX - margin),
          rng.uniform_double(-kTableHalfY + margin, kTableHalfY - margin)};
}

bool same_layout(const Config& a, const Config& b) {
  return a.tip_start == b.tip_start || a.goal == b.goal ||
         (a.obstacle_position == b.obstacle_position && a.obstacle_angle == b.obstacle_angle);
}

}  // namespace

bool start_path_blocked(const Config& c) {
  return capsule_intersects(c.tip_start, c.goal, kTipRadius,
                            make_obstacle(c.task, c.obstacle_position, c.obstacle_angle));
}

Config sample_config(Task task, bool blocked, Pcg32& rng) {
  for (int attempt = 0; attempt < kMaxAttempts; ++attempt) {
    Config c;
    c.task = task;
    c.tip_start = uniform_on_table(rng, kTipRadius);
    c.goal = uniform_on_table(rng, kGoalRadius);
    if (distance(c.tip_start, c.goal) < ConfigLimits::kMinStartGoalDistance) continue;
    c.obstacle_angle = rng.uniform_double(0.0, kTwoPi);
    if (blocked) {
      // Put the centroid near the segment (between 25 % and 75 % of the way, up to 6 cm
      // off to either side); the exact test below decides.
      const double t = rng.uniform_double(0.25, 0.75);
      const Vec2 d = c.goal - c.tip_start;
      const Vec2 normal = (1.0 / norm(d)) * Vec2{-d.y, d.x};
      c.obstacle_position = c.tip_start + t * d + rng.uniform_double(-0.06, 0.06) * normal;
    } else {
      c.obstacle_position = uniform_on_table(rng, 0.15);
    }
    for (int i = 0; i < kNumDistractors; ++i) {
      // Distractors are Box2D discs: 1.5 cm more than their radius keeps them clear of the
      // walls' 1 cm polygon skin at the start (else the solver would push them out).
      c.distractor_position[static_cast<size_t>(i)] = uniform_on_table(rng, kDistractorRadius + 0.015);
      const double heading = rng.uniform_double(0.0, kTwoPi);
      c.distractor_velocity[static_cast<size_t>(i)] = {kDistractorStep * std::cos(heading),
                                                       kDistractorStep * std::sin(heading)};
    }
    c.distractor_colour_seed = (static_cast<uint64_t>(rng.next_u32()) << 32) | rng.next_u32();
    if (start_path_blocked(c) != blocked) continue;
    try {
      validate_config(c);
    } catch (const std::invalid_argument&) {
      continue;
    }
    return c;
  }
  throw std::runtime_error("sample_config: no valid configuration after 100000 attempts");
}

std::vector<Config> sample_configs(Task task, size_t n, Pcg32& rng) {
  std::vector<Config> out;
  out.reserve(n);
  for (size_t i = 0; i < n; ++i) out.push_back(sample_config(task, i % 2 == 0, rng));
  return out;
}

ConfigSets sample_config_sets(Task task, uint64_t seed, size_t n_train, size_t n_validation,
                              size_t n_test) {
  ConfigSets sets;
  Pcg32 train_rng(seed, 1), validation_rng(seed, 2), test_rng(seed, 3);
  sets.train = sample_configs(task, n_train, train_rng);
  auto fill_disjoint = [&](std::vector<Config>* set, size_t n, Pcg32& rng) {
    for (size_t i = 0; i < n; ++i) {
      for (;;) {
        Config c = sample_config(task, i % 2 == 0, rng);
        bool repeats = false;
        for (const std::vector<Config>* other : {&sets.train, &sets.validation, &sets.test}) {
          for (const Config& o : *other) repeats = repeats || same_layout(c, o);
        }
        if (!repeats) {
          set->push_back(c);
          break;
        }
      }
    }
  };
  fill_disjoint(&sets.validation, n_validation, validation_rng);
  fill_disjoint(&sets.test, n_test, test_rng);
  return sets;
}

}  // namespace sim
}  // namespace sf
