// The heap trap of firmware images (CMake target slowfeat::heap_trap, source
// firmware_core/targets/heap_trap.cpp). An image linked with it has no working allocator:
// malloc, calloc, realloc and newlib's _malloc_r (operator new calls malloc) are wrapped at
// link time (-Wl,--wrap=...) and each call ends in sf_heap_trap(), so firmware that allocates
// after all fails on its first allocation instead of drifting into a heap.
#pragma once

extern "C" {
// Called with the name of the allocator that was reached ("malloc", ...); must not return.
// The default executes an undefined instruction (UsageFault, or HardFault when UsageFault is
// disabled) on any Cortex-M. A board defines its own to report the event, e.g. the mps2-an500
// startup ends the emulation with exit status 99.
[[noreturn]] void sf_heap_trap(const char* what);
}
