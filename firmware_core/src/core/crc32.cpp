#include "slowfeat/core/crc32.h"

namespace sf {

namespace {

struct Crc32Table {
  uint32_t entries[256];
  constexpr Crc32Table() : entries{} {
    for (uint32_t i = 0; i < 256; ++i) {
      uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1u) ? (0xEDB88320u ^ (c >> 1u)) : (c >> 1u);
      entries[i] = c;
    }
  }
};

// Built at compile time: 1 KiB of .rodata, no init code on the controller.
constexpr Crc32Table kTable;

}  // namespace

uint32_t crc32_update(uint32_t crc, const void* data, size_t size) {
  if (data == nullptr) return crc;
  const uint8_t* p = static_cast<const uint8_t*>(data);
  uint32_t c = crc ^ 0xFFFFFFFFu;
  for (size_t i = 0; i < size; ++i) c = kTable.entries[(c ^ p[i]) & 0xFFu] ^ (c >> 8u);
  return c ^ 0xFFFFFFFFu;
}

}  // namespace sf
