#include "npy_stream.h"

#include <cstring>

#include "semihosting.h"

namespace sf {
namespace board {

namespace {

const char* find(const char* hay, const char* needle) {
  const size_t n = std::strlen(needle);
  for (; *hay; ++hay)
    if (std::strncmp(hay, needle, n) == 0) return hay + n;
  return nullptr;
}

// Parses "(a, b, c)" into dims; returns the count (0 on error).
int parse_shape(const char* p, uint32_t* dims, int max_dims) {
  while (*p == ' ') ++p;
  if (*p++ != '(') return 0;
  int n = 0;
  for (;;) {
    while (*p == ' ' || *p == ',') ++p;
    if (*p == ')') return n;
    if (*p < '0' || *p > '9' || n == max_dims) return 0;
    uint64_t v = 0;
    while (*p >= '0' && *p <= '9') v = v * 10 + static_cast<uint64_t>(*p++ - '0');
    if (v > 0xffffffffu) return 0;
    dims[n++] = static_cast<uint32_t>(v);
  }
}

}  // namespace

bool NpyStream::open(const char* path) {
  close();
  handle_ = semihost_open(path, "rb");
  if (handle_ < 0) {
    error_ = "cannot open the file";
    return false;
  }
  uint8_t pre[10];
  if (semihost_read(handle_, pre, 10) != 0 || std::memcmp(pre, "\x93NUMPY", 6) != 0 || pre[6] != 1) {
    error_ = "not a version-1 .npy file";
    close();
    return false;
  }
  const uint32_t header_len = pre[8] | (static_cast<uint32_t>(pre[9]) << 8);
  char header[512];
  if (header_len >= sizeof(header) || semihost_read(handle_, header, header_len) != 0) {
    error_ = ".npy header too long or truncated";
    close();
    return false;
  }
  header[header_len] = '\0';
  const char* descr = find(header, "'descr': '");
  const char* shape = find(header, "'shape': ");
  const char* fortran = find(header, "'fortran_order': ");
  if (!descr || !shape || !fortran || std::strncmp(fortran, "False", 5) != 0) {
    error_ = ".npy header without descr/shape, or Fortran order";
    close();
    return false;
  }
  struct Kind {
    const char* descr;
    NpyType type;
    uint32_t bytes;
  };
  static const Kind kinds[] = {{"|u1'", NpyType::kU8, 1}, {"<i4'", NpyType::kI32, 4}, {"<f4'", NpyType::kF32, 4},
                               {"<f8'", NpyType::kF64, 8}, {"|b1'", NpyType::kBool, 1}};
  bool known = false;
  for (const Kind& k : kinds) {
    if (std::strncmp(descr, k.descr, std::strlen(k.descr)) == 0) {
      type_ = k.type;
      item_bytes_ = k.bytes;
      known = true;
    }
  }
  uint32_t dims[4];
  const int rank = parse_shape(shape, dims, 4);
  if (!known || rank < 1) {
    error_ = ".npy dtype not one of u1, i4, f4, f8, b1, or a bad shape";
    close();
    return false;
  }
  rows_ = dims[0];
  uint64_t per = item_bytes_;
  for (int i = 1; i < rank; ++i) per *= dims[i];
  if (per > 0x7fffffffu) {
    error_ = ".npy rows too large";
    close();
    return false;
  }
  row_bytes_ = static_cast<uint32_t>(per);
  read_ = 0;
  return true;
}

void NpyStream::close() {
  if (handle_ >= 0) (void)semihost_close(handle_);
  handle_ = -1;
}

bool NpyStream::read_row(void* out) {
  if (handle_ < 0 || read_ >= rows_) return false;
  if (semihost_read(handle_, out, row_bytes_) != 0) {
    error_ = "short read";
    return false;
  }
  ++read_;
  return true;
}

bool NpyStream::read_scalar(double* value) {
  uint8_t b[8];
  if (row_bytes_ != item_bytes_ || !read_row(b)) return false;
  switch (type_) {
    case NpyType::kU8: case NpyType::kBool: *value = b[0]; return true;
    case NpyType::kI32: { int32_t v; std::memcpy(&v, b, 4); *value = v; return true; }
    case NpyType::kF32: { float v; std::memcpy(&v, b, 4); *value = v; return true; }
    case NpyType::kF64: { double v; std::memcpy(&v, b, 8); *value = v; return true; }
  }
  return false;
}

}  // namespace board
}  // namespace sf
