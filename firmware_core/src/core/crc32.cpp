#include "slowfeat/core/crc32.h"

#include <cstring>

namespace sf {

namespace {

// The controller (bare-metal ARM) reads a byte at a time from one 1 KiB table: its blobs are
// small and its flash is not free. Little-endian hosts read 8 bytes at a time from 8 tables
// (8 KiB, "slicing by 8"): a training run's 669 MB resume state is checksummed on every save
// and load, and the byte loop took 3.5 s of each (~190 MB/s on the AVX-512 host; measured
// 10x faster sliced). Both give the same CRC (tests/firmware_core/core/crc32_test.cpp).
#if (defined(__arm__) && !defined(__linux__)) || !defined(__BYTE_ORDER__) || __BYTE_ORDER__ != __ORDER_LITTLE_ENDIAN__
#define SF_CRC32_SLICES 1
#else
#define SF_CRC32_SLICES 8
#endif
constexpr int kSlices = SF_CRC32_SLICES;

struct Crc32Tables {
  uint32_t t[kSlices][256];
  constexpr Crc32Tables() : t{} {
    for (uint32_t i = 0; i < 256; ++i) {
      uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1u) ? (0xEDB88320u ^ (c >> 1u)) : (c >> 1u);
      t[0][i] = c;
    }
    // t[s][i]: the CRC of byte i followed by s zero bytes.
    for (int s = 1; s < kSlices; ++s)
      for (uint32_t i = 0; i < 256; ++i) t[s][i] = (t[s - 1][i] >> 8u) ^ t[0][t[s - 1][i] & 0xFFu];
  }
};

// Built at compile time: no init code on the controller.
constexpr Crc32Tables kTables;

}  // namespace

uint32_t crc32_update(uint32_t crc, const void* data, size_t size) {
  if (data == nullptr) return crc;
  const uint8_t* p = static_cast<const uint8_t*>(data);
  uint32_t c = crc ^ 0xFFFFFFFFu;
  const auto& t = kTables.t;
#if SF_CRC32_SLICES == 8
  for (; size >= 8; p += 8, size -= 8) {
    uint32_t lo, hi;
    std::memcpy(&lo, p, 4);
    std::memcpy(&hi, p + 4, 4);
    lo ^= c;
    c = t[7][lo & 0xFFu] ^ t[6][(lo >> 8u) & 0xFFu] ^ t[5][(lo >> 16u) & 0xFFu] ^ t[4][lo >> 24u] ^
        t[3][hi & 0xFFu] ^ t[2][(hi >> 8u) & 0xFFu] ^ t[1][(hi >> 16u) & 0xFFu] ^ t[0][hi >> 24u];
  }
#endif
  for (; size > 0; ++p, --size) c = t[0][(c ^ *p) & 0xFFu] ^ (c >> 8u);
  return c ^ 0xFFFFFFFFu;
}

}  // namespace sf
