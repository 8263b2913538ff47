#include "slowfeat/host/npy.h"

#include <cstring>
#include <map>
#include <stdexcept>

#include "slowfeat/host/files.h"

namespace sf {
namespace host {

template <> const char* npy_descr<float>() { return "<f4"; }
template <> const char* npy_descr<double>() { return "<f8"; }
template <> const char* npy_descr<uint8_t>() { return "|u1"; }
template <> const char* npy_descr<int8_t>() { return "|i1"; }
template <> const char* npy_descr<int16_t>() { return "<i2"; }
template <> const char* npy_descr<int32_t>() { return "<i4"; }
template <> const char* npy_descr<int64_t>() { return "<i8"; }
template <> const char* npy_descr<uint32_t>() { return "<u4"; }
template <> const char* npy_descr<uint64_t>() { return "<u8"; }
template <> const char* npy_descr<bool>() { return "|b1"; }

namespace {

size_t descr_item_bytes(const std::string& descr) {
  static const char* const kKnown[] = {"<f4", "<f8", "|u1", "|i1", "<i2", "<i4", "<i8", "<u4", "<u8", "|b1"};
  static const size_t kBytes[] = {4, 8, 1, 1, 2, 4, 8, 4, 8, 1};
  for (size_t i = 0; i < sizeof(kBytes) / sizeof(kBytes[0]); ++i)
    if (descr == kKnown[i]) return kBytes[i];
  return 0;
}

[[noreturn]] void fail(const std::string& path, const std::string& why) {
  throw std::runtime_error("'" + path + "' is not a readable .npy file: " + why);
}

// The header is a Python dict literal, e.g. {'descr': '<f4', 'fortran_order': False,
// 'shape': (3, 4), }: parsed as such (keys and values in order, each value a quoted string, a
// bare word or a tuple), so that a key's name inside another value cannot be mistaken for the
// key, a key given twice or an unknown key is refused, and nothing after the dict goes unread.
std::map<std::string, std::string> parse_header_dict(const std::string& header, const std::string& path) {
  size_t i = 0;
  auto skip = [&] {
    while (i < header.size() && (header[i] == ' ' || header[i] == '\t')) ++i;
  };
  auto quoted = [&](const char* what) {
    if (i >= header.size() || (header[i] != '\'' && header[i] != '"')) fail(path, std::string("header: expected a quoted ") + what);
    const char q = header[i];
    const size_t end = header.find(q, i + 1);
    if (end == std::string::npos) fail(path, std::string("header: unterminated ") + what);
    const std::string v = header.substr(i + 1, end - i - 1);
    i = end + 1;
    return v;
  };
  std::map<std::string, std::string> out;
  skip();
  if (i >= header.size() || header[i] != '{') fail(path, "header is not a dict");
  ++i;
  for (;;) {
    skip();
    if (i < header.size() && header[i] == '}') break;
    const std::string key = quoted("key");
    skip();
    if (i >= header.size() || header[i] != ':') fail(path, "header: no ':' after '" + key + "'");
    ++i;
    skip();
    std::string value;
    if (i < header.size() && (header[i] == '\'' || header[i] == '"')) {
      value = "'" + quoted("value") + "'";
    } else if (i < header.size() && header[i] == '(') {
      const size_t end = header.find(')', i);
      if (end == std::string::npos) fail(path, "malformed shape");
      value = header.substr(i, end - i + 1);
      i = end + 1;
    } else {
      const size_t start = i;
      while (i < header.size() && header[i] != ',' && header[i] != '}' && header[i] != ' ') ++i;
      value = header.substr(start, i - start);
    }
    if (key != "descr" && key != "fortran_order" && key != "shape") fail(path, "header: unknown key '" + key + "'");
    if (!out.emplace(key, value).second) fail(path, "header: key '" + key + "' given twice");
    skip();
    if (i < header.size() && header[i] == ',') {
      ++i;
      continue;
    }
    skip();
    if (i >= header.size() || header[i] != '}') fail(path, "header: expected ',' or '}' after '" + key + "'");
    break;
  }
  ++i;  // past '}'
  while (i < header.size() && (header[i] == ' ' || header[i] == '\n' || header[i] == '\t' || header[i] == '\0')) ++i;
  if (i != header.size()) fail(path, "header: text after the dict");
  for (const char* k : {"descr", "fortran_order", "shape"})
    if (!out.count(k)) fail(path, std::string("header has no '") + k + "'");
  return out;
}

}  // namespace

size_t NpyArray::size() const {
  size_t n = 1;
  for (size_t d : shape) n *= d;
  return n;
}

size_t NpyArray::item_bytes() const { return descr_item_bytes(descr); }

template <typename T>
const T* NpyArray::data(const std::string& what) const {
  if (!holds<T>())
    throw std::runtime_error(what + ": expected dtype " + npy_descr<T>() + ", found " + descr);
  return reinterpret_cast<const T*>(bytes.data());
}
template const float* NpyArray::data<float>(const std::string&) const;
template const double* NpyArray::data<double>(const std::string&) const;
template const uint8_t* NpyArray::data<uint8_t>(const std::string&) const;
template const int8_t* NpyArray::data<int8_t>(const std::string&) const;
template const int16_t* NpyArray::data<int16_t>(const std::string&) const;
template const int32_t* NpyArray::data<int32_t>(const std::string&) const;
template const int64_t* NpyArray::data<int64_t>(const std::string&) const;
template const uint32_t* NpyArray::data<uint32_t>(const std::string&) const;
template const uint64_t* NpyArray::data<uint64_t>(const std::string&) const;
template const bool* NpyArray::data<bool>(const std::string&) const;

std::vector<double> NpyArray::to_double(const std::string& what) const {
  std::vector<double> out(size());
  auto convert = [&](auto tag) {
    using T = decltype(tag);
    T v;
    for (size_t i = 0; i < out.size(); ++i) {
      std::memcpy(&v, bytes.data() + i * sizeof(T), sizeof(T));
      out[i] = static_cast<double>(v);
    }
  };
  if (descr == "<f4") convert(float{});
  else if (descr == "<f8") convert(double{});
  else if (descr == "|u1") convert(uint8_t{});
  else if (descr == "|i1") convert(int8_t{});
  else if (descr == "<i2") convert(int16_t{});
  else if (descr == "<i4") convert(int32_t{});
  else if (descr == "<i8") convert(int64_t{});
  else if (descr == "<u4") convert(uint32_t{});
  else if (descr == "<u8") convert(uint64_t{});
  else throw std::runtime_error(what + ": dtype " + descr + " is not numeric");
  return out;
}

NpyArray read_npy(const std::string& path) {
  const std::vector<uint8_t> file = read_file(path);
  return parse_npy(file, path);
}

NpyArray parse_npy(const std::vector<uint8_t>& file, const std::string& path) {
  if (file.size() < 10 || std::memcmp(file.data(), "\x93NUMPY", 6) != 0) fail(path, "no NUMPY magic");
  const int major = file[6];
  size_t header_len, header_start;
  if (major == 1) {
    header_len = static_cast<size_t>(file[8]) | (static_cast<size_t>(file[9]) << 8);
    header_start = 10;
  } else if (major == 2 || major == 3) {
    if (file.size() < 12) fail(path, "truncated header");
    header_len = static_cast<size_t>(file[8]) | (static_cast<size_t>(file[9]) << 8) |
                 (static_cast<size_t>(file[10]) << 16) | (static_cast<size_t>(file[11]) << 24);
    header_start = 12;
  } else {
    fail(path, "format version " + std::to_string(major) + " is not supported");
  }
  if (header_start + header_len > file.size()) fail(path, "truncated header");
  const std::string header(reinterpret_cast<const char*>(file.data() + header_start), header_len);

  const std::map<std::string, std::string> dict = parse_header_dict(header, path);
  NpyArray a;
  const std::string& descr = dict.at("descr");
  if (descr.size() < 2 || descr.front() != '\'') fail(path, "descr " + descr + " is not a string");
  a.descr = descr.substr(1, descr.size() - 2);
  if (a.descr == "<b1" || a.descr == "=b1") a.descr = "|b1";
  if (a.descr == "<u1" || a.descr == "=u1") a.descr = "|u1";
  if (a.descr == "<i1" || a.descr == "=i1") a.descr = "|i1";
  if (descr_item_bytes(a.descr) == 0)
    fail(path, "dtype '" + a.descr + "' is not supported (little-endian numeric types only)");
  const std::string& order = dict.at("fortran_order");
  if (order == "True") fail(path, "Fortran-order arrays are not supported (save with np.ascontiguousarray)");
  if (order != "False") fail(path, "fortran_order " + order + " is not True or False");
  const std::string& shape = dict.at("shape");
  if (shape.empty() || shape[0] != '(') fail(path, "shape " + shape + " is not a tuple");
  size_t i = 1;
  while (i < shape.size()) {
    while (i < shape.size() && (shape[i] == ' ' || shape[i] == ',')) ++i;
    if (i >= shape.size() || shape[i] == ')') break;
    // Digits only: std::stoull would also take a sign ("-1" reads as 2^64 - 1).
    if (shape[i] < '0' || shape[i] > '9') fail(path, "malformed shape " + shape);
    size_t used = 0;
    unsigned long long d;
    try {
      d = std::stoull(shape.substr(i), &used);
    } catch (const std::exception&) {
      fail(path, "malformed shape " + shape);
    }
    a.shape.push_back(static_cast<size_t>(d));
    i += used;
  }
  // The byte count, refusing shapes whose product overflows: a wrapped count would pass the
  // size check below while size() announces more elements than the data holds.
  size_t data_bytes = a.item_bytes();
  for (size_t d : a.shape)
    if (__builtin_mul_overflow(data_bytes, d, &data_bytes)) fail(path, "shape " + shape + " is too large");
  const size_t data_start = header_start + header_len;
  if (file.size() - data_start < data_bytes)
    fail(path, "data is truncated (" + std::to_string(file.size() - data_start) + " of " +
                   std::to_string(data_bytes) + " bytes)");
  if (file.size() - data_start > data_bytes)
    fail(path, std::to_string(file.size() - data_start - data_bytes) + " bytes after the end of the data (shape " +
                   shape + " holds " + std::to_string(data_bytes) + " bytes)");
  a.bytes.assign(file.begin() + static_cast<std::ptrdiff_t>(data_start),
                 file.begin() + static_cast<std::ptrdiff_t>(data_start + data_bytes));
  return a;
}

void write_npy(const std::string& path, const std::string& descr, const std::vector<size_t>& shape,
               const void* data, size_t bytes) {
  if (descr_item_bytes(descr) == 0) throw std::runtime_error("write_npy: unsupported dtype " + descr);
  std::string dims = "(";
  for (size_t d : shape) dims += std::to_string(d) + ", ";
  if (shape.size() > 1) dims.erase(dims.size() - 2);
  else if (shape.size() == 1) dims.erase(dims.size() - 1);
  dims += ")";
  std::string header = "{'descr': '" + descr + "', 'fortran_order': False, 'shape': " + dims + ", }";
  // Pad so that the data starts on a multiple of 64 bytes, ending the header with '\n'.
  const size_t total = 10 + header.size() + 1;
  header.append((64 - total % 64) % 64, ' ');
  header += '\n';
  std::vector<uint8_t> out(10 + header.size() + bytes);
  std::memcpy(out.data(), "\x93NUMPY\x01\x00", 8);
  out[8] = static_cast<uint8_t>(header.size() & 0xFF);
  out[9] = static_cast<uint8_t>(header.size() >> 8);
  std::memcpy(out.data() + 10, header.data(), header.size());
  if (bytes) std::memcpy(out.data() + 10 + header.size(), data, bytes);
  write_file_atomic(path, out.data(), out.size());
}

}  // namespace host
}  // namespace sf
