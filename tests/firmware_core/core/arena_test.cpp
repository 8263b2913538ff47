#include "slowfeat/core/arena.h"

#include <gtest/gtest.h>

TEST(Arena, ExactFitSucceedsOneMoreByteFails) {
  alignas(64) static uint8_t memory[256];
  sf::Arena arena(memory, sizeof(memory));
  EXPECT_NE(arena.allocate(200, 64), nullptr);
  EXPECT_NE(arena.allocate(56, 1), nullptr);
  EXPECT_EQ(arena.remaining(), 0u);
  EXPECT_FALSE(arena.failed());
  EXPECT_EQ(arena.allocate(1, 1), nullptr);
  EXPECT_TRUE(arena.failed());
  EXPECT_EQ(arena.high_water(), 256u);
}

TEST(Arena, HighWaterSurvivesRewindAndReset) {
  alignas(64) static uint8_t memory[1024];
  sf::Arena arena(memory, sizeof(memory));
  ASSERT_NE(arena.allocate(100, 4), nullptr);
  const size_t m = arena.mark();
  ASSERT_NE(arena.allocate(300, 4), nullptr);
  arena.rewind(m);
  ASSERT_NE(arena.allocate(50, 4), nullptr);
  EXPECT_EQ(arena.high_water(), 400u);
  arena.reset();
  EXPECT_EQ(arena.used(), 0u);
  EXPECT_EQ(arena.high_water(), 400u);
}

TEST(Arena, NullMemoryHasNoCapacity) {
  sf::Arena arena(nullptr, 1000);
  EXPECT_EQ(arena.capacity(), 0u);
  EXPECT_EQ(arena.allocate(1), nullptr);
}
