#pragma once

// Reads an MCAP file record by record from the start. A file cut short is read up to its last
// complete record and reported as truncated; a file that is not MCAP or is corrupt gives a
// clear error, never a crash (every length is checked against the bytes that remain).
// Messages in uncompressed Chunks are read too, up to the last complete record when the chunk
// itself was cut short. Chunk Index records of the summary are returned, and a time window
// skips the chunks outside it without parsing them.

#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

namespace stewart::mcap {

struct Schema {
  std::uint16_t id = 0;
  std::string name, encoding, data;
};

struct Channel {
  std::uint16_t id = 0, schema_id = 0;
  std::string topic, message_encoding;
  std::map<std::string, std::string> metadata;
};

struct Message {
  std::uint16_t channel_id = 0;
  std::uint32_t sequence = 0;
  std::uint64_t log_time = 0, publish_time = 0;
  std::string data;
};

struct Statistics {
  std::uint64_t message_count = 0;
  std::uint16_t schema_count = 0;
  std::uint32_t channel_count = 0, attachment_count = 0, metadata_count = 0, chunk_count = 0;
  std::uint64_t message_start_time = 0, message_end_time = 0;
  std::map<std::uint16_t, std::uint64_t> channel_message_counts;
};

// A Chunk Index record of the summary (where a reader can seek to).
struct ChunkIndex {
  std::uint64_t message_start_time = 0, message_end_time = 0;
  std::uint64_t chunk_start_offset = 0, chunk_length = 0;
  std::map<std::uint16_t, std::uint64_t> message_index_offsets;
  std::uint64_t message_index_length = 0;
  std::string compression;
  std::uint64_t compressed_size = 0, uncompressed_size = 0;
};

// What the data section held for one chunk.
struct ChunkInfo {
  std::uint64_t offset = 0, length = 0;  // of the Chunk record
  std::uint64_t message_start_time = 0, message_end_time = 0;
  std::uint64_t messages = 0;          // Message records found in it
  std::uint64_t indexed_messages = 0;  // entries of the Message Index records after it
  bool skipped = false;                // outside the requested time window
};

struct ReadOptions {
  // Messages with log_time outside [start, end] are not delivered; whole chunks outside
  // it are skipped unparsed (their Chunk record's time range says so).
  std::uint64_t start_time = 0;
  std::uint64_t end_time = UINT64_MAX;
  // Called for each Metadata record of the data section as it is read (before the messages
  // that follow it).
  std::function<void(const std::string& name, const std::map<std::string, std::string>& entries)>
      on_metadata;
};

struct ReadResult {
  bool ok = false;         // the file is MCAP and nothing is corrupt (it may be truncated)
  bool truncated = false;  // ended before the footer and trailing magic
  bool complete = false;   // footer and trailing magic present, CRCs (where given) match
  std::string error;       // why !ok, or what was truncated
  std::string profile, library;
  std::map<std::uint16_t, Schema> schemas;
  std::map<std::uint16_t, Channel> channels;
  std::vector<std::pair<std::string, std::map<std::string, std::string>>> metadata;
  bool has_statistics = false;
  Statistics statistics;
  std::uint64_t message_count = 0;        // messages read (in the time window)
  std::uint64_t last_good_offset = 0;     // end of the last complete record
  std::vector<ChunkInfo> chunks;          // in file order
  std::vector<ChunkIndex> chunk_indexes;  // from the summary section
};

// Called for each message in file order, with the channel it was published on.
using MessageCallback = std::function<void(const Channel&, const Message&)>;

// Reads `bytes`; each message goes to on_message (if set) in file order.
ReadResult ReadMcap(const std::string& bytes, const MessageCallback& on_message = {},
                    const ReadOptions& options = {});

// Reads a file as ReadMcap reads its bytes, with the same result, streaming it: memory is
// bounded by its largest record (in practice a chunk), not by its size. A file that cannot be
// opened or read gives !ok with the path and the reason. (A pipe, which has no size to check
// lengths against, is read whole first.)
ReadResult ReadMcapFile(const std::string& path, const MessageCallback& on_message = {},
                        const ReadOptions& options = {});

}  // namespace stewart::mcap
