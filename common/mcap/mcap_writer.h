#pragma once

// A small MCAP writer true to the specification: magic, Header, Schema and Channel records
// before their first use, unchunked Message records, Metadata; at Close the DataEnd record
// with the data section's CRC-32, a Summary section (Schemas, Channels, Statistics,
// Metadata Index), a Summary Offset section, and the Footer with the summary CRC.
//
// Messages are written unchunked so that a file cut short (a killed recorder) still holds
// every record written before the cut: Flush() pushes buffered records to the kernel, and a
// reader recovers everything up to the last complete record.

#include <cstdint>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

namespace stewart::mcap {

class McapWriter {
 public:
  // Opens `path` for writing and writes the magic and the Header. Throws std::runtime_error.
  McapWriter(const std::string& path, const std::string& profile, const std::string& library);
  ~McapWriter();
  McapWriter(const McapWriter&) = delete;
  McapWriter& operator=(const McapWriter&) = delete;

  std::uint16_t AddSchema(const std::string& name, const std::string& encoding,
                          const std::string& data);
  std::uint16_t AddChannel(std::uint16_t schema_id, const std::string& topic,
                           const std::string& message_encoding,
                           const std::map<std::string, std::string>& metadata);
  void WriteMessage(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time,
                    std::uint64_t publish_time, const std::string& data);
  void WriteMetadata(const std::string& name, const std::map<std::string, std::string>& entries);
  // Pushes everything written so far to the operating system.
  void Flush();
  // Writes DataEnd, the summary and the footer, and closes the file. Idempotent.
  void Close();

  std::uint64_t message_count() const { return message_count_; }
  std::uint64_t bytes_written() const { return offset_; }

 private:
  void WriteRecord(std::uint8_t opcode, const std::string& content);
  void WriteRaw(const void* data, std::size_t size);

  struct SchemaRecord {
    std::uint16_t id;
    std::string content;
  };
  struct ChannelRecord {
    std::uint16_t id;
    std::string content;
  };
  struct MetadataRef {
    std::uint64_t offset, length;
    std::string name;
  };

  std::FILE* file_ = nullptr;
  std::string path_;
  std::uint64_t offset_ = 0;
  std::uint32_t data_crc_ = 0;
  std::vector<SchemaRecord> schemas_;
  std::vector<ChannelRecord> channels_;
  std::vector<MetadataRef> metadata_;
  std::map<std::uint16_t, std::uint64_t> channel_counts_;
  std::uint64_t message_count_ = 0;
  std::uint64_t start_time_ = 0, end_time_ = 0;
  std::string record_;
};

}  // namespace stewart::mcap
