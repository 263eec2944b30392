#include "taskgeo/core/checksum.h"

#include <zlib.h>

#include <cstdio>

namespace taskgeo {

uint32_t Crc32(std::string_view bytes, uint32_t crc) {
  // zlib takes lengths as uInt: feed very long strings in pieces.
  const auto* data = reinterpret_cast<const Bytef*>(bytes.data());
  uLong c = crc;
  size_t done = 0;
  while (done < bytes.size()) {
    const size_t n = std::min<size_t>(bytes.size() - done, 1u << 30);
    c = crc32(c, data + done, static_cast<uInt>(n));
    done += n;
  }
  return static_cast<uint32_t>(c);
}

std::string Crc32Hex(uint32_t crc) {
  char text[9];
  std::snprintf(text, sizeof text, "%08x", static_cast<unsigned>(crc));
  return text;
}

}  // namespace taskgeo
