// CRC-32 (core/crc32.h): the standard check values, and the table-driven code (slicing by 8 on
// hosts) against a bit-at-a-time reference on every length, alignment and split of an update.
#include "slowfeat/core/crc32.h"

#include <gtest/gtest.h>

#include <cstring>
#include <vector>

#include "slowfeat/core/rng.h"

namespace {

// The definition, one bit at a time: no table shared with the code under test.
uint32_t crc32_bitwise(const uint8_t* p, size_t n) {
  uint32_t c = 0xFFFFFFFFu;
  for (size_t i = 0; i < n; ++i) {
    c ^= p[i];
    for (int k = 0; k < 8; ++k) c = (c >> 1u) ^ (0xEDB88320u & (0u - (c & 1u)));
  }
  return c ^ 0xFFFFFFFFu;
}

TEST(Crc32, StandardCheckValues) {
  EXPECT_EQ(sf::crc32("123456789", 9), 0xCBF43926u);  // the catalogue's check value (zlib, PNG)
  const char* fox = "The quick brown fox jumps over the lazy dog";
  EXPECT_EQ(sf::crc32(fox, std::strlen(fox)), 0x414FA339u);
  EXPECT_EQ(sf::crc32("", 0), 0u);
  EXPECT_EQ(sf::crc32_update(0x12345678u, nullptr, 100), 0x12345678u);  // null adds nothing
}

TEST(Crc32, EveryLengthAlignmentAndSplitMatchesTheBitwiseDefinition) {
  sf::Pcg32 rng(2026u);
  std::vector<uint8_t> buf(4096 + 8);
  for (uint8_t& b : buf) b = static_cast<uint8_t>(rng.next_u32());
  for (size_t offset = 0; offset < 8; ++offset)
    for (size_t n = 0; n <= 70; ++n) {
      const uint8_t* p = buf.data() + offset;
      const uint32_t want = crc32_bitwise(p, n);
      ASSERT_EQ(sf::crc32(p, n), want) << "offset " << offset << " length " << n;
      const size_t cut = n ? rng.next_u32() % (n + 1) : 0;
      ASSERT_EQ(sf::crc32_update(sf::crc32(p, cut), p + cut, n - cut), want) << "split at " << cut << " of " << n;
    }
  EXPECT_EQ(sf::crc32(buf.data() + 3, 4096), crc32_bitwise(buf.data() + 3, 4096));
}

}  // namespace
