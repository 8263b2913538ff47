// Startup for the emulated Cortex-M7 (MPS2 AN500): vector table, reset handler, fault
// handlers, the stack guard (stack_guard.h) and the heap trap. Every fault ends the emulation
// with status 100 + exception number (98 for a stack overflow), so a crash on the controller
// is a failed test, never a hang.
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "semihosting.h"
#include "stack_guard.h"
#include "slowfeat/core/heap_trap.h"

extern "C" {
extern uint32_t __stack_top;
extern uint32_t __data_start, __data_end, __data_load, __bss_start, __bss_end;
void __libc_init_array();
int sf_call_main(void);  // call_main.c: C++ may not call main itself
void Reset_Handler();
// newlib's __libc_init_array calls these; with -nostartfiles nobody else provides them.
void _init() {}
void _fini() {}
}

namespace {

constexpr int kFaultExitBase = 100;
constexpr int kHeapExitStatus = 99;

[[noreturn]] void fault_exit(int exception_number, const char* name) {
  sf::board::semihost_write("FATAL: ");
  sf::board::semihost_write(name);
  sf::board::semihost_write(" on the controller\n");
  sf::board::semihost_exit(kFaultExitBase + exception_number);
}

void nmi_handler() { fault_exit(2, "NMI"); }
void bus_fault_handler() { fault_exit(5, "BusFault"); }
void usage_fault_handler() { fault_exit(6, "UsageFault"); }
void unexpected_handler() { fault_exit(15, "unexpected interrupt"); }

using Handler = void (*)();

}  // namespace

// MemManage and HardFault are where a stack overflow lands, with the stack pointer inside the
// guard: any push there faults again (and a fault in HardFault locks the core up). So their
// entry points are naked: they pass the faulting stack pointer on and restart the stack at
// its top (the program is ending; the frames there are not needed) before any C++ runs.
extern "C" {
__attribute__((used)) void sf_mem_manage_report(uint32_t faulting_sp) {
  sf::board::stack_overflow_check_fault(faulting_sp, "MemManage fault");
  fault_exit(4, "MemManage fault");
}
__attribute__((used)) void sf_hard_fault_report(uint32_t faulting_sp) {
  sf::board::stack_overflow_check_fault(faulting_sp, "HardFault");
  fault_exit(3, "HardFault");
}
__attribute__((naked)) void sf_mem_manage_entry() {
  __asm__(
      "mrs r0, msp\n"
      "movw r1, #:lower16:__stack_top\n"
      "movt r1, #:upper16:__stack_top\n"
      "mov sp, r1\n"
      "b sf_mem_manage_report\n");
}
__attribute__((naked)) void sf_hard_fault_entry() {
  __asm__(
      "mrs r0, msp\n"
      "movw r1, #:lower16:__stack_top\n"
      "movt r1, #:upper16:__stack_top\n"
      "mov sp, r1\n"
      "b sf_hard_fault_report\n");
}
}

// The vector table: initial stack pointer, then handlers (exceptions 1..15, 16 IRQs unused).
extern "C" __attribute__((section(".isr_vector"), used)) const Handler g_vector_table[32] = {
    reinterpret_cast<Handler>(&__stack_top),
    Reset_Handler,
    nmi_handler,
    sf_hard_fault_entry,
    sf_mem_manage_entry,
    bus_fault_handler,
    usage_fault_handler,
    unexpected_handler, unexpected_handler, unexpected_handler, unexpected_handler,  // reserved
    unexpected_handler,                                                              // SVCall
    unexpected_handler, unexpected_handler,                                          // debug, reserved
    unexpected_handler,                                                              // PendSV
    unexpected_handler,                                                              // SysTick
    unexpected_handler, unexpected_handler, unexpected_handler, unexpected_handler,
    unexpected_handler, unexpected_handler, unexpected_handler, unexpected_handler,
    unexpected_handler, unexpected_handler, unexpected_handler, unexpected_handler,
    unexpected_handler, unexpected_handler, unexpected_handler, unexpected_handler,
};

extern "C" void Reset_Handler() {
  // Enable CP10/CP11 (the FPU) before any floating-point instruction runs.
  volatile uint32_t* const cpacr = reinterpret_cast<volatile uint32_t*>(0xE000ED88u);
  *cpacr |= (0xFu << 20);
  __asm__ volatile("dsb\n isb" ::: "memory");
  // Paint the stack and arm the MPU guard below it first: it uses no .data or .bss.
  sf::board::stack_guard_init();
  // Enable the MemManage, BusFault and UsageFault handlers (SHCSR) so that each fault gets
  // its own exit code instead of escalating to HardFault; trap divide by zero (CCR.DIV_0_TRP).
  volatile uint32_t* const shcsr = reinterpret_cast<volatile uint32_t*>(0xE000ED24u);
  *shcsr |= (1u << 16) | (1u << 17) | (1u << 18);
  volatile uint32_t* const ccr = reinterpret_cast<volatile uint32_t*>(0xE000ED14u);
  *ccr |= (1u << 4);

  const size_t data_bytes = static_cast<size_t>(reinterpret_cast<uint8_t*>(&__data_end) -
                                                reinterpret_cast<uint8_t*>(&__data_start));
  std::memcpy(&__data_start, &__data_load, data_bytes);
  const size_t bss_bytes = static_cast<size_t>(reinterpret_cast<uint8_t*>(&__bss_end) -
                                               reinterpret_cast<uint8_t*>(&__bss_start));
  std::memset(&__bss_start, 0, bss_bytes);
  __libc_init_array();
  const int status = sf_call_main();
  sf::board::stack_canary_check("return from main");
  sf::board::semihost_exit(status);
}

// Heap policy: images link the heap trap (slowfeat/core/heap_trap.h), which sends every
// allocation here; _sbrk refuses memory for anything that slips past the wrapped entry points.
extern "C" {
void sf_heap_trap(const char* what, const void* caller) {
  // The caller's address in hex without printf (stdio would allocate, the thing trapped here).
  char hex[11] = "0x00000000";
  uintptr_t a = reinterpret_cast<uintptr_t>(caller);
  for (int i = 9; i >= 2; --i, a >>= 4) hex[i] = "0123456789abcdef"[a & 0xF];
  sf::board::semihost_write("FATAL: heap use on the controller: ");
  sf::board::semihost_write(what);
  sf::board::semihost_write(" called from ");
  sf::board::semihost_write(hex);
  sf::board::semihost_write(". Something in this image allocated (firmware_core does not after init; newlib's printf"
                            " family and operator new do): arm-none-eabi-addr2line -f -e IMAGE.elf ");
  sf::board::semihost_write(hex);
  sf::board::semihost_write(" names the caller\n");
  sf::board::semihost_exit(kHeapExitStatus);
}
void* _sbrk(ptrdiff_t) { sf_heap_trap("_sbrk", __builtin_return_address(0)); }
}
