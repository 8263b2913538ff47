// What every fuzz target asserts about a rejection: it is one of the two exception types the
// program turns into a clear error (std::runtime_error, std::invalid_argument) and its text
// names the input. Anything else (another exception type, a message without the file name, a
// crash or a sanitizer report) aborts, which libFuzzer reports with the input that did it.
#pragma once

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <stdexcept>
#include <string>

namespace sf {
namespace fuzz {

[[noreturn]] inline void fail(const std::string& why) {
  std::fprintf(stderr, "fuzz target: %s\n", why.c_str());
  std::abort();
}

// Runs `read`; returns true if it accepted the input, false if it rejected it clearly.
template <typename F>
bool accepted(F read, const std::string& must_name) {
  try {
    read();
    return true;
  } catch (const std::invalid_argument& e) {
    if (std::string(e.what()).find(must_name) == std::string::npos)
      fail("rejection does not name '" + must_name + "': " + e.what());
  } catch (const std::runtime_error& e) {
    if (std::string(e.what()).find(must_name) == std::string::npos)
      fail("rejection does not name '" + must_name + "': " + e.what());
  } catch (const std::exception& e) {
    fail(std::string("unclear rejection (an exception of another type): ") + e.what());
  }
  return false;
}

}  // namespace fuzz
}  // namespace sf
