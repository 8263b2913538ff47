#include "slowfeat/host/files.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <stdexcept>

#include "slowfeat/core/crc32.h"

namespace sf {
namespace host {

std::vector<uint8_t> read_file(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) throw std::runtime_error("cannot open '" + path + "': " + errno_text(errno));
  std::vector<uint8_t> bytes;
  uint8_t chunk[1 << 16];
  size_t n;
  while ((n = std::fread(chunk, 1, sizeof(chunk), f)) > 0) bytes.insert(bytes.end(), chunk, chunk + n);
  const bool failed = std::ferror(f) != 0;
  std::fclose(f);
  if (failed) throw std::runtime_error("error reading '" + path + "'");
  return bytes;
}

uint32_t file_crc32(const std::string& path) {
  const std::vector<uint8_t> b = read_file(path);
  return crc32(b.data(), b.size());
}

namespace {
constexpr uint32_t kFnvOffset = 2166136261u, kFnvPrime = 16777619u;
uint32_t fnv1a(uint32_t h, const uint8_t* data, size_t bytes) {
  for (size_t i = 0; i < bytes; ++i) h = (h ^ data[i]) * kFnvPrime;
  return h;
}
}  // namespace

uint32_t content_id(const uint8_t* data, size_t bytes) { return fnv1a(kFnvOffset, data, bytes); }
uint32_t content_id(const std::vector<uint8_t>& bytes) { return content_id(bytes.data(), bytes.size()); }

uint32_t file_content_id(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_directory(path, ec)) return content_id(read_file(path));
  std::vector<std::string> names;
  for (const std::filesystem::directory_entry& e : std::filesystem::directory_iterator(path))
    if (e.is_regular_file()) names.push_back(e.path().string());
  std::sort(names.begin(), names.end());
  uint32_t h = kFnvOffset;
  for (const std::string& n : names) {
    const std::vector<uint8_t> b = read_file(n);
    h = fnv1a(h, b.data(), b.size());
  }
  return h;
}

bool is_atomic_write_leftover(const std::string& file_name) {
  const size_t at = file_name.rfind(".tmp-");
  if (at == std::string::npos || at == 0 || at + 5 == file_name.size()) return false;
  for (size_t i = at + 5; i < file_name.size(); ++i)
    if (file_name[i] < '0' || file_name[i] > '9') return false;
  return true;
}

void write_file_atomic(const std::string& path, const void* data, size_t bytes) {
  // Temporary name in the same directory, data flushed to the disk, then a rename (atomic on
  // POSIX) and a flush of the directory entry: after a crash or SIGKILL at any moment the path
  // holds either the old file or the complete new one. Missing parent directories are created
  // (one rule for every output, --out a/b.npy as much as --out DIR).
  const std::filesystem::path parent = std::filesystem::path(path).parent_path();
  if (!parent.empty()) make_directories(parent.string());
  const std::string tmp = path + ".tmp-" + std::to_string(::getpid());
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw std::runtime_error("cannot create '" + tmp + "': " + errno_text(errno));
  const uint8_t* p = static_cast<const uint8_t*>(data);
  size_t left = bytes;
  int error = 0;
  while (left > 0) {
    const ssize_t n = ::write(fd, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      error = errno;
      break;
    }
    p += n;
    left -= static_cast<size_t>(n);
  }
  if (!error && ::fsync(fd) != 0) error = errno;
  if (::close(fd) != 0 && !error) error = errno;
  if (error) {
    ::unlink(tmp.c_str());
    throw std::runtime_error("cannot write '" + path + "': " + errno_text(error));
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string reason = errno_text(errno);
    ::unlink(tmp.c_str());
    throw std::runtime_error("cannot move '" + tmp + "' to '" + path + "': " + reason);
  }
  const std::string dir = std::filesystem::path(path).parent_path().string();
  const int dfd = ::open(dir.empty() ? "." : dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd >= 0) {
    ::fsync(dfd);
    ::close(dfd);
  }
}

void write_text_atomic(const std::string& path, const std::string& text) {
  write_file_atomic(path, text.data(), text.size());
}

void make_directories(const std::string& path) {
  std::error_code ec;
  std::filesystem::create_directories(path, ec);
  if (ec) throw std::runtime_error("cannot create directory '" + path + "': " + errno_text(ec.value()));
}

void check_writable_directory(const std::string& dir) {
  make_directories(dir);
  const std::string probe = dir + "/.write-probe-" + std::to_string(::getpid());
  const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw std::runtime_error("cannot write into '" + dir + "': " + errno_text(errno));
  ::close(fd);
  ::unlink(probe.c_str());
}

std::string errno_text(int error) {
  const char* name = ::strerrorname_np(error);
  return std::string(std::strerror(error)) + " [" + (name ? name : "errno " + std::to_string(error)) + "]";
}

void append_record(int fd, const std::string& path, const std::string& record) {
  ssize_t n;
  do {
    n = ::write(fd, record.data(), record.size());
  } while (n < 0 && errno == EINTR);
  if (n < 0) throw std::runtime_error("cannot append to '" + path + "': " + errno_text(errno));
  if (static_cast<size_t>(n) != record.size()) {
    // A short write (the disk filled up, or the file-size limit was reached, mid-record):
    // take the partial record back so that the log keeps whole lines only.
    (void)!::ftruncate(fd, ::lseek(fd, 0, SEEK_END) - n);
    throw std::runtime_error("cannot append to '" + path + "': short write (" + std::to_string(n) + " of " +
                             std::to_string(record.size()) + " bytes; disk full or file-size limit?)");
  }
}

}  // namespace host
}  // namespace sf
