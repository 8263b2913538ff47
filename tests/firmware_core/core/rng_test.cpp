#include "slowfeat/core/rng.h"

#include <gtest/gtest.h>

#include <set>

TEST(Pcg32, SameSeedSameSequenceOtherStreamOtherSequence) {
  sf::Pcg32 a(5u, 1u), b(5u, 1u), c(5u, 2u), d(6u, 1u);
  int differ_c = 0, differ_d = 0;
  for (int i = 0; i < 100; ++i) {
    const uint32_t x = a.next_u32();
    EXPECT_EQ(x, b.next_u32());
    differ_c += x != c.next_u32();
    differ_d += x != d.next_u32();
  }
  EXPECT_GT(differ_c, 95);
  EXPECT_GT(differ_d, 95);
}

TEST(Pcg32, BelowCoversTheRangeAndNothingElse) {
  sf::Pcg32 rng(3u);
  std::set<uint32_t> seen;
  for (int i = 0; i < 10000; ++i) {
    const uint32_t v = rng.below(9);
    ASSERT_LT(v, 9u);
    seen.insert(v);
  }
  EXPECT_EQ(seen.size(), 9u);
  EXPECT_EQ(rng.below(0), 0u);
  EXPECT_EQ(rng.below(1), 0u);
}

TEST(Pcg32, UniformRangesAreHalfOpen) {
  sf::Pcg32 rng(8u);
  for (int i = 0; i < 10000; ++i) {
    const float f = rng.uniform(-1.0f, 2.0f);
    ASSERT_GE(f, -1.0f);
    ASSERT_LT(f, 2.0f);
    const double d = rng.uniform_double(0.25, 0.5);
    ASSERT_GE(d, 0.25);
    ASSERT_LT(d, 0.5);
  }
}
