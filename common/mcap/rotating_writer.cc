#include "common/mcap/rotating_writer.h"

#include <filesystem>
#include <stdexcept>

#include "common/mcap/file_set.h"

namespace stewart::mcap {

RotatingWriter::RotatingWriter(std::string base, std::string profile, std::string library,
                               RotationLimits limits, std::uint64_t now_ns, std::size_t chunk_size)
    : base_(std::move(base)),
      profile_(std::move(profile)),
      library_(std::move(library)),
      limits_(limits),
      chunk_size_(chunk_size),
      index_(NextFileIndex(base_)) {
  Open(now_ns);  // throws: nothing to record into
}

void RotatingWriter::Open(std::uint64_t now_ns) {
  // Never over a file of the set (another recorder still writing it, one made meanwhile).
  std::error_code ec;
  while (std::filesystem::exists(FileSetPath(base_, index_), ec)) ++index_;
  const std::string path = FileSetPath(base_, index_);
  auto next = std::make_unique<McapWriter>(path, profile_, library_, chunk_size_);
  if (writer_ != nullptr) {
    done_messages_ += writer_->message_count();
    done_unwritten_ += writer_->messages_unwritten();
    done_bytes_ += writer_->bytes_written();
  }
  writer_ = std::move(next);
  path_ = path;
  ++files_;
  opened_ns_ = now_ns;
  const std::string name = base_.substr(base_.find_last_of('/') + 1);
  writer_->WriteMetadata("stewart_file", {{"index", std::to_string(index_)}, {"set", name}});
  for (const auto& s : schemas_) writer_->AddSchema(s.name, s.encoding, s.data);
  for (const auto& c : channels_) writer_->AddChannel(c.schema_id, c.topic, c.encoding, c.metadata);
  for (const auto& [n, entries] : sticky_) writer_->WriteMetadata(n, entries);
  preamble_bytes_ = writer_->bytes_written();
}

std::uint16_t RotatingWriter::AddSchema(const std::string& name, const std::string& encoding,
                                        const std::string& data) {
  schemas_.push_back({name, encoding, data});
  return writer_->AddSchema(name, encoding, data);
}

std::uint16_t RotatingWriter::AddChannel(std::uint16_t schema_id, const std::string& topic,
                                         const std::string& message_encoding,
                                         const std::map<std::string, std::string>& metadata) {
  channels_.push_back({schema_id, topic, message_encoding, metadata});
  return writer_->AddChannel(schema_id, topic, message_encoding, metadata);
}

void RotatingWriter::WriteMetadata(const std::string& name,
                                   const std::map<std::string, std::string>& entries,
                                   bool every_file) {
  if (every_file) sticky_.emplace_back(name, entries);
  writer_->WriteMetadata(name, entries);
}

bool RotatingWriter::MaybeRotate(std::uint64_t now_ns) {
  // A file that holds nothing past what every file repeats (schemas, channels, the run's
  // metadata) is never ended: its successor would be no smaller.
  if (!ok() || writer_->bytes_written() <= preamble_bytes_) return false;
  const bool full = limits_.max_bytes > 0 && writer_->bytes_written() >= limits_.max_bytes;
  const bool old = limits_.max_duration_ns > 0 && now_ns >= opened_ns_ + limits_.max_duration_ns;
  if (!full && !old) return false;
  if (!writer_->Close()) {
    error_ = writer_->error();
    return false;
  }
  ++index_;
  try {
    Open(now_ns);
  } catch (const std::exception& e) {
    // The closed file stays the writer: what comes now it counts as unwritten.
    error_ = e.what();
    return false;
  }
  return true;
}

bool RotatingWriter::Close() {
  const bool closed = writer_->Close();
  return closed && error_.empty();
}

}  // namespace stewart::mcap
