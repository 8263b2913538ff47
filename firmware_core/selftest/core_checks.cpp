// Self-test suite for slowfeat/core: arena, PRNG, CRC-32 and the blob format. Runs on the
// emulated controller and on the host.
#include <cstring>

#include "check.h"
#include "slowfeat/core/arena.h"
#include "slowfeat/core/blob.h"
#include "slowfeat/core/crc32.h"
#include "slowfeat/core/fpu.h"
#include "slowfeat/core/rng.h"
#include "suites.h"

namespace sf {
namespace selftest {

namespace {

void check_arena(Checker& c) {
  alignas(64) static uint8_t memory[1024];
  Arena arena(memory, sizeof(memory));
  void* a = arena.allocate(10, 16);
  void* b = arena.allocate(100, 64);
  SF_CHECK(c, a != nullptr && b != nullptr);
  SF_CHECK(c, reinterpret_cast<uintptr_t>(b) % 64 == 0);
  SF_CHECK(c, static_cast<uint8_t*>(b) >= static_cast<uint8_t*>(a) + 10);
  const size_t mark = arena.mark();
  SF_CHECK(c, arena.allocate(500, 4) != nullptr);
  const size_t peak = arena.used();
  arena.rewind(mark);
  SF_CHECK(c, arena.used() == mark);
  SF_CHECK(c, arena.high_water() == peak);
  SF_CHECK(c, arena.allocate(2000, 4) == nullptr);
  SF_CHECK(c, arena.failed());
  SF_CHECK(c, arena.allocate(8, 3) == nullptr);  // alignment not a power of two
  Span<float> f = arena.allocate_array<float>(8);
  SF_CHECK(c, f.size() == 8 && reinterpret_cast<uintptr_t>(f.data()) % 64 == 0);
}

void check_rng(Checker& c) {
  // Reference sequence of O'Neill's pcg32-global-demo (pcg32_srandom(42, 54)).
  Pcg32 rng(42u, 54u);
  const uint32_t expected[6] = {0xa15c02b7u, 0x7b47f409u, 0xba1d3330u, 0x83d2f293u, 0xbfa4784bu, 0xcbed606eu};
  bool same = true;
  for (uint32_t e : expected) same = same && rng.next_u32() == e;
  SF_CHECK(c, same);

  // Saved state resumes the exact sequence, including the cached normal deviate.
  Pcg32 a(7u);
  (void)a.normal();
  const Pcg32State saved = a.state();
  const float n1 = a.normal();
  const uint32_t u1 = a.next_u32();
  Pcg32 b(999u);
  b.set_state(saved);
  SF_CHECK(c, b.normal() == n1 && b.next_u32() == u1);

  // Moments of uniform and normal draws.
  Pcg32 r(2024u);
  double sum_u = 0, sum_n = 0, sum_n2 = 0;
  uint32_t counts[5] = {};
  const int n = 20000;
  bool in_range = true;
  for (int i = 0; i < n; ++i) {
    const float u = r.uniform();
    in_range = in_range && u >= 0.0f && u < 1.0f;
    sum_u += u;
    const float z = r.normal();
    sum_n += z;
    sum_n2 += static_cast<double>(z) * z;
    ++counts[r.below(5)];
  }
  SF_CHECK(c, in_range);
  SF_CHECK_NEAR(c, sum_u / n, 0.5, 0.01);
  SF_CHECK_NEAR(c, sum_n / n, 0.0, 0.03);
  SF_CHECK_NEAR(c, sum_n2 / n, 1.0, 0.04);
  for (uint32_t k : counts) SF_CHECK(c, k > 3700 && k < 4300);
  const double d = r.uniform_double();
  SF_CHECK(c, d >= 0.0 && d < 1.0);
}

void check_crc32(Checker& c) {
  const char* text = "123456789";
  SF_CHECK(c, crc32(text, 9) == 0xCBF43926u);  // the standard check value
  SF_CHECK(c, crc32_update(crc32(text, 4), text + 4, 5) == 0xCBF43926u);
  SF_CHECK(c, crc32(text, 0) == 0u);
}

void check_blob(Checker& c) {
  alignas(16) static uint8_t buffer[1024];
  const float weights[6] = {1.5f, -2.0f, 3.25f, 0.0f, 1e-3f, -7.0f};
  const int32_t steps[1] = {12345};
  BlobWriter w(Span<uint8_t>(buffer, sizeof(buffer)), "test-kind");
  SF_CHECK(c, w.add("fc.weight", TensorView<const float>(weights, Shape(2, 3))).is_ok());
  SF_CHECK(c, w.add("steps", Span<const int32_t>(steps)).is_ok());
  const Result<size_t> size = w.finish();
  SF_CHECK(c, size.is_ok());
  SF_CHECK(c, size.value() == blob_bytes_for(blob_record_bytes(24) + blob_record_bytes(4)));
  const Span<const uint8_t> bytes(buffer, size.value());

  Result<BlobReader> r = BlobReader::open(bytes, "test-kind");
  SF_CHECK(c, r.is_ok());
  SF_CHECK(c, r.value().record_count() == 2);
  float back[6] = {};
  SF_CHECK(c, r.value().read("fc.weight", TensorView<float>(back, Shape(2, 3))).is_ok());
  SF_CHECK(c, std::memcmp(back, weights, sizeof(back)) == 0);
  SF_CHECK(c, r.value().read("fc.weight", TensorView<float>(back, Shape(3, 2))).code() == StatusCode::kShapeMismatch);
  int32_t wrong_type[6];
  SF_CHECK(c, r.value().read("fc.weight", TensorView<int32_t>(wrong_type, Shape(2, 3))).code() == StatusCode::kShapeMismatch);
  SF_CHECK(c, r.value().find("missing").status().code() == StatusCode::kNotFound);
  SF_CHECK(c, std::strcmp(r.value().record(1).name, "steps") == 0);

  // Rejections, each with its own code.
  SF_CHECK(c, BlobReader::open(bytes, "other-kind").status().code() == StatusCode::kWrongKind);
  SF_CHECK(c, BlobReader::open(bytes.subspan(0, bytes.size() - 1), nullptr).status().code() == StatusCode::kTruncated);
  SF_CHECK(c, BlobReader::open(bytes.subspan(0, 20), nullptr).status().code() == StatusCode::kTruncated);
  SF_CHECK(c, BlobReader::open(Span<const uint8_t>(), nullptr).status().code() == StatusCode::kTruncated);
  alignas(16) static uint8_t copy[1024];
  std::memcpy(copy, buffer, size.value());
  const Span<const uint8_t> damaged(copy, size.value());
  copy[200] ^= 0x10u;  // one bit inside the first tensor's data
  SF_CHECK(c, BlobReader::open(damaged, nullptr).status().code() == StatusCode::kCorrupt);
  copy[200] ^= 0x10u;
  copy[4] = 2;  // a future format version
  SF_CHECK(c, BlobReader::open(damaged, nullptr).status().code() == StatusCode::kBadVersion);
  copy[4] = 1;
  copy[0] = 'X';
  SF_CHECK(c, BlobReader::open(damaged, nullptr).status().code() == StatusCode::kBadMagic);
  copy[0] = 'S';
  SF_CHECK(c, BlobReader::open(damaged, nullptr).is_ok());

  // A record whose shape disagrees with its byte count is refused even with a valid CRC.
  copy[kBlobHeaderBytes + 44] = 3;  // dims[0] of the first record: 2 -> 3
  const uint32_t crc = crc32(copy, size.value() - 4);
  std::memcpy(copy + size.value() - 4, &crc, 4);
  SF_CHECK(c, BlobReader::open(damaged, nullptr).status().code() == StatusCode::kCorrupt);

  // Writer errors: buffer too small, bad names.
  uint8_t tiny[100];
  BlobWriter small(Span<uint8_t>(tiny, sizeof(tiny)), "k");
  SF_CHECK(c, small.add("fc.weight", TensorView<const float>(weights, Shape(2, 3))).code() == StatusCode::kOutOfMemory);
  SF_CHECK(c, small.finish().status().code() == StatusCode::kOutOfMemory);
  BlobWriter named(Span<uint8_t>(buffer, sizeof(buffer)), "k");
  SF_CHECK(c, named.add("", DType::kF32, Shape(1), weights).code() == StatusCode::kInvalidArgument);
  SF_CHECK(c, named.add("a_name_that_is_much_longer_than_thirty_nine_chars", DType::kF32, Shape(1), weights).code() ==
                  StatusCode::kInvalidArgument);
}

void check_fpu(Checker& c) {
  enable_flush_to_zero();
  SF_CHECK(c, flush_to_zero_enabled());
  volatile float tiny = 1e-30f;
  volatile float denormal = tiny * 1e-10f;  // 1e-40 is a denormal; flushed to 0
  SF_CHECK(c, denormal == 0.0f);
}

}  // namespace

void run_core_checks(Checker& c) {
  c.begin_suite("core.arena");
  check_arena(c);
  c.begin_suite("core.rng");
  check_rng(c);
  c.begin_suite("core.crc32");
  check_crc32(c);
  c.begin_suite("core.blob");
  check_blob(c);
  c.begin_suite("core.fpu");
  check_fpu(c);
}

}  // namespace selftest
}  // namespace sf
