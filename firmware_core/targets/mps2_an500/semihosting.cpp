#include "semihosting.h"

#include <cstdint>

namespace sf {
namespace board {

namespace {

constexpr int kSysWrite0 = 0x04;
constexpr int kSysExitExtended = 0x20;
constexpr uint32_t kAdpStoppedApplicationExit = 0x20026;

int semihost_call(int op, const void* arg) {
  register int r0 __asm__("r0") = op;
  register const void* r1 __asm__("r1") = arg;
  __asm__ volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
  return r0;
}

}  // namespace

void semihost_write(const char* text) { (void)semihost_call(kSysWrite0, text); }

void semihost_exit(int status) {
  // The parameter block {reason, subcode}: QEMU exits with `subcode` for an application exit.
  const uint32_t block[2] = {kAdpStoppedApplicationExit, static_cast<uint32_t>(status)};
  (void)semihost_call(kSysExitExtended, block);
  for (;;) {
  }
}

}  // namespace board
}  // namespace sf
