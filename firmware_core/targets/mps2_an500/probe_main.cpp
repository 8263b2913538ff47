// Probes of the board's failure paths, one per build (SF_PROBE_*): each must end the emulation
// with its own exit status, which tests of the harness check. Without them a broken fault
// handler or heap trap would turn a real failure into a hang or a silent pass.
#include <cstdint>
#include <cstdlib>

#include "semihosting.h"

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
#elif defined(SF_PROBE_EXIT_STATUS)
  // The exit status passes through unchanged.
  return 42;
#else
#error "define one SF_PROBE_* macro"
#endif
}
