#pragma once

// Constants and little-endian encoding of the MCAP format (https://mcap.dev/spec, major
// version 0). A record is <opcode u8><content length u64><content>; strings are
// <u32 length><bytes>, byte arrays <u32 length><bytes> (Schema.data) and maps
// <u32 byte length><key value ...>.

#include <cstdint>
#include <string>
#include <string_view>

namespace stewart::mcap {

inline constexpr char kMagic[8] = {'\x89', 'M', 'C', 'A', 'P', '0', '\r', '\n'};

enum Opcode : std::uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kAttachment = 0x09,
  kAttachmentIndex = 0x0A,
  kStatistics = 0x0B,
  kMetadata = 0x0C,
  kMetadataIndex = 0x0D,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};

inline void PutU8(std::string* b, std::uint8_t v) { b->push_back(static_cast<char>(v)); }
inline void PutU16(std::string* b, std::uint16_t v) {
  for (int i = 0; i < 2; ++i) b->push_back(static_cast<char>((v >> (8 * i)) & 0xFF));
}
inline void PutU32(std::string* b, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) b->push_back(static_cast<char>((v >> (8 * i)) & 0xFF));
}
inline void PutU64(std::string* b, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) b->push_back(static_cast<char>((v >> (8 * i)) & 0xFF));
}
inline void PutString(std::string* b, std::string_view s) {
  PutU32(b, static_cast<std::uint32_t>(s.size()));
  b->append(s);
}

}  // namespace stewart::mcap
