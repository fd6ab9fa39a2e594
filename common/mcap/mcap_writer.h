#pragma once

// A small MCAP writer true to the specification: magic, Header, Schema and Channel records
// before their first use, Message records in uncompressed Chunks (each followed by one
// Message Index record per channel it holds), Metadata; at Close the DataEnd record with the
// data section's CRC-32, a Summary section (Schemas, Channels, Statistics, Metadata Index and
// Chunk Index records, so that readers can seek by time), a Summary Offset section, and the
// Footer with the summary CRC.
//
// A chunk is closed when it reaches chunk_size bytes or at Flush(); each record (a chunk with
// its Message Index records being one unit) goes to the kernel in one write: a recorder that
// flushes every 100 ms and is then killed leaves a file that holds every message up to its
// last flush, and a reader recovers everything up to the last complete record.
//
// Disk trouble (ENOSPC, EIO, EFBIG past RLIMIT_FSIZE: the process must ignore SIGXFSZ) never
// throws and never leaves half a record: the first failed write is remembered (error()), the
// file is cut back to the end of the last complete record, and from then on nothing more is
// written; the messages that are in no file are counted (messages_unwritten()). Close() then
// tries to end the file properly: the whole summary, else just DataEnd and a Footer, else it
// leaves the file ending at its last complete record (readable, reported as truncated).

#include <cstdint>
#include <initializer_list>
#include <map>
#include <string>
#include <string_view>
#include <vector>

namespace stewart::mcap {

class McapWriter {
 public:
  // Opens `path` for writing and writes the magic and the Header. Throws std::runtime_error
  // naming the path and the reason when it cannot be created.
  McapWriter(const std::string& path, const std::string& profile, const std::string& library,
             std::size_t chunk_size = 1 << 20);
  ~McapWriter();  // Close(); never throws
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
  // Closes the open chunk (written to the operating system at once).
  void Flush();
  // Writes DataEnd, the summary and the footer, and closes the file. Idempotent. False when
  // the file could not be ended properly (see the class comment) or a write failed before.
  bool Close() noexcept;

  // False once a write failed; error() says which file and why ("...: No space left on device").
  bool ok() const { return error_.empty(); }
  const std::string& error() const { return error_; }
  // Messages in the file (closed chunks), and those given to WriteMessage that are in no file
  // (the chunk whose write failed and every message after it).
  std::uint64_t message_count() const { return message_count_; }
  std::uint64_t messages_unwritten() const { return messages_unwritten_; }
  std::uint64_t chunk_count() const { return chunk_indexes_.size(); }
  // Bytes in the file plus those waiting in the open chunk.
  std::uint64_t bytes_written() const { return offset_ + chunk_records_.size(); }

 private:
  static void AppendRecord(std::string* out, std::uint8_t opcode, const std::string& content);
  // Writes `pieces` at the end, in order: 0, or the errno with the file cut back to where it
  // was.
  int WriteAll(std::initializer_list<std::string_view> pieces);
  // WriteAll of whole records while the writer is ok: true, or false and the writer failed.
  // The data CRC counts them when `data` is set.
  bool Commit(std::initializer_list<std::string_view> pieces, bool data = true);
  void Fail(const char* what, int err);
  void CloseChunk();
  std::string Summary(std::uint64_t summary_start) const;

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

  int fd_ = -1;
  bool broken_ = false;  // a failed write could not be cut back: the file's end is unknown
  std::string path_;
  std::string error_;
  std::uint64_t messages_unwritten_ = 0;
  std::uint64_t offset_ = 0;
  std::uint32_t data_crc_ = 0;
  std::vector<SchemaRecord> schemas_;  // those in the file
  std::vector<ChannelRecord> channels_;
  std::uint16_t next_schema_ = 1, next_channel_ = 0;  // schema id 0 is reserved
  std::vector<MetadataRef> metadata_;
  std::map<std::uint16_t, std::uint64_t> channel_counts_;
  std::uint64_t message_count_ = 0;
  std::uint64_t start_time_ = 0, end_time_ = 0;
  std::string record_;
  std::string index_records_;  // the open chunk's Message Index records, when it is closed

  // The open chunk: its records, time range, message counts and, per channel, (log_time,
  // offset in records). Counted in the file's statistics once the chunk is written.
  std::size_t chunk_size_;
  std::string chunk_records_;
  std::uint64_t chunk_start_time_ = 0, chunk_end_time_ = 0;
  std::uint64_t chunk_messages_ = 0;
  std::map<std::uint16_t, std::vector<std::pair<std::uint64_t, std::uint64_t>>> chunk_index_;
  std::vector<std::string> chunk_indexes_;  // Chunk Index record contents, for the summary
};

}  // namespace stewart::mcap
