// The main stack's overflow guard on the emulated Cortex-M7 (docs/firmware.md, "Stack guard").
//
// The linker script reserves __stack_size bytes at the top of RAM for the stack and, right
// below them, a guard of __stack_guard_size bytes that nothing is placed in. At reset:
//  - the stack is painted with a pattern, so that the deepest point ever reached can be
//    measured (stack_high_water_bytes()) and a canary word at the stack's bottom can be
//    checked at known points (the self-test's end, the return from main);
//  - MPU region 0 makes the guard no-access (privileged too) and execute-never, so the first
//    push or local store past the stack's bottom faults. The fault handlers move the stack
//    pointer back to the top of the stack before doing anything (the faulting one points
//    into the guard), report "stack overflow: ..." over semihosting and exit with
//    kStackOverflowExitStatus.
// The guard is at least as large as the largest stack frame the budget allows
// (budgets.txt: max_stack_frame_bytes), so a frame cannot step over it into .bss.
#pragma once

#include <cstddef>
#include <cstdint>

namespace sf {
namespace board {

// Exit status of an image whose stack overflowed (heap use is 99, a CPU fault 100 + n).
constexpr int kStackOverflowExitStatus = 98;

// Paints the unused stack and enables the MPU guard. Called once by the reset handler,
// before .data/.bss are initialised (it touches neither).
void stack_guard_init();

// True when the MPU guard is active (the MPU exists and region 0 is set up).
bool stack_guard_active();

// Deepest stack use since reset, in bytes from the stack's top (the painted words that were
// overwritten); a lower bound of the true peak only if a frame skipped words without writing.
size_t stack_high_water_bytes();
size_t stack_size_bytes();

// Ends the emulation with kStackOverflowExitStatus if the canary at the stack's bottom was
// overwritten (a write that reached the last bytes of the stack). `where` names the check
// point in the report.
void stack_canary_check(const char* where);

// The fault path: if the fault was caused by the stack (stacking error, an access inside the
// guard, or a stack pointer below the stack), reports it and exits; otherwise returns.
// `faulting_sp` is the main stack pointer at fault entry, `exception_name` e.g. "MemManage fault".
void stack_overflow_check_fault(uint32_t faulting_sp, const char* exception_name);

// Writes "0x" and 8 hex digits over semihosting.
void semihost_write_hex(uint32_t value);

}  // namespace board
}  // namespace sf
