// Heap policy of the feature hot paths: per-sample moments update, IncSFA update and
// features, float and Q15 projection apply make no allocation after init.
#include <gtest/gtest.h>

#include <vector>

#include "alloc_counter.h"
#include "slowfeat/core/rng.h"
#include "slowfeat/features/incsfa.h"
#include "slowfeat/features/moments.h"
#include "slowfeat/features/projection.h"

namespace sf {
namespace features {
namespace {

TEST(FeaturesNoHeap, HotPathsMakeNoAllocation) {
  const uint32_t d = 64, k = 16;
  IncSfaParams p;
  p.input_dim = d;
  p.output_dim = k;
  static uint8_t memory[1 << 20];
  Arena arena(memory, sizeof(memory));
  Span<double> mstore = arena.allocate_array<double>(MomentsAccumulator::storage_doubles(d));
  ASSERT_FALSE(mstore.empty());
  MomentsAccumulator m;
  ASSERT_TRUE(m.init(mstore, d).is_ok());
  IncSfa inc;
  Pcg32 rng(3u);
  ASSERT_TRUE(inc.init(p, arena, rng).is_ok());
  Result<Projection> proj = Projection::allocate(arena, d, k);
  ASSERT_TRUE(proj.is_ok());
  Span<float> x = arena.allocate_array<float>(d);
  Span<float> y = arena.allocate_array<float>(k);
  for (float& v : x) v = rng.normal();
  ASSERT_TRUE(inc.update(x.data()).is_ok());  // first update outside the scope: nothing lazy either way
  ASSERT_TRUE(inc.export_projection(proj.value()).is_ok());
  QuantizedProjection q;
  ASSERT_TRUE(q.init(proj.value(), arena).is_ok());

  sf::test::AllocationScope scope;
  for (int t = 0; t < 200; ++t) {
    for (float& v : x) v = 0.9f * v + 0.1f * rng.normal();
    ASSERT_TRUE(m.add(x.data()).is_ok());
    ASSERT_TRUE(inc.update(x.data()).is_ok());
    if (t == 100) {
      m.end_trajectory();
      inc.end_trajectory();
    }
    inc.features(x.data(), y.data());
    proj.value().apply(x.data(), y.data());
    q.apply(x.data(), y.data());
  }
  ASSERT_TRUE(inc.export_projection(proj.value()).is_ok());
  EXPECT_EQ(scope.allocations(), 0u);
}

}  // namespace
}  // namespace features
}  // namespace sf
