// The heap trap of firmware images (CMake target slowfeat::heap_trap, source
// firmware_core/targets/heap_trap.cpp). An image linked with it has no working allocator:
// malloc, calloc, realloc and newlib's _malloc_r (operator new calls malloc) are wrapped at
// link time (-Wl,--wrap=...) and each call ends in sf_heap_trap(), so firmware that allocates
// after all fails on its first allocation instead of drifting into a heap.
#pragma once

extern "C" {
// Called with the name of the allocator that was reached ("malloc", ...) and the return
// address of that call (who allocated: the image's own code, newlib's stdio, operator new,
// firmware_core; `arm-none-eabi-addr2line -f -e IMAGE.elf ADDRESS` names it; null when
// unknown); must not return. The default executes an undefined instruction (UsageFault, or
// HardFault when UsageFault is disabled) on any Cortex-M. A board defines its own to report
// the event, e.g. the mps2-an500 startup prints both and ends the emulation with status 99.
[[noreturn]] void sf_heap_trap(const char* what, const void* caller);
}
