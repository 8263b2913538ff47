// The controller self-test: runs every firmware_core suite on the emulated board and exits
// with 0 when all checks pass, 1 otherwise (QEMU returns that status to CTest).
// Built twice: once as is, once with SF_SELFTEST_DELIBERATE_FAILURE, which adds a check that
// must fail, so that a test of the harness proves failures reach CTest.
#include "check.h"
#include "semihosting.h"
#include "stack_guard.h"
#include "suites.h"

int main() {
  sf::selftest::Checker checker(sf::board::semihost_write);
  checker.print("slowfeat firmware self-test on mps2-an500 (Cortex-M7)\n");
  sf::selftest::run_all_suites(checker);
#ifdef SF_SELFTEST_DELIBERATE_FAILURE
  checker.begin_suite("harness.deliberate_failure");
  SF_CHECK(checker, 1 + 1 == 3);
#endif
  checker.print("selftest: ");
  checker.print_uint(checker.checks());
  checker.print(" checks, ");
  checker.print_uint(checker.failures());
  checker.print(" failures\n");
  // The deepest stack use of the whole run (painted words overwritten), against the stack
  // reserved in the linker script; the MPU guard below it turns an overflow into exit 98.
  checker.print("stack: ");
  checker.print_uint(sf::board::stack_high_water_bytes());
  checker.print(" of ");
  checker.print_uint(sf::board::stack_size_bytes());
  checker.print(sf::board::stack_guard_active() ? " bytes used, MPU guard active\n" : " bytes used, no MPU guard\n");
  return checker.failures() == 0 ? 0 : 1;
}
