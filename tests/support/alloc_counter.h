// Counts heap allocations made by this process: replaced global operator new/delete plus
// linker-wrapped malloc/calloc/realloc (link with slowfeat_alloc_counter, which adds
// -Wl,--wrap=...). Used to prove that firmware_core makes no allocation after init.
#pragma once

#include <cstdint>

namespace sf {
namespace test {

// Number of allocations (new, new[], malloc, calloc, realloc) since the process started.
uint64_t allocation_count();

// Allocations between construction and allocations().
class AllocationScope {
 public:
  AllocationScope() : start_(allocation_count()) {}
  uint64_t allocations() const { return allocation_count() - start_; }

 private:
  uint64_t start_;
};

}  // namespace test
}  // namespace sf
