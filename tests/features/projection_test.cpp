// Projection: blob round trip, rejection of damaged blobs, float and Q15 apply.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <vector>

#include "slowfeat/features/projection.h"
#include "slowfeat/core/crc32.h"
#include "slowfeat/core/rng.h"
#include "test_util.h"

namespace sf {
namespace features {
namespace {

using Owned = test::OwnedProjection;

Owned random_projection(uint32_t d, uint32_t k, uint64_t seed) {
  Owned o = test::owned_projection(d, k, QuantizedProjection::arena_bytes(d, k));
  Pcg32 rng(seed);
  for (float& v : o.proj.mean) v = rng.normal(3.0f, 1.0f);
  for (float& v : o.proj.matrix) v = rng.normal() / std::sqrt(static_cast<float>(d));
  for (uint32_t j = 0; j < k; ++j) o.proj.values[j] = 0.01 * (j + 1);
  o.proj.method = ProjectionMethod::kSfa;
  return o;
}

TEST(Projection, BlobRoundTripAndDamage) {
  Owned a = random_projection(40, 7, 1u);
  std::vector<uint8_t> blob(projection_blob_bytes(40, 7));
  const Result<size_t> n = save_projection(a.proj, Span<uint8_t>(blob.data(), blob.size()));
  ASSERT_TRUE(n.is_ok());
  EXPECT_EQ(n.value(), blob.size());
  const auto reader = BlobReader::open(Span<const uint8_t>(blob.data(), blob.size()), kProjectionBlobKind);
  ASSERT_TRUE(reader.is_ok());
  uint32_t d = 0, k = 0;
  ProjectionMethod m = ProjectionMethod::kPca;
  ASSERT_TRUE(peek_projection(reader.value(), &d, &k, &m).is_ok());
  EXPECT_EQ(d, 40u);
  EXPECT_EQ(k, 7u);
  EXPECT_EQ(m, ProjectionMethod::kSfa);
  Owned b = random_projection(40, 7, 99u);
  b.proj.method = ProjectionMethod::kPca;
  ASSERT_TRUE(load_projection(reader.value(), b.proj).is_ok());
  EXPECT_EQ(b.proj.method, ProjectionMethod::kSfa);
  EXPECT_EQ(std::memcmp(a.proj.matrix.data(), b.proj.matrix.data(), a.proj.matrix.size_bytes()), 0);
  EXPECT_EQ(std::memcmp(a.proj.mean.data(), b.proj.mean.data(), a.proj.mean.size_bytes()), 0);
  EXPECT_EQ(b.proj.values[6], a.proj.values[6]);
  // Wrong storage size, flipped byte, truncation, other kind.
  Owned c = random_projection(40, 6, 2u);
  EXPECT_EQ(load_projection(reader.value(), c.proj).code(), StatusCode::kShapeMismatch);
  std::vector<uint8_t> bad = blob;
  bad[200] ^= 0x40;
  EXPECT_EQ(BlobReader::open(Span<const uint8_t>(bad.data(), bad.size()), kProjectionBlobKind).status().code(),
            StatusCode::kCorrupt);
  EXPECT_EQ(BlobReader::open(Span<const uint8_t>(blob.data(), blob.size() - 9), kProjectionBlobKind).status().code(),
            StatusCode::kTruncated);
  EXPECT_EQ(BlobReader::open(Span<const uint8_t>(blob.data(), blob.size()), "dqn-learner").status().code(),
            StatusCode::kWrongKind);
  std::vector<uint8_t> small(blob.size() - 16);
  EXPECT_FALSE(save_projection(a.proj, Span<uint8_t>(small.data(), small.size())).is_ok());
}

TEST(Projection, MetaDimensionsMustMatchTheRecords) {
  // Callers allocate D x k floats from peek_projection(): a meta record announcing dimensions
  // the data records do not have (CRC recomputed, so the blob itself is valid) is refused
  // before anyone allocates for it. And bytes after the blob are refused too.
  Owned a = random_projection(40, 7, 1u);
  std::vector<uint8_t> blob(projection_blob_bytes(40, 7));
  ASSERT_TRUE(save_projection(a.proj, Span<uint8_t>(blob.data(), blob.size())).is_ok());
  const size_t meta_data = kBlobHeaderBytes + kBlobRecordHeaderBytes;  // meta is the first record
  const uint32_t huge[2] = {0xFFFFFFF0u, 0x7FFFFFF0u};
  std::memcpy(blob.data() + meta_data + 4, huge, sizeof(huge));
  const uint32_t crc = crc32(blob.data(), blob.size() - 4);
  std::memcpy(blob.data() + blob.size() - 4, &crc, 4);
  const auto reader = BlobReader::open(Span<const uint8_t>(blob.data(), blob.size()), kProjectionBlobKind);
  ASSERT_TRUE(reader.is_ok()) << reader.status().message();
  uint32_t d = 0, k = 0;
  ProjectionMethod m = ProjectionMethod::kPca;
  EXPECT_EQ(peek_projection(reader.value(), &d, &k, &m).code(), StatusCode::kCorrupt);
  EXPECT_EQ(d, 0u);

  std::vector<uint8_t> longer(projection_blob_bytes(40, 7) + 3);
  ASSERT_TRUE(save_projection(a.proj, Span<uint8_t>(longer.data(), longer.size())).is_ok());
  EXPECT_EQ(BlobReader::open(Span<const uint8_t>(longer.data(), longer.size()), kProjectionBlobKind).status().code(),
            StatusCode::kCorrupt);
}

TEST(Projection, FloatApplyIsCentredMatrixProduct) {
  Owned a = random_projection(13, 3, 4u);
  Pcg32 rng(5u);
  float x[13], y[3];
  for (float& v : x) v = rng.normal(3.0f, 2.0f);
  a.proj.apply(x, y);
  for (uint32_t r = 0; r < 3; ++r) {
    double ref = 0;
    for (uint32_t c = 0; c < 13; ++c) ref += static_cast<double>(a.proj.matrix[r * 13 + c]) * (x[c] - a.proj.mean[c]);
    EXPECT_NEAR(y[r], ref, 1e-5);
  }
}

TEST(Projection, Q15ApplyStaysWithinItsBound) {
  const uint32_t d = 512, k = 100;
  Owned a = random_projection(d, k, 6u);
  Arena arena(a.memory.data() + Projection::arena_bytes(d, k), QuantizedProjection::arena_bytes(d, k));
  QuantizedProjection q;
  ASSERT_TRUE(q.init(a.proj, arena).is_ok());
  Pcg32 rng(7u);
  std::vector<float> x(d), yf(k), yq(k), bound(k);
  double max_err = 0, max_rel_bound = 0, max_abs_y = 0;
  for (int trial = 0; trial < 50; ++trial) {
    // Post-ReLU-like inputs: many zeros, a heavy tail.
    for (float& v : x) v = rng.uniform() < 0.4f ? 0.0f : std::fabs(rng.normal()) * 4.0f;
    a.proj.apply(x.data(), yf.data());
    q.apply(x.data(), yq.data());
    q.error_bound(x.data(), bound.data());
    for (uint32_t r = 0; r < k; ++r) {
      const double err = std::fabs(yq[r] - yf[r]);
      // Float rounding of the reference adds ~1e-6 relative to the analytic bound.
      EXPECT_LE(err, bound[r] + 1e-5 * (1 + std::fabs(yf[r]))) << "trial " << trial << " row " << r;
      max_err = err > max_err ? err : max_err;
      max_rel_bound = bound[r] > max_rel_bound ? bound[r] : max_rel_bound;
      max_abs_y = std::fabs(yf[r]) > max_abs_y ? std::fabs(yf[r]) : max_abs_y;
    }
  }
  std::printf("Q15 apply D=%u k=%u: max |error| %.3g, max bound %.3g, max |y| %.3g\n", d, k, max_err,
              max_rel_bound, max_abs_y);
  // The bound itself is tight enough to be useful: below 1e-3 of the output range.
  EXPECT_LT(max_rel_bound, 1e-3 * max_abs_y);
  EXPECT_GT(max_err, 0.0);  // it really is quantised
}

}  // namespace
}  // namespace features
}  // namespace sf
