#include "slowfeat/core/arena.h"

namespace sf {

Arena::Arena(void* memory, size_t capacity_bytes)
    : base_(static_cast<uint8_t*>(memory)), capacity_(memory ? capacity_bytes : 0) {}

void* Arena::allocate(size_t bytes, size_t align) {
  if (align == 0 || (align & (align - 1)) != 0) {
    failed_ = true;
    return nullptr;
  }
  const uintptr_t start = reinterpret_cast<uintptr_t>(base_) + used_;
  const uintptr_t aligned = (start + (align - 1)) & ~static_cast<uintptr_t>(align - 1);
  const size_t padding = static_cast<size_t>(aligned - start);
  if (padding > capacity_ - used_ || bytes > capacity_ - used_ - padding) {
    failed_ = true;
    return nullptr;
  }
  used_ += padding + bytes;
  if (used_ > high_water_) high_water_ = used_;
  return reinterpret_cast<void*>(aligned);
}

void Arena::rewind(size_t mark) {
  if (mark <= used_) used_ = mark;
}

}  // namespace sf
