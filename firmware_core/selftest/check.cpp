#include "check.h"

namespace sf {
namespace selftest {

void Checker::begin_suite(const char* name) {
  suite_ = name;
  sink_("suite ");
  sink_(name);
  sink_("\n");
}

bool Checker::check(bool ok, const char* expr, const char* file, int line) {
  ++checks_;
  if (ok) return true;
  ++failures_;
  sink_("FAIL ");
  sink_(suite_);
  sink_(": ");
  sink_(expr);
  sink_(" (");
  sink_(file);
  sink_(":");
  print_uint(static_cast<uint64_t>(line));
  sink_(")\n");
  return false;
}

bool Checker::check_near(double a, double b, double tol, const char* expr, const char* file, int line) {
  const double diff = a > b ? a - b : b - a;
  const bool ok = diff <= tol;  // false for NaN, as wanted
  if (!check(ok, expr, file, line)) {
    sink_("  values: ");
    print_float(a);
    sink_(" vs ");
    print_float(b);
    sink_(" (tolerance ");
    print_float(tol);
    sink_(")\n");
  }
  return ok;
}

void Checker::print_uint(uint64_t value) const {
  char buf[24];
  int i = 23;
  buf[i] = '\0';
  do {
    buf[--i] = static_cast<char>('0' + value % 10);
    value /= 10;
  } while (value != 0 && i > 0);
  sink_(buf + i);
}

void Checker::print_float(double value) const {
  if (value != value) {
    sink_("nan");
    return;
  }
  if (value < 0) {
    sink_("-");
    value = -value;
  }
  if (value > 1e18) {
    sink_("inf-or-huge");
    return;
  }
  // Six significant digits in fixed or scientific form.
  int exponent = 0;
  if (value != 0.0) {
    while (value >= 10.0) { value /= 10.0; ++exponent; }
    while (value < 1.0) { value *= 10.0; --exponent; }
  }
  uint64_t digits = static_cast<uint64_t>(value * 100000.0 + 0.5);
  if (digits >= 1000000) { digits /= 10; ++exponent; }
  char buf[16];
  buf[0] = static_cast<char>('0' + digits / 100000);
  buf[1] = '.';
  for (int k = 0; k < 5; ++k) {
    uint64_t p = 1;
    for (int j = 0; j < 4 - k; ++j) p *= 10;
    buf[2 + k] = static_cast<char>('0' + (digits / p) % 10);
  }
  buf[7] = '\0';
  sink_(buf);
  if (exponent != 0) {
    sink_("e");
    if (exponent < 0) { sink_("-"); exponent = -exponent; }
    print_uint(static_cast<uint64_t>(exponent));
  }
}

}  // namespace selftest
}  // namespace sf
