// Arena: a bump allocator over caller-provided memory (the TFLite-Micro pattern). All
// firmware_core state is carved from one at init; nothing allocates afterwards. The arena
// records its high-water mark so budgets are measured, never guessed.
#pragma once

#include <cstddef>
#include <cstdint>

#include "slowfeat/core/span.h"

namespace sf {

class Arena {
 public:
  static constexpr size_t kDefaultAlign = 64;  // a cache line; also enough for AVX-512 loads

  // A null `memory` gives an arena of capacity 0 (every allocation fails).
  Arena(void* memory, size_t capacity_bytes);

  // Returns `bytes` of memory aligned to `align` (a power of two), or nullptr when the arena
  // is exhausted (and remembers the failure, see failed()). Memory is not zeroed.
  void* allocate(size_t bytes, size_t align = kDefaultAlign);

  // `count` elements of T; an empty Span (and failed()) when they do not fit, including a
  // count whose byte size would overflow size_t (a 32-bit controller reaches that quickly).
  template <typename T>
  Span<T> allocate_array(size_t count, size_t align = kDefaultAlign) {
    if (count > static_cast<size_t>(-1) / sizeof(T)) {
      failed_ = true;
      return Span<T>();
    }
    void* p = allocate(count * sizeof(T), align < alignof(T) ? alignof(T) : align);
    return p ? Span<T>(static_cast<T*>(p), count) : Span<T>();
  }

  // Scratch use: remember the fill level, rewind to it later (a mark above used() is ignored). The high-water mark keeps the
  // largest fill ever reached, so the budget covers the scratch peak too.
  size_t mark() const { return used_; }
  void rewind(size_t mark);
  void reset() { rewind(0); }

  size_t capacity() const { return capacity_; }
  size_t used() const { return used_; }
  size_t high_water() const { return high_water_; }
  size_t remaining() const { return capacity_ - used_; }
  // True once any allocation has been refused (sticky until reset_failure()).
  bool failed() const { return failed_; }
  void reset_failure() { failed_ = false; }

  // Bytes an allocation of `bytes` at `align` may need in the worst case (for budgets).
  static constexpr size_t worst_case_bytes(size_t bytes, size_t align = kDefaultAlign) {
    return bytes + align - 1;
  }

 private:
  uint8_t* base_;
  size_t capacity_;
  size_t used_ = 0;
  size_t high_water_ = 0;
  bool failed_ = false;
};

}  // namespace sf
