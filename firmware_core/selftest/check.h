// A minimal check harness shared by the controller self-test and the host tests. Suites are
// plain functions `void run_xxx_checks(sf::selftest::Checker&)`; the same source runs on the
// emulated Cortex-M7 (output through semihosting) and on the host (inside a GoogleTest).
// No heap, no exceptions, no stdio: the Checker forwards text to a caller-provided sink.
#pragma once

#include <cstddef>
#include <cstdint>

namespace sf {
namespace selftest {

// Writes a NUL-terminated string somewhere (semihosting on the board, stdout on the host).
using TextSink = void (*)(const char* text);

class Checker {
 public:
  explicit Checker(TextSink sink) : sink_(sink) {}

  // Starts a named group of checks; failures are reported with the group name.
  void begin_suite(const char* name);
  // Records one check; on failure prints "FAIL suite: expr (file:line)".
  bool check(bool ok, const char* expr, const char* file, int line);
  // Like check(), for |a - b| <= tol, printing both values on failure.
  bool check_near(double a, double b, double tol, const char* expr, const char* file, int line);
  void print(const char* text) const { sink_(text); }
  void print_uint(uint64_t value) const;
  void print_float(double value) const;  // printf("%.6g")-like, without libc's printf

  uint32_t checks() const { return checks_; }
  uint32_t failures() const { return failures_; }

 private:
  TextSink sink_;
  const char* suite_ = "";
  uint32_t checks_ = 0;
  uint32_t failures_ = 0;
};

}  // namespace selftest
}  // namespace sf

#define SF_CHECK(checker, cond) (checker).check((cond), #cond, __FILE__, __LINE__)
#define SF_CHECK_NEAR(checker, a, b, tol) \
  (checker).check_near((a), (b), (tol), #a " ~= " #b, __FILE__, __LINE__)
