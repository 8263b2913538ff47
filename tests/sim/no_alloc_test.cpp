// Env::step allocates nothing once an episode is running (the hot loop of training).
#include <gtest/gtest.h>

#include "alloc_counter.h"
#include "slowfeat/sim/config_sampler.h"
#include "slowfeat/sim/env.h"

namespace {

TEST(SimNoAlloc, EnvStepDoesNotAllocate) {
  using namespace sf::sim;
  sf::Pcg32 rng(31);
  const std::vector<Config> configs = sample_configs(Task::kSecondary, 4, rng);
  Env env;
  sf::Pcg32 actions(2);
  for (const Config& c : configs) {
    env.reset(c, 1);
    // Warm-up: Box2D's block allocator grows its pools on the first contacts.
    for (int k = 0; k < 20 && !env.done(); ++k) env.step(static_cast<int>(actions.below(kNumActions)));
    sf::test::AllocationScope scope;
    while (!env.done()) env.step(static_cast<int>(actions.below(kNumActions)));
    EXPECT_EQ(scope.allocations(), 0u);
  }
  // Positive control: a reset builds a new Box2D world, which the counter must see.
  sf::test::AllocationScope reset_scope;
  env.reset(configs[0], 2);
  EXPECT_GT(reset_scope.allocations(), 0u);
}

}  // namespace
