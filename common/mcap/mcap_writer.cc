#include "common/mcap/mcap_writer.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <string_view>

#include "common/mcap/crc32.h"
#include "common/mcap/mcap_format.h"

namespace stewart::mcap {

McapWriter::McapWriter(const std::string& path, const std::string& profile,
                       const std::string& library, std::size_t chunk_size)
    : path_(path), chunk_size_(chunk_size) {
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) {
    throw std::runtime_error(path + ": cannot open for writing: " + std::strerror(errno));
  }
  std::string start(kMagic, sizeof kMagic);
  std::string header;
  PutString(&header, profile);
  PutString(&header, library);
  AppendRecord(&start, kHeader, header);
  if (!Commit({start})) {
    const std::string why = error_;
    ::close(fd_);
    fd_ = -1;
    throw std::runtime_error(why);
  }
}

McapWriter::~McapWriter() { Close(); }

void McapWriter::AppendRecord(std::string* out, std::uint8_t opcode, const std::string& content) {
  PutU8(out, opcode);
  PutU64(out, content.size());
  out->append(content);
}

void McapWriter::Fail(const char* what, int err) {
  if (error_.empty()) error_ = path_ + ": " + what + ": " + std::strerror(err);
}

int McapWriter::WriteAll(std::initializer_list<std::string_view> pieces) {
  std::uint64_t done = 0;
  for (const std::string_view piece : pieces) {
    std::size_t at = 0;
    while (at < piece.size()) {
      const ssize_t n = ::write(fd_, piece.data() + at, piece.size() - at);
      if (n > 0) {
        at += static_cast<std::size_t>(n);
        done += static_cast<std::uint64_t>(n);
      } else if (n < 0 && errno == EINTR) {
        continue;
      } else {
        const int err = n < 0 ? errno : ENOSPC;
        // No half record: back to the end of the last complete one (freeing what the partial
        // write took), where the next write would have started.
        if (done > 0 && (::ftruncate(fd_, static_cast<off_t>(offset_)) != 0 ||
                         ::lseek(fd_, static_cast<off_t>(offset_), SEEK_SET) < 0)) {
          Fail("cut back failed", errno);
          broken_ = true;  // the file does not end where offset_ says: no ending may follow
        }
        return err;
      }
    }
  }
  offset_ += done;
  return 0;
}

bool McapWriter::Commit(std::initializer_list<std::string_view> pieces, bool data) {
  if (fd_ < 0 || !ok()) return false;
  if (const int err = WriteAll(pieces); err != 0) {
    Fail("write failed", err);
    return false;
  }
  if (data) {
    for (const std::string_view piece : pieces) {
      data_crc_ = Crc32(piece.data(), piece.size(), data_crc_);
    }
  }
  return true;
}

std::uint16_t McapWriter::AddSchema(const std::string& name, const std::string& encoding,
                                    const std::string& data) {
  const std::uint16_t id = next_schema_++;
  std::string c;
  PutU16(&c, id);
  PutString(&c, name);
  PutString(&c, encoding);
  PutString(&c, data);  // uint32-prefixed bytes
  record_.clear();
  AppendRecord(&record_, kSchema, c);
  if (Commit({record_})) schemas_.push_back({id, c});
  return id;
}

std::uint16_t McapWriter::AddChannel(std::uint16_t schema_id, const std::string& topic,
                                     const std::string& message_encoding,
                                     const std::map<std::string, std::string>& metadata) {
  const std::uint16_t id = next_channel_++;
  std::string c;
  PutU16(&c, id);
  PutU16(&c, schema_id);
  PutString(&c, topic);
  PutString(&c, message_encoding);
  std::string map;
  for (const auto& [k, v] : metadata) {
    PutString(&map, k);
    PutString(&map, v);
  }
  PutU32(&c, static_cast<std::uint32_t>(map.size()));
  c.append(map);
  record_.clear();
  AppendRecord(&record_, kChannel, c);
  if (Commit({record_})) {
    channels_.push_back({id, c});
    channel_counts_[id] = 0;
  }
  return id;
}

void McapWriter::WriteMessage(std::uint16_t channel_id, std::uint32_t sequence,
                              std::uint64_t log_time, std::uint64_t publish_time,
                              const std::string& data) {
  if (fd_ < 0 || !ok()) {  // failed or closed: in no file
    ++messages_unwritten_;
    return;
  }
  if (chunk_records_.empty()) {
    chunk_start_time_ = chunk_end_time_ = log_time;
  } else {
    chunk_start_time_ = std::min(chunk_start_time_, log_time);
    chunk_end_time_ = std::max(chunk_end_time_, log_time);
  }
  chunk_index_[channel_id].emplace_back(log_time, chunk_records_.size());
  PutU8(&chunk_records_, kMessage);
  PutU64(&chunk_records_, 2 + 4 + 8 + 8 + data.size());
  PutU16(&chunk_records_, channel_id);
  PutU32(&chunk_records_, sequence);
  PutU64(&chunk_records_, log_time);
  PutU64(&chunk_records_, publish_time);
  chunk_records_.append(data);
  ++chunk_messages_;
  if (chunk_records_.size() >= chunk_size_) CloseChunk();
}

void McapWriter::CloseChunk() {
  if (chunk_records_.empty()) return;
  const std::uint64_t chunk_start = offset_;
  // The chunk and its Message Index records, written as one unit.
  std::string& out = record_;
  std::string c;
  PutU64(&c, chunk_start_time_);
  PutU64(&c, chunk_end_time_);
  PutU64(&c, chunk_records_.size());  // uncompressed size
  PutU32(&c, Crc32(chunk_records_.data(), chunk_records_.size()));
  PutString(&c, "");  // no compression
  PutU64(&c, chunk_records_.size());
  out.clear();
  PutU8(&out, kChunk);
  PutU64(&out, c.size() + chunk_records_.size());
  out.append(c);
  const std::uint64_t chunk_length = out.size() + chunk_records_.size();

  // One Message Index per channel in the chunk, in channel order.
  std::string offsets;  // map<channel id, offset of its message index>
  const std::uint64_t indexes_start = chunk_start + chunk_length;
  index_records_.clear();
  for (const auto& [channel, entries] : chunk_index_) {
    PutU16(&offsets, channel);
    PutU64(&offsets, indexes_start + index_records_.size());
    std::string mi;
    PutU16(&mi, channel);
    PutU32(&mi, static_cast<std::uint32_t>(entries.size() * 16));
    for (const auto& [t, at] : entries) {
      PutU64(&mi, t);
      PutU64(&mi, at);
    }
    AppendRecord(&index_records_, kMessageIndex, mi);
  }
  const std::uint64_t indexes_length = index_records_.size();
  const std::uint64_t messages = chunk_messages_;
  chunk_messages_ = 0;
  // The chunk's header, its records (not copied) and its indexes, as one unit.
  if (!Commit({out, chunk_records_, index_records_})) {
    messages_unwritten_ += messages;
    chunk_records_.clear();
    chunk_index_.clear();
    return;
  }
  if (message_count_ == 0) {
    start_time_ = chunk_start_time_;
    end_time_ = chunk_end_time_;
  } else {
    start_time_ = std::min(start_time_, chunk_start_time_);
    end_time_ = std::max(end_time_, chunk_end_time_);
  }
  message_count_ += messages;
  for (const auto& [channel, entries] : chunk_index_) channel_counts_[channel] += entries.size();
  std::string ci;
  PutU64(&ci, chunk_start_time_);
  PutU64(&ci, chunk_end_time_);
  PutU64(&ci, chunk_start);
  PutU64(&ci, chunk_length);
  PutU32(&ci, static_cast<std::uint32_t>(offsets.size()));
  ci.append(offsets);
  PutU64(&ci, indexes_length);
  PutString(&ci, "");
  PutU64(&ci, chunk_records_.size());  // compressed size
  PutU64(&ci, chunk_records_.size());  // uncompressed size
  chunk_indexes_.push_back(std::move(ci));
  chunk_records_.clear();
  chunk_index_.clear();
}

void McapWriter::WriteMetadata(const std::string& name,
                               const std::map<std::string, std::string>& entries) {
  std::string c;
  PutString(&c, name);
  std::string map;
  for (const auto& [k, v] : entries) {
    PutString(&map, k);
    PutString(&map, v);
  }
  PutU32(&c, static_cast<std::uint32_t>(map.size()));
  c.append(map);
  const std::uint64_t at = offset_;
  record_.clear();
  AppendRecord(&record_, kMetadata, c);
  if (Commit({record_})) metadata_.push_back({at, offset_ - at, name});
}

void McapWriter::Flush() {
  if (fd_ >= 0) CloseChunk();
}

bool McapWriter::Close() noexcept {
  if (fd_ < 0) return false;
  int err = ENOMEM;
  try {
    CloseChunk();
    // After a failure the file ends at its last complete record: end it properly there if it
    // can (the space a failed write took was given back; a smaller ending may still fit).
    auto data_end = [this] {
      std::string c, out;
      PutU32(&c, data_crc_);
      AppendRecord(&out, kDataEnd, c);
      return out;
    };
    if (broken_) {
      err = EIO;
    } else {
      std::string ending = data_end();
      ending += Summary(offset_ + ending.size());
      err = WriteAll({ending});
      if (err != 0 && !broken_) {
        Fail("write failed", err);
        // DataEnd and a Footer without a summary: a complete file that readers scan.
        std::string minimal = data_end();
        std::string footer;
        PutU64(&footer, 0);  // no summary section
        PutU64(&footer, 0);  // no summary offset section
        PutU32(&footer, 0);  // no summary CRC
        AppendRecord(&minimal, kFooter, footer);
        minimal.append(kMagic, sizeof kMagic);
        err = WriteAll({minimal});
      }
    }
    if (err != 0) Fail("closing failed", err);
  } catch (...) {  // no memory for the summary: the file stays as it is
    if (error_.empty()) error_ = path_ + ": closing failed: out of memory";
  }
  ::close(fd_);
  fd_ = -1;
  return ok() && err == 0;
}

std::string McapWriter::Summary(std::uint64_t summary_start) const {
  // Summary section: groups of records, each listed in the Summary Offset section.
  std::string out;
  struct Group {
    std::uint8_t opcode;
    std::uint64_t start, length;
  };
  std::vector<Group> groups;
  auto write_summary = [&](std::uint8_t opcode, const std::string& content) {
    const std::uint64_t before = summary_start + out.size();
    AppendRecord(&out, opcode, content);
    if (groups.empty() || groups.back().opcode != opcode) groups.push_back({opcode, before, 0});
    groups.back().length += summary_start + out.size() - before;
  };
  for (const auto& s : schemas_) write_summary(kSchema, s.content);
  for (const auto& ch : channels_) write_summary(kChannel, ch.content);
  {
    std::string st;
    PutU64(&st, message_count_);
    PutU16(&st, static_cast<std::uint16_t>(schemas_.size()));
    PutU32(&st, static_cast<std::uint32_t>(channels_.size()));
    PutU32(&st, 0);  // attachments
    PutU32(&st, static_cast<std::uint32_t>(metadata_.size()));
    PutU32(&st, static_cast<std::uint32_t>(chunk_indexes_.size()));
    PutU64(&st, start_time_);
    PutU64(&st, end_time_);
    std::string counts;
    for (const auto& [id, n] : channel_counts_) {
      PutU16(&counts, id);
      PutU64(&counts, n);
    }
    PutU32(&st, static_cast<std::uint32_t>(counts.size()));
    st.append(counts);
    write_summary(kStatistics, st);
  }
  for (const auto& m : metadata_) {
    std::string mi;
    PutU64(&mi, m.offset);
    PutU64(&mi, m.length);
    PutString(&mi, m.name);
    write_summary(kMetadataIndex, mi);
  }
  for (const auto& ci : chunk_indexes_) write_summary(kChunkIndex, ci);

  const std::uint64_t summary_offset_start = summary_start + out.size();
  for (const auto& g : groups) {
    std::string so;
    PutU8(&so, g.opcode);
    PutU64(&so, g.start);
    PutU64(&so, g.length);
    AppendRecord(&out, kSummaryOffset, so);
  }
  // Footer: the CRC covers the summary and summary offset sections and the footer's fields
  // up to and including summary_offset_start.
  PutU8(&out, kFooter);
  PutU64(&out, 8 + 8 + 4);
  PutU64(&out, summary_start);
  PutU64(&out, summary_offset_start);
  PutU32(&out, Crc32(out.data(), out.size()));
  out.append(kMagic, sizeof kMagic);
  return out;
}

}  // namespace stewart::mcap
