// NumPy .npy files (format 1.0-3.0, little-endian, C order): the interchange format of every
// array slowfeat reads or writes, so that Python users load them with numpy.load directly.
// Host code: errors are std::runtime_error whose message names the file and the problem.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace sf {
namespace host {

// descr strings: "<f4" float32, "<f8" float64, "|u1" uint8, "|i1" int8, "<i2", "<i4", "<i8",
// "<u4", "<u8", "|b1" bool.
template <typename T> const char* npy_descr();

struct NpyArray {
  std::string descr;            // as in the file, e.g. "<f4"
  std::vector<size_t> shape;    // empty for a scalar
  std::vector<uint8_t> bytes;   // raw little-endian data, C order

  size_t size() const;          // number of elements
  size_t item_bytes() const;
  template <typename T> bool holds() const { return descr == npy_descr<T>(); }
  // Typed view of the data; throws (naming `what`) if the dtype is not T.
  template <typename T> const T* data(const std::string& what) const;
  // Converts float32/float64/integer data to double (for inputs that accept several dtypes).
  std::vector<double> to_double(const std::string& what) const;
};

// Both refuse anything but one whole array: a bad magic or header, an unsupported dtype or
// Fortran order, a shape too large, data cut short or bytes after the data.
NpyArray read_npy(const std::string& path);
// The same from bytes in memory; `path` names them in errors.
NpyArray parse_npy(const std::vector<uint8_t>& file, const std::string& path);

// Writes atomically (temporary file + rename): a failed write leaves no half-written file.
void write_npy(const std::string& path, const std::string& descr, const std::vector<size_t>& shape,
               const void* data, size_t bytes);
template <typename T>
void write_npy(const std::string& path, const std::vector<size_t>& shape, const T* data) {
  size_t n = 1;
  for (size_t d : shape) n *= d;
  write_npy(path, npy_descr<T>(), shape, data, n * sizeof(T));
}

}  // namespace host
}  // namespace sf
