#pragma once
// CRC-32 (zlib's, the IEEE 802.3 polynomial) of byte strings: the checksum
// taskgeo writes beside what it reads back (checkpoint chunks, field sets),
// so that a flipped byte, a truncation or a file copied over another is
// refused instead of read.
#include <cstdint>
#include <string>
#include <string_view>

namespace taskgeo {

// The CRC-32 of bytes, continuing from crc (0 starts a new one), so that
// Crc32(b, Crc32(a)) == Crc32(a + b).
uint32_t Crc32(std::string_view bytes, uint32_t crc = 0);
// Eight lower-case hex digits.
std::string Crc32Hex(uint32_t crc);

}  // namespace taskgeo
