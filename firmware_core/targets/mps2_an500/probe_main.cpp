// Probes of the board's failure paths, one per build (SF_PROBE_*): each must end the emulation
// with its own exit status, which tests of the harness check. Without them a broken fault
// handler or heap trap would turn a real failure into a hang or a silent pass.
#include <cstdint>
#include <cstdlib>

#include "semihosting.h"

#if defined(SF_PROBE_STACK_OVERFLOW) || defined(SF_PROBE_STACK_OVERFLOW_HARDFAULT)
namespace {
// The recursion depth limit lives in a volatile so that the compiler can neither prove the
// recursion endless (and warn) nor turn it into a loop; nothing sets it below the maximum.
volatile uint32_t g_depth_limit = UINT32_MAX;
// Each level keeps a 256-byte frame alive across the call (the sum after it needs it).
__attribute__((noinline)) uint32_t recurse(uint32_t depth) {
  volatile uint8_t frame[256];
  for (uint32_t i = 0; i < sizeof frame; ++i) frame[i] = static_cast<uint8_t>(depth + i);
  if (depth >= g_depth_limit) return frame[0];
  return recurse(depth + 1) + frame[depth % sizeof frame];
}
}  // namespace
#endif

int main() {
#if defined(SF_PROBE_HEAP)
  // Any heap use must trap (exit 99).
  volatile size_t bytes = 16;
  void* p = std::malloc(bytes);
  sf::board::semihost_write(p ? "malloc returned memory\n" : "malloc returned null\n");
  return 0;
#elif defined(SF_PROBE_USAGE_FAULT)
  // An undefined instruction raises UsageFault (exit 106).
  __asm__ volatile(".short 0xde00");  // udf #0
  return 0;
#elif defined(SF_PROBE_STACK_OVERFLOW)
  // Unbounded recursion must hit the MPU guard below the stack and report it (exit 98).
  sf::board::semihost_write("recursing until the stack overflows\n");
  return static_cast<int>(recurse(0));
#elif defined(SF_PROBE_STACK_OVERFLOW_HARDFAULT)
  // The same with the MemManage handler disabled (SHCSR.MEMFAULTENA = 0): the fault escalates
  // to HardFault, which must report the overflow too (exit 98).
  *reinterpret_cast<volatile uint32_t*>(0xE000ED24u) &= ~(1u << 16);
  sf::board::semihost_write("recursing until the stack overflows, MemManage disabled\n");
  return static_cast<int>(recurse(0));
#elif defined(SF_PROBE_STACK_CANARY)
  // A write into the stack's last bytes that the MPU does not see (as on a board without an
  // MPU) must be caught by the canary check after main returns (exit 98).
  extern uint32_t __stack_limit;
  *static_cast<volatile uint32_t*>(&__stack_limit) = 0;
  return 0;
#elif defined(SF_PROBE_EXIT_STATUS)
  // The exit status passes through unchanged.
  return 42;
#else
#error "define one SF_PROBE_* macro"
#endif
}
