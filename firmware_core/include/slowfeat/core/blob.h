// The slowfeat blob: a tiny versioned container of named tensors, used for model weights,
// learner checkpoints and feature projections, on host and controller alike.
//
// Layout (little-endian; every offset is a multiple of 16 from the blob start):
//   header  (32 bytes)  magic "SFBL", u16 version, u16 header_bytes (32), char kind[16]
//                       (NUL-padded, e.g. "dqn-learner"), u32 record_count, u32 total_bytes
//   records             each: char name[40] (NUL-padded, <= 39 chars), u8 dtype, u8 rank,
//                       u16 0, u32 dims[4] (unused = 1), u32 data_bytes, then the data,
//                       zero-padded to a multiple of 16 bytes
//   trailer (4 bytes)   CRC-32 (zlib's) of every byte before it; total_bytes includes it
// Readers reject a wrong magic, another version, another kind, a short buffer, a bad CRC and
// any record that does not fit, each with its own StatusCode, before touching the data.
#pragma once

#include <cstddef>
#include <cstdint>

#include "slowfeat/core/span.h"
#include "slowfeat/core/status.h"

namespace sf {

enum class DType : uint8_t { kF32 = 1, kF64 = 2, kU8 = 3, kI8 = 4, kI16 = 5, kI32 = 6, kU32 = 7, kI64 = 8, kU64 = 9 };

size_t dtype_size(DType t);  // 0 for an unknown value
const char* dtype_name(DType t);

template <typename T> struct DTypeOf;
template <> struct DTypeOf<float> { static constexpr DType value = DType::kF32; };
template <> struct DTypeOf<double> { static constexpr DType value = DType::kF64; };
template <> struct DTypeOf<uint8_t> { static constexpr DType value = DType::kU8; };
template <> struct DTypeOf<int8_t> { static constexpr DType value = DType::kI8; };
template <> struct DTypeOf<int16_t> { static constexpr DType value = DType::kI16; };
template <> struct DTypeOf<int32_t> { static constexpr DType value = DType::kI32; };
template <> struct DTypeOf<uint32_t> { static constexpr DType value = DType::kU32; };
template <> struct DTypeOf<int64_t> { static constexpr DType value = DType::kI64; };
template <> struct DTypeOf<uint64_t> { static constexpr DType value = DType::kU64; };

constexpr uint16_t kBlobVersion = 1;
constexpr size_t kBlobHeaderBytes = 32;
constexpr size_t kBlobRecordHeaderBytes = 64;
constexpr size_t kBlobTrailerBytes = 4;
constexpr size_t kBlobMaxNameLength = 39;
constexpr size_t kBlobMaxKindLength = 15;

constexpr size_t blob_pad16(size_t n) { return (n + 15u) & ~static_cast<size_t>(15u); }
// Bytes one record of `data_bytes` payload takes; sum these plus header and trailer to size a
// buffer exactly: blob_bytes_for(record_bytes(a) + record_bytes(b) + ...).
constexpr size_t blob_record_bytes(size_t data_bytes) {
  return kBlobRecordHeaderBytes + blob_pad16(data_bytes);
}
constexpr size_t blob_bytes_for(size_t records_bytes) {
  return kBlobHeaderBytes + records_bytes + kBlobTrailerBytes;
}

// One tensor inside a blob, viewed in place.
struct BlobTensor {
  const char* name = "";  // points into the blob (NUL-terminated there)
  DType dtype = DType::kF32;
  Shape shape{};
  const uint8_t* data = nullptr;  // 16-byte aligned relative to the blob start
  size_t data_bytes = 0;
};

// Argument checks (every entry point returns a Status; nothing is written on a refusal):
// BlobWriter refuses a null or too small `out` (kOutOfMemory), a kind over 15 characters, an
// empty / long name, an unknown dtype, a rank outside 0..4, a null `data` (kInvalidArgument);
// BlobReader::open validates everything once, so find()/read() only check their own
// arguments (null name or output: kInvalidArgument) and record() an index past the end.
class BlobWriter {
 public:
  // Writes into `out`; `kind` tags what the blob holds (<= 15 chars).
  BlobWriter(Span<uint8_t> out, const char* kind);

  Status add(const char* name, DType dtype, const Shape& shape, const void* data);
  template <typename T>
  Status add(const char* name, TensorView<const T> t) {
    return add(name, DTypeOf<T>::value, t.shape(), t.data());
  }
  template <typename T>
  Status add(const char* name, Span<const T> s) {
    return add(name, DTypeOf<T>::value, Shape(static_cast<uint32_t>(s.size())), s.data());
  }
  // Seals the blob (count, size, CRC) and returns its size in bytes. The first error of any
  // add() is returned here too, so a caller may check only finish().
  Result<size_t> finish();

 private:
  Span<uint8_t> out_;
  size_t used_ = 0;
  uint32_t count_ = 0;
  Status first_error_{};
};

class BlobReader {
 public:
  BlobReader() = default;
  // Validates the whole blob (header, version, kind, size, CRC, every record). `expected_kind`
  // may be nullptr to accept any kind.
  static Result<BlobReader> open(Span<const uint8_t> bytes, const char* expected_kind);

  uint32_t record_count() const { return count_; }
  const char* kind() const { return kind_; }
  // i-th record, in file order; an empty BlobTensor (name "", no data) for i >= record_count().
  BlobTensor record(uint32_t i) const;
  Result<BlobTensor> find(const char* name) const;
  // Copies a tensor into `out`, checking that its dtype and shape match exactly (`out` must
  // hold the tensor's bytes: the shape the caller passes says how many).
  Status read(const char* name, DType dtype, const Shape& shape, void* out) const;
  template <typename T>
  Status read(const char* name, TensorView<T> out) const {
    return read(name, DTypeOf<T>::value, out.shape(), out.data());
  }
  template <typename T>
  Status read(const char* name, Span<T> out) const {
    return read(name, DTypeOf<T>::value, Shape(static_cast<uint32_t>(out.size())), out.data());
  }

 private:
  const uint8_t* bytes_ = nullptr;
  size_t size_ = 0;
  uint32_t count_ = 0;
  char kind_[kBlobMaxKindLength + 1] = {};
};

}  // namespace sf
