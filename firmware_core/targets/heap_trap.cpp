// The heap trap (see slowfeat/core/heap_trap.h): the --wrap targets of the allocator entry
// points, linked into an image as objects (not from an archive) so that the wrapped references
// in newlib, which the linker meets after every archive of the image, still find them.
#include "slowfeat/core/heap_trap.h"

#include <cstddef>

extern "C" {

// Weak: a board's own definition replaces it.
__attribute__((weak)) void sf_heap_trap(const char* /*what*/, const void* /*caller*/) { __builtin_trap(); }

// Each wrapper passes its own return address: the instruction after the call that allocated.
void* __wrap_malloc(size_t) { sf_heap_trap("malloc", __builtin_return_address(0)); }
void* __wrap_calloc(size_t, size_t) { sf_heap_trap("calloc", __builtin_return_address(0)); }
void* __wrap_realloc(void*, size_t) { sf_heap_trap("realloc", __builtin_return_address(0)); }
void* __wrap__malloc_r(void*, size_t) { sf_heap_trap("_malloc_r", __builtin_return_address(0)); }

}
