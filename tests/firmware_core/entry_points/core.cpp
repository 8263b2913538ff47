// Bad-argument cases of sf:: (core/): arena, status, crc32, blob, rng.
#include "entry_points.h"

#include "slowfeat/core/arena.h"
#include "slowfeat/core/blob.h"
#include "slowfeat/core/crc32.h"
#include "slowfeat/core/rng.h"

namespace sf_entry_points {
namespace {

void arena_ctor() {
  sf::Arena null_arena(nullptr, 4096);  // null memory: capacity 0, never hands out memory
  EXPECT_EQ(null_arena.capacity(), 0u);
  EXPECT_EQ(null_arena.allocate(1, 1), nullptr);
  EXPECT_TRUE(null_arena.failed());
}

void arena_allocate() {
  alignas(64) uint8_t memory[128];
  sf::Arena arena(memory, sizeof(memory));
  EXPECT_EQ(arena.allocate(8, 3), nullptr);  // alignment not a power of two
  EXPECT_EQ(arena.allocate(8, 0), nullptr);
  EXPECT_EQ(arena.allocate(129, 1), nullptr);  // larger than the arena
  EXPECT_EQ(arena.allocate(static_cast<size_t>(-1), 1), nullptr);
  EXPECT_TRUE(arena.failed());
  EXPECT_EQ(arena.used(), 0u);
}

void arena_allocate_array() {
  alignas(64) uint8_t memory[128];
  sf::Arena arena(memory, sizeof(memory));
  // count * sizeof(double) wraps around size_t: must fail, not return a tiny block.
  const size_t wraps = static_cast<size_t>(-1) / sizeof(double) + 2;
  EXPECT_TRUE(arena.allocate_array<double>(wraps).empty());
  EXPECT_TRUE(arena.allocate_array<float>(33).empty());
  EXPECT_TRUE(arena.failed());
  EXPECT_EQ(arena.used(), 0u);
}

void arena_rewind() {
  alignas(64) uint8_t memory[128];
  sf::Arena arena(memory, sizeof(memory));
  ASSERT_NE(arena.allocate(16, 1), nullptr);
  arena.rewind(100);  // a mark above the fill level is ignored, not trusted
  EXPECT_EQ(arena.used(), 16u);
}

void status_code_name() {
  EXPECT_STREQ(sf::status_code_name(static_cast<StatusCode>(250)), "unknown");
  EXPECT_STREQ(sf::status_code_name(StatusCode::kCorrupt), "corrupt");
}

void crc32_update() {
  EXPECT_EQ(sf::crc32_update(0x1234u, nullptr, 1000), 0x1234u);  // null adds no bytes
}

void dtype_size() { EXPECT_EQ(sf::dtype_size(static_cast<sf::DType>(0)), 0u); }
void dtype_name() { EXPECT_STREQ(sf::dtype_name(static_cast<sf::DType>(77)), "unknown"); }

void blob_writer_ctor() {
  // A null buffer, a buffer smaller than a header, a kind over 15 characters: finish() says so.
  uint8_t small[8];
  std::memset(small, kSentinelByte, sizeof(small));
  {
    sf::BlobWriter w(sf::Span<uint8_t>(nullptr, 4096), "test");
    EXPECT_STATUS(w.finish().status(), StatusCode::kOutOfMemory);
  }
  {
    sf::BlobWriter w(sf::Span<uint8_t>(small, sizeof(small)), "test");
    EXPECT_STATUS(w.finish().status(), StatusCode::kOutOfMemory);
  }
  {
    uint8_t buf[256];
    std::memset(buf, kSentinelByte, sizeof(buf));
    sf::BlobWriter w(sf::Span<uint8_t>(buf, sizeof(buf)), "a-kind-of-sixteen");
    EXPECT_STATUS(w.finish().status(), StatusCode::kInvalidArgument);
    EXPECT_TRUE(all_equal(buf, sizeof(buf), kSentinelByte));
  }
  EXPECT_TRUE(all_equal(small, sizeof(small), kSentinelByte));
}

void blob_writer_add() {
  uint8_t buf[256];
  const float w[4] = {1, 2, 3, 4};
  sf::BlobWriter writer(sf::Span<uint8_t>(buf, sizeof(buf)), "test");
  EXPECT_STATUS(writer.add(nullptr, sf::DType::kF32, sf::Shape(4), w), StatusCode::kInvalidArgument);
  sf::BlobWriter w2(sf::Span<uint8_t>(buf, sizeof(buf)), "test");
  EXPECT_STATUS(w2.add("x", sf::DType::kF32, sf::Shape(4), nullptr), StatusCode::kInvalidArgument);
  sf::BlobWriter w3(sf::Span<uint8_t>(buf, sizeof(buf)), "test");
  EXPECT_STATUS(w3.add("x", static_cast<sf::DType>(0), sf::Shape(4), w), StatusCode::kInvalidArgument);
  sf::BlobWriter w4(sf::Span<uint8_t>(buf, sizeof(buf)), "test");
  sf::Shape bad_rank(4);
  bad_rank.rank = 5;
  EXPECT_STATUS(w4.add("x", sf::DType::kF32, bad_rank, w), StatusCode::kInvalidArgument);
  sf::BlobWriter w5(sf::Span<uint8_t>(buf, sizeof(buf)), "test");
  EXPECT_STATUS(w5.add("a-name-that-is-much-longer-than-39-characters", sf::DType::kF32, sf::Shape(4), w),
                StatusCode::kInvalidArgument);
  // Too big for the buffer: refused before a byte of the record is written.
  uint8_t tight[96];
  std::memset(tight, kSentinelByte, sizeof(tight));
  sf::BlobWriter w6(sf::Span<uint8_t>(tight, sizeof(tight)), "test");
  EXPECT_STATUS(w6.add("x", sf::DType::kF32, sf::Shape(4), w), StatusCode::kOutOfMemory);
  EXPECT_TRUE(all_equal(tight + sf::kBlobHeaderBytes, sizeof(tight) - sf::kBlobHeaderBytes, kSentinelByte));
}

void blob_writer_finish() {
  // The first error of add() is what finish() returns, and no size is reported.
  uint8_t buf[256];
  sf::BlobWriter writer(sf::Span<uint8_t>(buf, sizeof(buf)), "test");
  (void)writer.add("", sf::DType::kF32, sf::Shape(1), buf);
  const sf::Result<size_t> r = writer.finish();
  EXPECT_STATUS(r.status(), StatusCode::kInvalidArgument);
}

void blob_reader_open() {
  EXPECT_STATUS(sf::BlobReader::open(sf::Span<const uint8_t>(nullptr, 100), nullptr).status(), StatusCode::kTruncated);
  const std::vector<uint8_t> blob = small_blob();
  EXPECT_STATUS(sf::BlobReader::open(sf::Span<const uint8_t>(blob.data(), blob.size()), "other").status(),
                StatusCode::kWrongKind);
  EXPECT_STATUS(sf::BlobReader::open(sf::Span<const uint8_t>(blob.data(), blob.size() - 1), "test").status(),
                StatusCode::kTruncated);
}

void blob_reader_record() {
  const std::vector<uint8_t> blob = small_blob();
  const auto r = sf::BlobReader::open(sf::Span<const uint8_t>(blob.data(), blob.size()), "test");
  ASSERT_TRUE(r.is_ok());
  const sf::BlobTensor past = r.value().record(2);  // 2 records: index 2 is past the end
  EXPECT_STREQ(past.name, "");
  EXPECT_EQ(past.data, nullptr);
  const sf::BlobTensor none = sf::BlobReader().record(0);  // a reader that was never opened
  EXPECT_EQ(none.data, nullptr);
}

void blob_reader_find() {
  const std::vector<uint8_t> blob = small_blob();
  const auto r = sf::BlobReader::open(sf::Span<const uint8_t>(blob.data(), blob.size()), "test");
  ASSERT_TRUE(r.is_ok());
  EXPECT_STATUS(r.value().find(nullptr).status(), StatusCode::kInvalidArgument);
  EXPECT_STATUS(r.value().find("missing").status(), StatusCode::kNotFound);
  EXPECT_STATUS(sf::BlobReader().find("w").status(), StatusCode::kNotFound);
}

void blob_reader_read() {
  const std::vector<uint8_t> blob = small_blob();
  const auto r = sf::BlobReader::open(sf::Span<const uint8_t>(blob.data(), blob.size()), "test");
  ASSERT_TRUE(r.is_ok());
  float out[6];
  for (float& v : out) v = kSentinel;
  EXPECT_STATUS(r.value().read("w", sf::DType::kF32, sf::Shape(2, 3), out), StatusCode::kShapeMismatch);
  EXPECT_STATUS(r.value().read("w", sf::DType::kF32, sf::Shape(4), out), StatusCode::kShapeMismatch);
  EXPECT_STATUS(r.value().read("w", sf::DType::kF64, sf::Shape(2, 2), out), StatusCode::kShapeMismatch);
  EXPECT_STATUS(r.value().read("w", sf::DType::kF32, sf::Shape(2, 2), nullptr), StatusCode::kInvalidArgument);
  EXPECT_TRUE(all_equal(out, 6, kSentinel));
}

void pcg32_below() {
  sf::Pcg32 rng(1);
  EXPECT_EQ(rng.below(0), 0u);  // documented: an empty range gives 0, not a division by zero
}

void pcg32_set_state() {
  // An even increment (not a valid PCG stream) is made odd, so the generator keeps its period.
  sf::Pcg32 rng(1);
  sf::Pcg32State s = rng.state();
  s.increment = 2;
  rng.set_state(s);
  EXPECT_EQ(rng.state().increment % 2, 1u);
}

const EntryPointCase kCases[] = {
    {"sf::Arena::Arena", arena_ctor},
    {"sf::Arena::allocate", arena_allocate},
    {"sf::Arena::allocate_array", arena_allocate_array},
    {"sf::Arena::rewind", arena_rewind},
    {"sf::status_code_name", status_code_name},
    {"sf::crc32_update", crc32_update},
    {"sf::dtype_size", dtype_size},
    {"sf::dtype_name", dtype_name},
    {"sf::BlobWriter::BlobWriter", blob_writer_ctor},
    {"sf::BlobWriter::add", blob_writer_add},
    {"sf::BlobWriter::finish", blob_writer_finish},
    {"sf::BlobReader::open", blob_reader_open},
    {"sf::BlobReader::record", blob_reader_record},
    {"sf::BlobReader::find", blob_reader_find},
    {"sf::BlobReader::read", blob_reader_read},
    {"sf::Pcg32::below", pcg32_below},
    {"sf::Pcg32::set_state", pcg32_set_state},
};

const CannotFail kCannotFail[] = {
    {"sf::Pcg32::Pcg32", "any seed and stream are valid"},
    {"sf::Pcg32::next_u32", "no arguments"},
    {"sf::Pcg32::uniform", "no arguments (the lo/hi overload is inline arithmetic)"},
    {"sf::Pcg32::uniform_double", "no arguments"},
    {"sf::Pcg32::normal", "no arguments"},
    {"sf::Pcg32::state", "no arguments"},
    {"sf::enable_flush_to_zero", "no arguments"},
    {"sf::flush_to_zero_enabled", "no arguments"},
};

}  // namespace

// A valid two-record blob (kind "test") for the reader cases.
std::vector<uint8_t> small_blob() {
  std::vector<uint8_t> buf(512);
  const float w[4] = {1, 2, 3, 4};
  sf::BlobWriter writer(sf::Span<uint8_t>(buf.data(), buf.size()), "test");
  EXPECT_TRUE(writer.add("w", sf::DType::kF32, sf::Shape(2, 2), w).is_ok());
  EXPECT_TRUE(writer.add("empty", sf::DType::kF32, sf::Shape(0), nullptr).is_ok());
  const sf::Result<size_t> n = writer.finish();
  EXPECT_TRUE(n.is_ok());
  buf.resize(n.is_ok() ? n.value() : 0);
  return buf;
}

ModuleTables core_entry_points() { return ModuleTables{"core", kCases, {}, kCannotFail}; }

}  // namespace sf_entry_points
