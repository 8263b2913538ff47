// Whole-file reads and atomic writes for host tools. Errors are std::runtime_error naming
// the path and the system's reason.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace sf {
namespace host {

std::vector<uint8_t> read_file(const std::string& path);
// Writes to "<path>.tmp-<pid>", flushes it to the disk (fsync), renames it over `path` and
// flushes the directory: readers never see a partial file, even after a crash or SIGKILL.
void write_file_atomic(const std::string& path, const void* data, size_t bytes);
void write_text_atomic(const std::string& path, const std::string& text);
// Creates a directory and its parents; fine if it exists.
void make_directories(const std::string& path);

}  // namespace host
}  // namespace sf
