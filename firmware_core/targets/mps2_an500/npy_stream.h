// Reading .npy files row by row over semihosting (the host's files, as `slowfeat quant record`
// and `slowfeat rollout` write them): a minimal parser for little-endian C-order arrays of
// uint8 / int32 / float32 / float64 / bool, enough to stream frames, actions and rewards into
// the controller without copying whole arrays into RAM.
#pragma once

#include <cstddef>
#include <cstdint>

namespace sf {
namespace board {

enum class NpyType : uint8_t { kU8, kI32, kF32, kF64, kBool };

class NpyStream {
 public:
  // Opens `path` and parses its header; false (with a message in error()) on any problem.
  bool open(const char* path);
  void close();  // (no destructor: the controller closes its files explicitly)

  NpyType type() const { return type_; }
  uint32_t rows() const { return rows_; }             // the first dimension
  uint32_t row_bytes() const { return row_bytes_; }   // bytes of one row (the other dims)
  const char* error() const { return error_; }

  // Reads the next row into `out` (row_bytes() bytes); false at the end or on a read error.
  bool read_row(void* out);
  // The next row's single value as a double (1-D arrays).
  bool read_scalar(double* value);

 private:
  int handle_ = -1;
  NpyType type_ = NpyType::kU8;
  uint32_t rows_ = 0, row_bytes_ = 0, item_bytes_ = 1, read_ = 0;
  const char* error_ = "";
};

}  // namespace board
}  // namespace sf
