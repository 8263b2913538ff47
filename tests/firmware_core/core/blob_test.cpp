// Host-only blob tests beyond the self-test suite: every truncation and every single-bit flip
// of a real blob must be rejected (never accepted, never a crash under ASan).
#include "slowfeat/core/blob.h"

#include <gtest/gtest.h>

#include <cstring>
#include <string>
#include <vector>

#include "slowfeat/core/crc32.h"
#include "slowfeat/core/rng.h"

namespace {

std::vector<uint8_t> make_blob() {
  std::vector<uint8_t> buf(4096);
  float w[12];
  for (int i = 0; i < 12; ++i) w[i] = 0.5f * static_cast<float>(i) - 2.0f;
  const uint8_t frame[5] = {1, 2, 3, 4, 5};
  sf::BlobWriter writer(sf::Span<uint8_t>(buf.data(), buf.size()), "model");
  EXPECT_TRUE(writer.add("conv.weight", sf::TensorView<const float>(w, sf::Shape(3, 1, 2, 2))).is_ok());
  EXPECT_TRUE(writer.add("frame", sf::Span<const uint8_t>(frame)).is_ok());
  const sf::Result<size_t> n = writer.finish();
  EXPECT_TRUE(n.is_ok());
  buf.resize(n.value());
  return buf;
}

TEST(Blob, RoundTripKeepsNamesShapesAndBytes) {
  const std::vector<uint8_t> blob = make_blob();
  const auto reader = sf::BlobReader::open(sf::Span<const uint8_t>(blob.data(), blob.size()), "model");
  ASSERT_TRUE(reader.is_ok()) << reader.status().message();
  const auto t = reader.value().find("conv.weight");
  ASSERT_TRUE(t.is_ok());
  EXPECT_EQ(t.value().shape, sf::Shape(3, 1, 2, 2));
  EXPECT_EQ(t.value().dtype, sf::DType::kF32);
  EXPECT_EQ(static_cast<size_t>(t.value().data - blob.data()) % 16, 0u);
  float first;
  std::memcpy(&first, t.value().data, 4);
  EXPECT_EQ(first, -2.0f);
}

TEST(Blob, EveryTruncationIsRejected) {
  const std::vector<uint8_t> blob = make_blob();
  for (size_t n = 0; n < blob.size(); ++n) {
    const auto r = sf::BlobReader::open(sf::Span<const uint8_t>(blob.data(), n), nullptr);
    ASSERT_FALSE(r.is_ok()) << "accepted a blob truncated to " << n << " bytes";
    EXPECT_EQ(r.status().code(), sf::StatusCode::kTruncated) << n;
  }
}

TEST(Blob, EveryBitFlipIsRejected) {
  std::vector<uint8_t> blob = make_blob();
  for (size_t i = 0; i < blob.size(); ++i) {
    for (int bit = 0; bit < 8; ++bit) {
      blob[i] ^= static_cast<uint8_t>(1u << bit);
      const auto r = sf::BlobReader::open(sf::Span<const uint8_t>(blob.data(), blob.size()), nullptr);
      EXPECT_FALSE(r.is_ok()) << "accepted a flip of bit " << bit << " of byte " << i;
      blob[i] ^= static_cast<uint8_t>(1u << bit);
    }
  }
  EXPECT_TRUE(sf::BlobReader::open(sf::Span<const uint8_t>(blob.data(), blob.size()), nullptr).is_ok());
}

TEST(Blob, BytesAfterTheAnnouncedEndAreRejected) {
  // A valid blob followed by junk (a concatenated or damaged file): the CRC does not cover the
  // extra bytes, so only the size check can refuse them.
  std::vector<uint8_t> blob = make_blob();
  for (size_t extra : {1u, 4u, 16u, 1000u}) {
    std::vector<uint8_t> longer = blob;
    longer.resize(blob.size() + extra, 0x5A);
    const auto r = sf::BlobReader::open(sf::Span<const uint8_t>(longer.data(), longer.size()), nullptr);
    ASSERT_FALSE(r.is_ok()) << "accepted " << extra << " trailing bytes";
    EXPECT_EQ(r.status().code(), sf::StatusCode::kCorrupt);
    EXPECT_NE(std::string(r.status().message()).find("after the announced end"), std::string::npos)
        << r.status().message();
  }
}

TEST(Blob, AShapeWhoseElementCountWrapsIsRejected) {
  // 65536^4 = 2^64 wraps a 64-bit product to 0: an empty record must not announce that shape.
  std::vector<uint8_t> buf(256);
  sf::BlobWriter writer(sf::Span<uint8_t>(buf.data(), buf.size()), "model");
  ASSERT_TRUE(writer.add("empty", sf::DType::kF32, sf::Shape(0, 1, 1, 1), nullptr).is_ok());
  const sf::Result<size_t> n = writer.finish();
  ASSERT_TRUE(n.is_ok());
  buf.resize(n.value());
  for (int d = 0; d < 4; ++d) {
    const uint32_t dim = 65536;
    std::memcpy(buf.data() + sf::kBlobHeaderBytes + 44 + 4 * d, &dim, 4);
  }
  const uint32_t crc = sf::crc32(buf.data(), buf.size() - 4);
  std::memcpy(buf.data() + buf.size() - 4, &crc, 4);
  const auto r = sf::BlobReader::open(sf::Span<const uint8_t>(buf.data(), buf.size()), nullptr);
  ASSERT_FALSE(r.is_ok());
  EXPECT_EQ(r.status().code(), sf::StatusCode::kCorrupt);
}

TEST(Blob, TwoRecordsOfOneNameAreRejected) {
  std::vector<uint8_t> buf(512);
  const float a[2] = {1, 2}, b[3] = {3, 4, 5};
  sf::BlobWriter writer(sf::Span<uint8_t>(buf.data(), buf.size()), "model");
  ASSERT_TRUE(writer.add("w", sf::Span<const float>(a)).is_ok());
  EXPECT_EQ(writer.add("w", sf::Span<const float>(b)).code(), sf::StatusCode::kInvalidArgument);
  sf::BlobWriter second(sf::Span<uint8_t>(buf.data(), buf.size()), "model");
  ASSERT_TRUE(second.add("w", sf::Span<const float>(a)).is_ok());
  ASSERT_TRUE(second.add("v", sf::Span<const float>(b)).is_ok());
  const sf::Result<size_t> n = second.finish();
  ASSERT_TRUE(n.is_ok());
  // Rename "v" to "w" (the second record starts after the first's 64 + 16 bytes), fix the CRC.
  buf[sf::kBlobHeaderBytes + sf::blob_record_bytes(sizeof(a))] = 'w';
  const uint32_t crc = sf::crc32(buf.data(), n.value() - 4);
  std::memcpy(buf.data() + n.value() - 4, &crc, 4);
  const auto r = sf::BlobReader::open(sf::Span<const uint8_t>(buf.data(), n.value()), nullptr);
  ASSERT_FALSE(r.is_ok());
  EXPECT_EQ(r.status().code(), sf::StatusCode::kCorrupt);
}

TEST(Blob, RandomBytesNeverCrashTheReader) {
  sf::Pcg32 rng(11u);
  std::vector<uint8_t> junk(512);
  for (int trial = 0; trial < 2000; ++trial) {
    for (auto& b : junk) b = static_cast<uint8_t>(rng.next_u32());
    if (trial % 2 == 0) std::memcpy(junk.data(), "SFBL\x01\x00\x20\x00", 8);  // get past the magic
    const auto r = sf::BlobReader::open(sf::Span<const uint8_t>(junk.data(), junk.size()), nullptr);
    EXPECT_FALSE(r.is_ok());
  }
}

TEST(Blob, StatusNamesAreReadable) {
  EXPECT_STREQ(sf::status_code_name(sf::StatusCode::kCorrupt), "corrupt");
  EXPECT_STREQ(sf::dtype_name(sf::DType::kF32), "float32");
}

}  // namespace
