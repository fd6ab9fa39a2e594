#include "common/mcap/crc32.h"

#include <algorithm>
#include <climits>

#include <zlib.h>

namespace stewart::mcap {

std::uint32_t Crc32(const void* data, std::size_t size, std::uint32_t crc) {
  // zlib's crc32 is this CRC (it takes and gives the value uninverted, as this does), in pieces
  // its uInt length can hold.
  const auto* p = static_cast<const Bytef*>(data);
  uLong c = crc;
  while (size > 0) {
    const std::size_t piece = std::min<std::size_t>(size, UINT_MAX);
    c = crc32(c, p, static_cast<uInt>(piece));
    p += piece;
    size -= piece;
  }
  return static_cast<std::uint32_t>(c);
}

}  // namespace stewart::mcap
