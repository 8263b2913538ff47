// Helpers shared by the nn/rl tests.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "slowfeat/core/arena.h"

namespace sf {
namespace test {

// ||a - b|| / ||b|| (norm-wise relative error; elementwise ratios blow up near zero).
inline double rel_err(const float* a, const float* b, size_t n) {
  double num = 0.0, den = 0.0;
  for (size_t i = 0; i < n; ++i) {
    const double d = static_cast<double>(a[i]) - b[i];
    num += d * d;
    den += static_cast<double>(b[i]) * b[i];
  }
  return std::sqrt(num) / (den > 0.0 ? std::sqrt(den) : 1.0);
}

// An Arena over heap memory of `bytes`, owned by the object (allocated once, at set-up).
struct OwnedArena {
  explicit OwnedArena(size_t bytes) : memory(bytes + 64), arena(align(memory.data()), bytes) {}
  static void* align(uint8_t* p) {
    const uintptr_t v = reinterpret_cast<uintptr_t>(p);
    return reinterpret_cast<void*>((v + 63u) & ~static_cast<uintptr_t>(63u));
  }
  std::vector<uint8_t> memory;
  Arena arena;
};

inline std::string data_path(const std::string& rel) { return std::string(SLOWFEAT_SOURCE_DIR) + "/tests/data/" + rel; }

}  // namespace test
}  // namespace sf
