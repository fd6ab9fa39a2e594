#pragma once

#include <cstddef>
#include <cstdint>

namespace stewart::mcap {

// CRC-32 (IEEE 802.3, reflected polynomial 0xEDB88320), as MCAP uses: zlib's. Feed chunks with
// the previous value as `crc`; start from 0.
std::uint32_t Crc32(const void* data, std::size_t size, std::uint32_t crc = 0);

}  // namespace stewart::mcap
