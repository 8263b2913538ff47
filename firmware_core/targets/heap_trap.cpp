// The heap trap (see slowfeat/core/heap_trap.h): the --wrap targets of the allocator entry
// points, linked into an image as objects (not from an archive) so that the wrapped references
// in newlib, which the linker meets after every archive of the image, still find them.
#include "slowfeat/core/heap_trap.h"

#include <cstddef>

extern "C" {

// Weak: a board's own definition replaces it.
__attribute__((weak)) void sf_heap_trap(const char* /*what*/) { __builtin_trap(); }

void* __wrap_malloc(size_t) { sf_heap_trap("malloc"); }
void* __wrap_calloc(size_t, size_t) { sf_heap_trap("calloc"); }
void* __wrap_realloc(void*, size_t) { sf_heap_trap("realloc"); }
void* __wrap__malloc_r(void*, size_t) { sf_heap_trap("_malloc_r"); }

}
