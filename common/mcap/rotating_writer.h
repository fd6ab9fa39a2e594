#pragma once

// An MCAP recording as a set of files (file_set.h): one McapWriter at a time; once the open
// file reaches a limit the caller's MaybeRotate ends it (complete, indexed) and opens the next,
// into which every schema, channel and "every file" metadata record is written again, with the
// same ids, so that each file reads on its own. Each file also carries a "stewart_file"
// metadata record: its index in the set and the set's base name. Rotation happens only between
// messages, so nothing is lost at a boundary. No clock: the caller says what time it is.

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "common/mcap/mcap_writer.h"

namespace stewart::mcap {

struct RotationLimits {
  std::uint64_t max_bytes = 0;        // 0: no limit
  std::uint64_t max_duration_ns = 0;  // 0: no limit
};

class RotatingWriter {
 public:
  // Opens the next free file of `base`'s set (NextFileIndex: a restarted recorder continues
  // the numbering). Throws std::runtime_error when it cannot be created.
  RotatingWriter(std::string base, std::string profile, std::string library, RotationLimits limits,
                 std::uint64_t now_ns, std::size_t chunk_size = 1 << 20);

  std::uint16_t AddSchema(const std::string& name, const std::string& encoding,
                          const std::string& data);
  std::uint16_t AddChannel(std::uint16_t schema_id, const std::string& topic,
                           const std::string& message_encoding,
                           const std::map<std::string, std::string>& metadata);
  void WriteMessage(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time,
                    std::uint64_t publish_time, const std::string& data) {
    writer_->WriteMessage(channel_id, sequence, log_time, publish_time, data);
  }
  // every_file: written again at the start of each later file (the run's metadata).
  void WriteMetadata(const std::string& name, const std::map<std::string, std::string>& entries,
                     bool every_file);
  void Flush() { writer_->Flush(); }
  // Ends the open file and opens the next when it has reached a limit. True when it rotated.
  bool MaybeRotate(std::uint64_t now_ns);
  // Ends the open file. False when it or an earlier one failed (error()).
  bool Close();

  bool ok() const { return error_.empty() && writer_->ok(); }
  std::string error() const { return error_.empty() ? writer_->error() : error_; }
  std::uint64_t message_count() const { return done_messages_ + writer_->message_count(); }
  std::uint64_t messages_unwritten() const {
    return done_unwritten_ + writer_->messages_unwritten();
  }
  std::uint64_t bytes_written() const { return done_bytes_ + writer_->bytes_written(); }
  const std::string& path() const { return path_; }  // the open (or last) file
  int files() const { return files_; }               // opened by this writer

 private:
  void Open(std::uint64_t now_ns);

  std::string base_, profile_, library_;
  RotationLimits limits_;
  std::size_t chunk_size_;
  std::unique_ptr<McapWriter> writer_;
  std::string path_, error_;
  int index_ = 0, files_ = 0;
  std::uint64_t opened_ns_ = 0;
  std::uint64_t preamble_bytes_ = 0;  // what the open file held before its first message
  std::uint64_t done_messages_ = 0, done_unwritten_ = 0, done_bytes_ = 0;
  struct SchemaDef {
    std::string name, encoding, data;
  };
  struct ChannelDef {
    std::uint16_t schema_id;
    std::string topic, encoding;
    std::map<std::string, std::string> metadata;
  };
  std::vector<SchemaDef> schemas_;
  std::vector<ChannelDef> channels_;
  std::vector<std::pair<std::string, std::map<std::string, std::string>>> sticky_;
};

}  // namespace stewart::mcap
