#include "stack_guard.h"

#include "semihosting.h"

extern "C" {
// Linker script symbols (mps2_an500.ld): only their addresses mean something.
extern uint32_t __stack_top;
extern uint32_t __stack_limit;
extern uint32_t __stack_guard_start;
}

namespace sf {
namespace board {

namespace {

// Stack paint: a value no pointer into RAM or flash and no small integer takes, so an
// overwritten word is recognised with near certainty.
constexpr uint32_t kStackPaint = 0x5AC0FFEEu;
// Words at the stack's bottom that make up the canary.
constexpr size_t kCanaryWords = 8;
// The painter stops this far below its own stack pointer (its frame and the reset handler's).
constexpr uintptr_t kPaintMargin = 64;

// ARMv7-M system control block and PMSAv7 MPU registers.
volatile uint32_t& reg(uintptr_t address) { return *reinterpret_cast<volatile uint32_t*>(address); }
constexpr uintptr_t kCfsr = 0xE000ED28u;   // configurable fault status (MMFSR = bits 7:0)
constexpr uintptr_t kMmfar = 0xE000ED34u;  // MemManage fault address
constexpr uintptr_t kMpuType = 0xE000ED90u;
constexpr uintptr_t kMpuCtrl = 0xE000ED94u;
constexpr uintptr_t kMpuRnr = 0xE000ED98u;
constexpr uintptr_t kMpuRbar = 0xE000ED9Cu;
constexpr uintptr_t kMpuRasr = 0xE000EDA0u;
constexpr uint32_t kMmfsrMstkerr = 1u << 4;     // fault while stacking for exception entry
constexpr uint32_t kMmfsrMlsperr = 1u << 5;     // fault during lazy FP state preservation
constexpr uint32_t kMmfsrMmarvalid = 1u << 7;   // MMFAR holds the faulting address
constexpr uint32_t kMpuCtrlEnable = 1u << 0;
constexpr uint32_t kMpuCtrlPrivdefena = 1u << 2;  // default map for everything else
constexpr uint32_t kRasrXn = 1u << 28;            // execute-never; AP (bits 26:24) = 0: no access

uintptr_t addr(const uint32_t* symbol) { return reinterpret_cast<uintptr_t>(symbol); }
uintptr_t stack_top() { return addr(&__stack_top); }
uintptr_t stack_limit() { return addr(&__stack_limit); }
uintptr_t guard_start() { return addr(&__stack_guard_start); }

uint32_t current_sp() {
  uint32_t sp;
  __asm__ volatile("mov %0, sp" : "=r"(sp));
  return sp;
}

// log2 of a power of two.
uint32_t log2_exact(uintptr_t n) {
  uint32_t l = 0;
  while ((uintptr_t{1} << l) < n) ++l;
  return l;
}

// "stack overflow: <source><cause> (sp ..., access at ...; stack ..., guard from ...)", exit.
[[noreturn]] void report_overflow(const char* source, const char* cause, uint32_t sp, bool have_address,
                                  uint32_t address) {
  semihost_write("stack overflow: ");
  semihost_write(source);
  semihost_write(cause);
  semihost_write(" (sp ");
  semihost_write_hex(sp);
  if (have_address) {
    semihost_write(", access at ");
    semihost_write_hex(address);
  }
  semihost_write("; stack ");
  semihost_write_hex(static_cast<uint32_t>(stack_limit()));
  semihost_write("..");
  semihost_write_hex(static_cast<uint32_t>(stack_top()));
  semihost_write(", guard from ");
  semihost_write_hex(static_cast<uint32_t>(guard_start()));
  semihost_write(")\n");
  semihost_exit(kStackOverflowExitStatus);
}

}  // namespace

void semihost_write_hex(uint32_t value) {
  char text[11] = {'0', 'x'};
  for (int i = 0; i < 8; ++i) text[2 + i] = "0123456789abcdef"[(value >> (28 - 4 * i)) & 0xFu];
  text[10] = '\0';
  semihost_write(text);
}

void stack_guard_init() {
  // Paint from the bottom of the stack up to just below the frames already in use.
  volatile uint32_t* word = reinterpret_cast<volatile uint32_t*>(stack_limit());
  volatile uint32_t* const end = reinterpret_cast<volatile uint32_t*>((current_sp() - kPaintMargin) & ~uintptr_t{3});
  for (; word < end; ++word) *word = kStackPaint;

  // MPU region 0: the guard, no access for anyone, never executed. PMSAv7 wants a
  // power-of-two size >= 32 bytes and a base aligned to it (the linker script asserts both).
  if (((reg(kMpuType) >> 8) & 0xFFu) == 0) return;  // no MPU: the canary is the only check
  const uintptr_t guard_bytes = stack_limit() - guard_start();
  reg(kMpuRnr) = 0;
  reg(kMpuRbar) = static_cast<uint32_t>(guard_start());
  reg(kMpuRasr) = kRasrXn | ((log2_exact(guard_bytes) - 1u) << 1) | 1u;
  // HFNMIENA stays 0: HardFault and NMI handlers run with the MPU off, so a fault escalated
  // from a handler whose stack is in the guard can still report.
  reg(kMpuCtrl) = kMpuCtrlEnable | kMpuCtrlPrivdefena;
  __asm__ volatile("dsb\n isb" ::: "memory");
}

bool stack_guard_active() { return (reg(kMpuCtrl) & kMpuCtrlEnable) != 0; }

size_t stack_size_bytes() { return stack_top() - stack_limit(); }

size_t stack_high_water_bytes() {
  const uint32_t* word = reinterpret_cast<const uint32_t*>(stack_limit());
  const uint32_t* const top = reinterpret_cast<const uint32_t*>(stack_top());
  while (word < top && *word == kStackPaint) ++word;
  return static_cast<size_t>(stack_top() - reinterpret_cast<uintptr_t>(word));
}

void stack_canary_check(const char* where) {
  const uint32_t* canary = reinterpret_cast<const uint32_t*>(stack_limit());
  for (size_t i = 0; i < kCanaryWords; ++i) {
    if (canary[i] != kStackPaint) {
      report_overflow(where, ": the canary at the stack's bottom was overwritten", current_sp(), true,
                      static_cast<uint32_t>(reinterpret_cast<uintptr_t>(canary + i)));
    }
  }
}

void stack_overflow_check_fault(uint32_t faulting_sp, const char* exception_name) {
  const uint32_t mmfsr = reg(kCfsr) & 0xFFu;
  const uint32_t mmfar = reg(kMmfar);
  const bool address_in_guard =
      (mmfsr & kMmfsrMmarvalid) != 0 && mmfar >= guard_start() && mmfar < stack_limit();
  if (address_in_guard) {
    report_overflow(exception_name, " on an access inside the stack guard", faulting_sp, true, mmfar);
  }
  if ((mmfsr & (kMmfsrMstkerr | kMmfsrMlsperr)) != 0) {
    report_overflow(exception_name, " while stacking the exception frame", faulting_sp, false, 0);
  }
  if (faulting_sp < stack_limit()) {
    report_overflow(exception_name, " with the stack pointer below the stack", faulting_sp, false, 0);
  }
}

}  // namespace board
}  // namespace sf
