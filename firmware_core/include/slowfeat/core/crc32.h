// CRC-32 (IEEE 802.3, reflected polynomial 0xEDB88320, as zlib and PNG use), so a blob's
// checksum can be checked with any standard tool (python: zlib.crc32).
#pragma once

#include <cstddef>
#include <cstdint>

namespace sf {

// Continues a running CRC: crc32_update(0, ...) starts one; pass the previous result to add
// more bytes. crc32_update(crc32_update(0, a), b) == crc32(a ++ b).
// A null `data` adds no bytes (whatever `size` says): the CRC is returned unchanged.
uint32_t crc32_update(uint32_t crc, const void* data, size_t size);

inline uint32_t crc32(const void* data, size_t size) { return crc32_update(0, data, size); }

}  // namespace sf
