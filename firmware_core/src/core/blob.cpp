#include "slowfeat/core/blob.h"

#include <cstring>

#include "slowfeat/core/crc32.h"

namespace sf {

namespace {

constexpr uint8_t kMagic[4] = {'S', 'F', 'B', 'L'};
constexpr size_t kNameField = kBlobMaxNameLength + 1;  // 40
constexpr size_t kKindField = kBlobMaxKindLength + 1;  // 16

void put_u16(uint8_t* p, uint16_t v) { std::memcpy(p, &v, 2); }
void put_u32(uint8_t* p, uint32_t v) { std::memcpy(p, &v, 4); }
uint16_t get_u16(const uint8_t* p) { uint16_t v; std::memcpy(&v, p, 2); return v; }
uint32_t get_u32(const uint8_t* p) { uint32_t v; std::memcpy(&v, p, 4); return v; }

// Length of a NUL-padded field, or field+1 when it holds no NUL.
size_t field_length(const uint8_t* p, size_t field) {
  for (size_t i = 0; i < field; ++i)
    if (p[i] == 0) return i;
  return field + 1;
}

// Parses the record header at `p` (the caller checked 64 bytes are there).
BlobTensor parse_record(const uint8_t* p) {
  BlobTensor t;
  t.name = reinterpret_cast<const char*>(p);
  t.dtype = static_cast<DType>(p[kNameField]);
  t.shape.rank = p[kNameField + 1];
  for (int i = 0; i < Shape::kMaxRank; ++i) t.shape.dims[i] = get_u32(p + kNameField + 4 + 4 * i);
  t.data_bytes = get_u32(p + kNameField + 20);
  t.data = p + kBlobRecordHeaderBytes;
  return t;
}

}  // namespace

size_t dtype_size(DType t) {
  switch (t) {
    case DType::kU8: case DType::kI8: return 1;
    case DType::kI16: return 2;
    case DType::kF32: case DType::kI32: case DType::kU32: return 4;
    case DType::kF64: case DType::kI64: case DType::kU64: return 8;
  }
  return 0;
}

const char* dtype_name(DType t) {
  switch (t) {
    case DType::kF32: return "float32";
    case DType::kF64: return "float64";
    case DType::kU8: return "uint8";
    case DType::kI8: return "int8";
    case DType::kI16: return "int16";
    case DType::kI32: return "int32";
    case DType::kU32: return "uint32";
    case DType::kI64: return "int64";
    case DType::kU64: return "uint64";
  }
  return "unknown";
}

BlobWriter::BlobWriter(Span<uint8_t> out, const char* kind) : out_(out) {
  if (out_.data() == nullptr || out_.size() < kBlobHeaderBytes + kBlobTrailerBytes) {
    first_error_ = Status(StatusCode::kOutOfMemory, "blob: output buffer smaller than a header");
    return;
  }
  const size_t kind_len = kind ? std::strlen(kind) : 0;
  if (kind_len > kBlobMaxKindLength) {
    first_error_ = Status(StatusCode::kInvalidArgument, "blob: kind longer than 15 characters");
    return;
  }
  std::memset(out_.data(), 0, kBlobHeaderBytes);
  std::memcpy(out_.data(), kMagic, 4);
  put_u16(out_.data() + 4, kBlobVersion);
  put_u16(out_.data() + 6, static_cast<uint16_t>(kBlobHeaderBytes));
  if (kind_len) std::memcpy(out_.data() + 8, kind, kind_len);
  used_ = kBlobHeaderBytes;
}

Status BlobWriter::add(const char* name, DType dtype, const Shape& shape, const void* data) {
  if (!first_error_.is_ok()) return first_error_;
  Status err;
  const size_t name_len = name ? std::strlen(name) : 0;
  const size_t elem = dtype_size(dtype);
  if (name_len == 0 || name_len > kBlobMaxNameLength) {
    err = Status(StatusCode::kInvalidArgument, "blob: tensor name empty or longer than 39 characters");
  } else if (elem == 0) {
    err = Status(StatusCode::kInvalidArgument, "blob: unknown dtype");
  } else if (shape.rank < 0 || shape.rank > Shape::kMaxRank) {
    err = Status(StatusCode::kInvalidArgument, "blob: rank outside 0..4");
  } else if (shape.size() * elem > 0xFFFFFFFFu) {
    err = Status(StatusCode::kInvalidArgument, "blob: tensor larger than 4 GiB");
  } else if (data == nullptr && shape.size() != 0) {
    err = Status(StatusCode::kInvalidArgument, "blob: null data");
  }
  for (size_t o = kBlobHeaderBytes; err.is_ok() && o < used_; o += blob_record_bytes(get_u32(out_.data() + o + kNameField + 20)))
    if (std::strncmp(reinterpret_cast<const char*>(out_.data() + o), name, kNameField) == 0)
      err = Status(StatusCode::kInvalidArgument, "blob: a tensor of that name is already in the blob");
  if (err.is_ok()) {
    const size_t data_bytes = shape.size() * elem;
    const size_t need = blob_record_bytes(data_bytes);
    if (need > out_.size() - kBlobTrailerBytes - used_) {
      err = Status(StatusCode::kOutOfMemory, "blob: output buffer too small for the tensors");
    } else {
      uint8_t* p = out_.data() + used_;
      std::memset(p, 0, need);
      std::memcpy(p, name, name_len);
      p[kNameField] = static_cast<uint8_t>(dtype);
      p[kNameField + 1] = static_cast<uint8_t>(shape.rank);
      for (int i = 0; i < Shape::kMaxRank; ++i) put_u32(p + kNameField + 4 + 4 * i, shape.dims[i]);
      put_u32(p + kNameField + 20, static_cast<uint32_t>(data_bytes));
      if (data_bytes) std::memcpy(p + kBlobRecordHeaderBytes, data, data_bytes);
      used_ += need;
      ++count_;
    }
  }
  if (!err.is_ok()) first_error_ = err;
  return err;
}

Result<size_t> BlobWriter::finish() {
  if (!first_error_.is_ok()) return first_error_;
  const size_t total = used_ + kBlobTrailerBytes;
  put_u32(out_.data() + 24, count_);
  put_u32(out_.data() + 28, static_cast<uint32_t>(total));
  put_u32(out_.data() + used_, crc32(out_.data(), used_));
  return total;
}

Result<BlobReader> BlobReader::open(Span<const uint8_t> bytes, const char* expected_kind) {
  const uint8_t* b = bytes.data();
  const size_t size = bytes.size();
  if (b == nullptr || size < 8)
    return Status(StatusCode::kTruncated, "blob: shorter than its header");
  if (std::memcmp(b, kMagic, 4) != 0)
    return Status(StatusCode::kBadMagic, "blob: not a slowfeat blob (magic is not SFBL)");
  if (get_u16(b + 4) != kBlobVersion)
    return Status(StatusCode::kBadVersion, "blob: format version not supported by this build");
  if (size < kBlobHeaderBytes + kBlobTrailerBytes)
    return Status(StatusCode::kTruncated, "blob: shorter than its header");
  if (get_u16(b + 6) != kBlobHeaderBytes)
    return Status(StatusCode::kCorrupt, "blob: header size field is wrong");
  const size_t total = get_u32(b + 28);
  if (total < kBlobHeaderBytes + kBlobTrailerBytes)
    return Status(StatusCode::kCorrupt, "blob: total size field is too small");
  if (total > size) return Status(StatusCode::kTruncated, "blob: data ends before the announced size");
  // A blob is a whole file or message: bytes past its announced end mean a damaged or
  // concatenated file, not padding to ignore (the CRC does not cover them).
  if (total < size) return Status(StatusCode::kCorrupt, "blob: bytes after the announced end (trailing data)");
  if (get_u32(b + total - kBlobTrailerBytes) != crc32(b, total - kBlobTrailerBytes))
    return Status(StatusCode::kCorrupt, "blob: CRC-32 mismatch (file damaged)");
  if (field_length(b + 8, kKindField) > kBlobMaxKindLength)
    return Status(StatusCode::kCorrupt, "blob: kind field is not terminated");
  if (expected_kind && std::strcmp(reinterpret_cast<const char*>(b + 8), expected_kind) != 0)
    return Status(StatusCode::kWrongKind, "blob: holds another kind of data than requested");

  // Walk the records once so that later accessors can trust every field.
  const uint32_t count = get_u32(b + 24);
  const size_t end = total - kBlobTrailerBytes;
  size_t offset = kBlobHeaderBytes;
  for (uint32_t i = 0; i < count; ++i) {
    if (end - offset < kBlobRecordHeaderBytes)
      return Status(StatusCode::kCorrupt, "blob: record header runs past the end");
    const uint8_t* p = b + offset;
    const size_t name_len = field_length(p, kNameField);
    if (name_len == 0 || name_len > kBlobMaxNameLength)
      return Status(StatusCode::kCorrupt, "blob: record name empty or not terminated");
    const BlobTensor t = parse_record(p);
    const size_t elem = dtype_size(t.dtype);
    if (elem == 0) return Status(StatusCode::kCorrupt, "blob: record has an unknown dtype");
    if (t.shape.rank > Shape::kMaxRank) return Status(StatusCode::kCorrupt, "blob: record rank above 4");
    for (int d = t.shape.rank; d < Shape::kMaxRank; ++d)
      if (t.shape.dims[d] != 1) return Status(StatusCode::kCorrupt, "blob: unused dimension is not 1");
    // The element count, with every partial product kept below 2^32: four u32 dims can
    // overflow even 64 bits (65536^4 wraps to 0), and a wrapped count would let a record with
    // no data announce a huge shape. A zero dimension makes an empty tensor whatever the rest.
    bool empty = false;
    for (int d = 0; d < Shape::kMaxRank; ++d) empty = empty || t.shape.dims[d] == 0;
    uint64_t elems = empty ? 0 : 1;
    for (int d = 0; d < Shape::kMaxRank && !empty; ++d)
      if ((elems *= t.shape.dims[d]) > 0xFFFFFFFFull)
        return Status(StatusCode::kCorrupt, "blob: record shape larger than 4 GiB");
    if (elems * elem != t.data_bytes) return Status(StatusCode::kCorrupt, "blob: record size disagrees with its shape");
    if (blob_pad16(t.data_bytes) > end - offset - kBlobRecordHeaderBytes)
      return Status(StatusCode::kCorrupt, "blob: record data runs past the end");
    // Names are the keys of find(): a second record of the same name would be unreachable,
    // and which one a reader gets would depend on the order.
    for (size_t o = kBlobHeaderBytes; o < offset; o += blob_record_bytes(get_u32(b + o + kNameField + 20)))
      if (std::strncmp(reinterpret_cast<const char*>(b + o), t.name, kNameField) == 0)
        return Status(StatusCode::kCorrupt, "blob: two records have the same name");
    offset += blob_record_bytes(t.data_bytes);
  }
  if (offset != end) return Status(StatusCode::kCorrupt, "blob: bytes left after the last record");

  BlobReader r;
  r.bytes_ = b;
  r.size_ = total;
  r.count_ = count;
  std::memcpy(r.kind_, b + 8, kKindField);
  return r;
}

BlobTensor BlobReader::record(uint32_t index) const {
  if (index >= count_) return BlobTensor{};
  size_t offset = kBlobHeaderBytes;
  for (uint32_t i = 0; i < index; ++i) offset += blob_record_bytes(get_u32(bytes_ + offset + kNameField + 20));
  return parse_record(bytes_ + offset);
}

Result<BlobTensor> BlobReader::find(const char* name) const {
  if (name == nullptr) return Status(StatusCode::kInvalidArgument, "blob: null tensor name");
  size_t offset = kBlobHeaderBytes;
  for (uint32_t i = 0; i < count_; ++i) {
    const BlobTensor t = parse_record(bytes_ + offset);
    if (std::strcmp(t.name, name) == 0) return t;
    offset += blob_record_bytes(t.data_bytes);
  }
  return Status(StatusCode::kNotFound, "blob: no tensor of that name");
}

Status BlobReader::read(const char* name, DType dtype, const Shape& shape, void* out) const {
  const Result<BlobTensor> t = find(name);
  if (!t.is_ok()) return t.status();
  if (out == nullptr && t.value().data_bytes != 0) return Status(StatusCode::kInvalidArgument, "blob: null output");
  if (t.value().dtype != dtype) return Status(StatusCode::kShapeMismatch, "blob: tensor has another dtype");
  if (t.value().shape.size() != shape.size() || t.value().shape.rank != shape.rank || t.value().shape != shape)
    return Status(StatusCode::kShapeMismatch, "blob: tensor has another shape");
  if (t.value().data_bytes) std::memcpy(out, t.value().data, t.value().data_bytes);
  return Status::ok();
}

}  // namespace sf
