// Whole-file reads and atomic writes for host tools. Errors are std::runtime_error naming
// the path and the system's reason.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace sf {
namespace host {

std::vector<uint8_t> read_file(const std::string& path);
// CRC-32 of a whole file's bytes: detects damage to a file that carries no checksum of its own
// (the collect arrays). Not an identity of a slowfeat blob: every blob ends with the CRC-32 of
// what precedes it, and CRC-32 is linear, so the CRC-32 of any valid blob of a given length is
// the same constant (0x2144df1c).
uint32_t file_crc32(const std::string& path);
// The identity run directories pin their inputs by (a source model, a projection, an int8
// backbone, an evaluated checkpoint): FNV-1a (32 bits) of the bytes, which a blob's own
// trailer does not cancel. For a directory (a state_dict of .npy files), of its regular files'
// bytes in name order.
uint32_t content_id(const uint8_t* data, size_t bytes);
uint32_t content_id(const std::vector<uint8_t>& bytes);
uint32_t file_content_id(const std::string& path);
// Writes to "<path>.tmp-<pid>", flushes it to the disk (fsync), renames it over `path` and
// flushes the directory: readers never see a partial file, even after a crash or SIGKILL.
// Creates the missing parent directories first.
void write_file_atomic(const std::string& path, const void* data, size_t bytes);
void write_text_atomic(const std::string& path, const std::string& text);
// True for the name of a temporary file write_file_atomic leaves behind when it is killed
// before its rename ("<name>.tmp-<pid>"): nothing a reader should take for data.
bool is_atomic_write_leftover(const std::string& file_name);
// Creates a directory and its parents; fine if it exists.
void make_directories(const std::string& path);
// Creates `dir` if needed and proves a file can be written there (creates and removes a probe
// file); throws naming the directory and the system's reason otherwise. For commands that
// would otherwise compute for minutes before their first write fails.
void check_writable_directory(const std::string& dir);
// The system's reason for an errno value with its symbolic name, e.g. "File too large
// [EFBIG]": error messages name the errno so that a disk-full or permission failure is
// recognisable in any locale and in scripts.
std::string errno_text(int error);
// Appends one record (a line of a log such as episodes.csv) with a single write(2) and
// reports a short or failed write (disk full, file-size limit) naming the path: a record
// is either appended whole or the call throws.
void append_record(int fd, const std::string& path, const std::string& record);

}  // namespace host
}  // namespace sf
