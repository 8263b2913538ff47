// Heap policy on the host: firmware_core code paths make no allocation after init. Later
// modules (network, DQN, features) add their hot paths here.
#include <gtest/gtest.h>

#include <cstdlib>
#include <vector>

#include "alloc_counter.h"
#include "slowfeat/core/arena.h"
#include "slowfeat/core/blob.h"
#include "slowfeat/core/crc32.h"
#include "slowfeat/core/rng.h"

TEST(NoHeap, CounterSeesNewAndMalloc) {
  // Positive control: without it a broken counter would pass every other test here.
  sf::test::AllocationScope scope;
  // Stored through volatile pointers so that the compiler cannot elide the pairs.
  static void* volatile sink;
  auto* p = new std::vector<int>(10);
  sink = p;
  delete static_cast<std::vector<int>*>(sink);
  sink = std::malloc(32);
  std::free(sink);
  EXPECT_GE(scope.allocations(), 3u);
}

TEST(NoHeap, CoreMakesNoAllocation) {
  alignas(64) static uint8_t memory[1 << 14];
  sf::Arena arena(memory, sizeof(memory));
  sf::Span<uint8_t> blob_buffer = arena.allocate_array<uint8_t>(4096);
  sf::Span<float> weights = arena.allocate_array<float>(256);
  ASSERT_EQ(blob_buffer.size(), 4096u);

  sf::test::AllocationScope scope;
  sf::Pcg32 rng(1u);
  for (float& w : weights) w = rng.normal();
  sf::BlobWriter writer(blob_buffer, "model");
  ASSERT_TRUE(writer.add("w", sf::TensorView<const float>(weights.data(), sf::Shape(16, 16))).is_ok());
  const sf::Result<size_t> n = writer.finish();
  ASSERT_TRUE(n.is_ok());
  const auto reader = sf::BlobReader::open(sf::Span<const uint8_t>(blob_buffer.data(), n.value()), "model");
  ASSERT_TRUE(reader.is_ok());
  sf::Span<float> back = arena.allocate_array<float>(256);
  ASSERT_TRUE(reader.value().read("w", sf::TensorView<float>(back.data(), sf::Shape(16, 16))).is_ok());
  volatile uint32_t crc = sf::crc32(back.data(), back.size_bytes());
  (void)crc;
  EXPECT_EQ(scope.allocations(), 0u);
}
