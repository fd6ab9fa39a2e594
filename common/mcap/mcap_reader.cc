#include "common/mcap/mcap_reader.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <sstream>
#include <utility>
#include <vector>

#include "common/mcap/crc32.h"
#include "common/mcap/mcap_format.h"

namespace stewart::mcap {
namespace {

// Bounds-checked little-endian cursor over one record's content.
class Cursor {
 public:
  Cursor(const char* p, std::size_t n) : p_(p), n_(n) {}
  bool U8(std::uint8_t* v) { return Get(v, 1); }
  bool U16(std::uint16_t* v) { return Get(v, 2); }
  bool U32(std::uint32_t* v) { return Get(v, 4); }
  bool U64(std::uint64_t* v) { return Get(v, 8); }
  bool Str(std::string* s) {
    std::uint32_t len = 0;
    if (!U32(&len) || len > n_ - i_) return false;
    s->assign(p_ + i_, len);
    i_ += len;
    return true;
  }
  bool Map(std::map<std::string, std::string>* m) {
    std::uint32_t len = 0;
    if (!U32(&len) || len > n_ - i_) return false;
    Cursor inner(p_ + i_, len);
    i_ += len;
    while (inner.remaining() > 0) {
      std::string k, v;
      if (!inner.Str(&k) || !inner.Str(&v)) return false;
      (*m)[k] = v;
    }
    return true;
  }
  std::size_t remaining() const { return n_ - i_; }
  const char* here() const { return p_ + i_; }

 private:
  template <typename T>
  bool Get(T* v, std::size_t size) {
    if (n_ - i_ < size) return false;
    T out = 0;
    for (std::size_t k = 0; k < size; ++k) {
      out =
          static_cast<T>(out | (static_cast<T>(static_cast<unsigned char>(p_[i_ + k])) << (8 * k)));
    }
    *v = out;
    i_ += size;
    return true;
  }
  const char* p_;
  std::size_t n_;
  std::size_t i_ = 0;
};

std::string At(std::size_t offset) {
  std::ostringstream os;
  os << " at byte " << offset;
  return os.str();
}

bool ParseOne(std::uint8_t op, Cursor c, ReadResult* r, const MessageCallback& on_message,
              const ReadOptions& options, std::size_t at) {
  switch (op) {
    case kHeader:
      return c.Str(&r->profile) && c.Str(&r->library);
    case kSchema: {
      Schema s;
      if (!c.U16(&s.id) || !c.Str(&s.name) || !c.Str(&s.encoding) || !c.Str(&s.data)) return false;
      if (s.id != 0) r->schemas[s.id] = s;
      return true;
    }
    case kChannel: {
      Channel ch;
      if (!c.U16(&ch.id) || !c.U16(&ch.schema_id) || !c.Str(&ch.topic) ||
          !c.Str(&ch.message_encoding) || !c.Map(&ch.metadata)) {
        return false;
      }
      r->channels[ch.id] = ch;
      return true;
    }
    case kMessage: {
      Message m;
      if (!c.U16(&m.channel_id) || !c.U32(&m.sequence) || !c.U64(&m.log_time) ||
          !c.U64(&m.publish_time)) {
        return false;
      }
      if (!r->channels.count(m.channel_id)) {
        r->error = "message on unknown channel " + std::to_string(m.channel_id) + At(at);
        return false;
      }
      if (m.log_time < options.start_time || m.log_time > options.end_time) return true;
      m.data.assign(c.here(), c.remaining());
      ++r->message_count;
      if (on_message) on_message(r->channels.at(m.channel_id), m);
      return true;
    }
    case kMetadata: {
      std::string name;
      std::map<std::string, std::string> entries;
      if (!c.Str(&name) || !c.Map(&entries)) return false;
      if (options.on_metadata) options.on_metadata(name, entries);
      r->metadata.emplace_back(name, entries);
      return true;
    }
    case kStatistics: {
      Statistics& s = r->statistics;
      std::map<std::string, std::string> unused;
      std::uint32_t counts_len = 0;
      if (!c.U64(&s.message_count) || !c.U16(&s.schema_count) || !c.U32(&s.channel_count) ||
          !c.U32(&s.attachment_count) || !c.U32(&s.metadata_count) || !c.U32(&s.chunk_count) ||
          !c.U64(&s.message_start_time) || !c.U64(&s.message_end_time) || !c.U32(&counts_len) ||
          counts_len > c.remaining() || counts_len % 10 != 0) {
        return false;
      }
      for (std::uint32_t i = 0; i < counts_len / 10; ++i) {
        std::uint16_t id = 0;
        std::uint64_t count = 0;
        c.U16(&id);
        c.U64(&count);
        s.channel_message_counts[id] = count;
      }
      r->has_statistics = true;
      return true;
    }
    case kChunkIndex: {
      ChunkIndex ci;
      std::uint32_t offsets_len = 0;
      if (!c.U64(&ci.message_start_time) || !c.U64(&ci.message_end_time) ||
          !c.U64(&ci.chunk_start_offset) || !c.U64(&ci.chunk_length) || !c.U32(&offsets_len) ||
          offsets_len > c.remaining() || offsets_len % 10 != 0) {
        return false;
      }
      for (std::uint32_t k = 0; k < offsets_len / 10; ++k) {
        std::uint16_t id = 0;
        std::uint64_t off = 0;
        c.U16(&id);
        c.U64(&off);
        ci.message_index_offsets[id] = off;
      }
      if (!c.U64(&ci.message_index_length) || !c.Str(&ci.compression) ||
          !c.U64(&ci.compressed_size) || !c.U64(&ci.uncompressed_size)) {
        return false;
      }
      r->chunk_indexes.push_back(std::move(ci));
      return true;
    }
    case kMessageIndex: {
      std::uint16_t channel = 0;
      std::uint32_t len = 0;
      if (!c.U16(&channel) || !c.U32(&len) || len > c.remaining() || len % 16 != 0) return false;
      if (!r->chunks.empty()) r->chunks.back().indexed_messages += len / 16;
      return true;
    }
    case kFooter:  // its fields are checked by the caller
      return c.remaining() >= 20;
    default:  // other records (indexes, attachments, data end, summary offsets) are skipped
      return true;
  }
}

// The bytes the parser reads: a string in memory, or a file read through a bounded window.
// The parser checks every length against the bytes that remain before it asks for them, so
// each range asked for lies inside [0, size()) and a hostile length never reaches an
// allocation.
class ByteSource {
 public:
  virtual ~ByteSource() = default;
  virtual std::uint64_t size() const = 0;
  // Bytes [offset, offset + n), valid until the next call. Null after a read error.
  virtual const char* View(std::uint64_t offset, std::uint64_t n) = 0;
  bool failed() const { return !error_.empty(); }
  const std::string& error() const { return error_; }

 protected:
  std::string error_;  // the read error, naming the file
};

class MemorySource final : public ByteSource {
 public:
  explicit MemorySource(const std::string& bytes) : bytes_(bytes) {}
  std::uint64_t size() const override { return bytes_.size(); }
  const char* View(std::uint64_t offset, std::uint64_t) override { return bytes_.data() + offset; }

 private:
  const std::string& bytes_;
};

// The larger of what a file source reads ahead and a block of the CRC pass over bytes that
// are not parsed: memory stays at the larger of this and the largest record parsed.
constexpr std::uint64_t kBlock = 1 << 20;

// A file of `size` bytes read with pread through one window that holds the last range asked
// for (and up to kBlock bytes from its start). A range that begins inside the window keeps
// what the window already holds, so a file read front to back is read once.
class FileSource final : public ByteSource {
 public:
  FileSource(int fd, std::uint64_t size, std::string path)
      : fd_(fd), size_(size), path_(std::move(path)), window_(1) {}
  std::uint64_t size() const override { return size_; }
  const char* View(std::uint64_t offset, std::uint64_t n) override {
    if (offset >= start_ && offset + n <= start_ + filled_) {
      return window_.data() + (offset - start_);
    }
    std::size_t kept = 0;
    if (offset >= start_ && offset < start_ + filled_) {
      kept = static_cast<std::size_t>(start_ + filled_ - offset);
      std::memmove(window_.data(), window_.data() + (offset - start_), kept);
    }
    const auto want = static_cast<std::size_t>(std::min(std::max(n, kBlock), size_ - offset));
    if (window_.size() < want) window_.resize(want);
    start_ = offset;
    filled_ = kept;
    while (filled_ < want) {
      const ssize_t got = ::pread(fd_, window_.data() + filled_, want - filled_,
                                  static_cast<off_t>(offset + filled_));
      if (got < 0 && errno == EINTR) continue;
      if (got <= 0) {
        error_ = path_ + ": read error" + At(offset + filled_) + ": " +
                 (got < 0 ? std::strerror(errno) : "the file shrank while being read");
        return nullptr;
      }
      filled_ += static_cast<std::size_t>(got);
    }
    return window_.data();
  }

 private:
  int fd_;
  std::uint64_t size_;
  std::string path_;
  std::vector<char> window_;  // never empty: a zero-length view has a valid pointer
  std::uint64_t start_ = 0;   // file offset of window_[0]
  std::size_t filled_ = 0;    // bytes of window_ read
};

std::uint64_t LoadU64(const char* p) {
  std::uint64_t v = 0;
  for (int k = 0; k < 8; ++k) {
    v |= static_cast<std::uint64_t>(static_cast<unsigned char>(p[k])) << (8 * k);
  }
  return v;
}

// Adds bytes [offset, offset + n) of src to *crc, kBlock at a time. False on a read error.
bool CrcRange(ByteSource& src, std::uint64_t offset, std::uint64_t n, std::uint32_t* crc) {
  while (n > 0) {
    const std::uint64_t block = std::min(n, kBlock);
    const char* p = src.View(offset, block);
    if (p == nullptr) return false;
    *crc = Crc32(p, static_cast<std::size_t>(block), *crc);
    offset += block;
    n -= block;
  }
  return true;
}

// The records whose content the reader looks at; the others (attachments and the indexes it
// does not use, unknown opcodes) only pass through the data section's CRC.
bool ReadsContent(std::uint8_t op) {
  switch (op) {
    case kHeader:
    case kFooter:
    case kSchema:
    case kChannel:
    case kMessage:
    case kChunk:
    case kMessageIndex:
    case kChunkIndex:
    case kStatistics:
    case kMetadata:
    case kDataEnd:
      return true;
    default:
      return false;
  }
}

// A Chunk record at `at` whose content has `len` bytes in the input (fewer than its declared
// length when !complete): start u64, end u64, uncompressed size u64, uncompressed CRC u32,
// compression string, records (u64-prefixed). Complete chunks have their CRC checked before
// any record is parsed; a cut chunk gives its records up to the last complete one. Its records
// are read one at a time, so a chunk cut short by a hostile length costs no more memory than
// its largest record. False when it is corrupt (with r->error) or on a read error (src.failed()).
bool ParseChunk(ByteSource& src, std::uint64_t at, std::uint64_t len, bool complete, ReadResult* r,
                const MessageCallback& on_message, const ReadOptions& options) {
  constexpr std::uint64_t kFixed = 8 + 8 + 8 + 4 + 4;  // up to the compression string's bytes
  const std::uint64_t content = at + 9;
  ChunkInfo info;
  info.offset = at;
  info.length = 9 + len;
  std::uint64_t usize = 0, rlen = 0;
  std::uint32_t ucrc = 0, clen = 0;
  std::string compression;
  bool header = len >= kFixed;
  if (header) {
    const char* p = src.View(content, kFixed);
    if (p == nullptr) return false;
    Cursor c(p, kFixed);
    c.U64(&info.message_start_time);
    c.U64(&info.message_end_time);
    c.U64(&usize);
    c.U32(&ucrc);
    c.U32(&clen);
    header = clen <= len - kFixed && len - kFixed - clen >= 8;
  }
  if (!header) {
    if (!complete) return true;  // cut inside the chunk's header: no records to recover
    r->error = "malformed Chunk" + At(at);
    return false;
  }
  const char* name_and_rlen = src.View(content + kFixed, clen + 8);
  if (name_and_rlen == nullptr) return false;
  compression.assign(name_and_rlen, clen);
  rlen = LoadU64(name_and_rlen + clen);
  if (!compression.empty()) {
    r->error = "compressed chunk (" + compression + ") not supported" + At(at);
    return false;
  }
  const std::uint64_t recs = content + kFixed + clen + 8;
  const std::uint64_t remaining = len - kFixed - clen - 8;
  if (complete && (rlen != remaining || rlen != usize)) {
    r->error = "malformed Chunk (record sizes disagree)" + At(at);
    return false;
  }
  const std::uint64_t available = std::min(rlen, remaining);
  if (complete && ucrc != 0) {
    std::uint32_t crc = 0;
    if (!CrcRange(src, recs, available, &crc)) return false;
    if (crc != ucrc) {
      r->error = "chunk CRC mismatch" + At(at);
      return false;
    }
  }
  if (info.message_end_time < options.start_time || info.message_start_time > options.end_time) {
    info.skipped = true;
    r->chunks.push_back(info);
    return true;
  }
  std::uint64_t j = 0;
  const std::uint64_t before = r->message_count;
  while (j < available) {
    if (available - j < 9) break;
    const char* h = src.View(recs + j, 9);
    if (h == nullptr) return false;
    const auto iop = static_cast<std::uint8_t>(h[0]);
    const std::uint64_t ilen = LoadU64(h + 1);
    if (ilen > available - j - 9) {
      if (complete) {
        r->error = "record overruns its chunk" + At(at);
        return false;
      }
      break;
    }
    const char* body = src.View(recs + j + 9, ilen);
    if (body == nullptr) return false;
    if (!ParseOne(iop, Cursor(body, static_cast<std::size_t>(ilen)), r, on_message, options, at)) {
      if (r->error.empty()) r->error = "malformed record in chunk" + At(at);
      return false;
    }
    j += 9 + ilen;
  }
  info.messages = r->message_count - before;
  r->chunks.push_back(info);
  return true;
}

// A read error ends the read whatever was found before it: not ok, and the error says why.
ReadResult ReadFailed(ReadResult* r, const ByteSource& src) {
  r->ok = false;
  r->truncated = false;
  r->complete = false;
  r->error = src.error();
  return std::move(*r);
}

// The reader over any source: what ReadMcap and ReadMcapFile share.
ReadResult Read(ByteSource& src, const MessageCallback& on_message, const ReadOptions& options) {
  ReadResult r;
  const std::uint64_t n = src.size();
  if (n < sizeof kMagic) {
    r.error = "not an MCAP file (bad magic)";
    return r;
  }
  const char* magic = src.View(0, sizeof kMagic);
  if (magic == nullptr) return ReadFailed(&r, src);
  if (std::memcmp(magic, kMagic, sizeof kMagic) != 0) {
    r.error = "not an MCAP file (bad magic)";
    return r;
  }
  std::uint32_t crc_before = Crc32(magic, sizeof kMagic);
  std::uint64_t i = sizeof kMagic;
  r.last_good_offset = i;
  bool saw_header = false;
  std::uint64_t summary_start = 0;
  while (i < n) {
    if (n - i < 9) {
      r.truncated = true;
      r.error = "truncated record header" + At(i);
      break;
    }
    const char* h = src.View(i, 9);
    if (h == nullptr) return ReadFailed(&r, src);
    const auto op = static_cast<std::uint8_t>(h[0]);
    const std::uint64_t len = LoadU64(h + 1);
    if (len > n - i - 9) {
      r.truncated = true;
      r.error = "truncated record (opcode " + std::to_string(op) + ")" + At(i);
      // An uncompressed chunk cut short still holds its complete records before the cut.
      if (op == kChunk && saw_header) {
        ParseChunk(src, i, n - i - 9, /*complete=*/false, &r, on_message, options);
        if (src.failed()) return ReadFailed(&r, src);
      }
      break;
    }
    if (!saw_header && op != kHeader) {
      r.error = "first record is not a Header" + At(i);
      return r;
    }
    saw_header = true;
    // A record the reader looks at is read in whole (one read; a chunk's views fall inside it).
    const char* content = nullptr;
    if (ReadsContent(op)) {
      const char* record = src.View(i, 9 + len);
      if (record == nullptr) return ReadFailed(&r, src);
      content = record + 9;
    }
    if (op == kDataEnd) {
      std::uint32_t crc = 0;
      Cursor c(content, static_cast<std::size_t>(len));
      if (!c.U32(&crc)) {
        r.error = "malformed DataEnd" + At(i);
        return r;
      }
      if (crc != 0 && crc != crc_before) {
        r.error = "data section CRC mismatch" + At(i);
        return r;
      }
      summary_start = i + 9 + len;
    }
    if (op == kChunk) {
      if (!ParseChunk(src, i, len, /*complete=*/true, &r, on_message, options)) {
        return src.failed() ? ReadFailed(&r, src) : r;
      }
    } else if (content != nullptr && !ParseOne(op, Cursor(content, static_cast<std::size_t>(len)),
                                               &r, on_message, options, i)) {
      if (r.error.empty()) r.error = "malformed record (opcode " + std::to_string(op) + ")" + At(i);
      return r;
    }
    if (op == kFooter) {
      Cursor c(content, static_cast<std::size_t>(len));
      std::uint64_t s_start = 0, s_off = 0;
      std::uint32_t s_crc = 0;
      c.U64(&s_start);
      c.U64(&s_off);
      c.U32(&s_crc);
      if (s_crc != 0 && s_start != 0) {
        if (s_start > i || s_start < summary_start) {
          r.error = "footer summary_start out of range" + At(i);
          return r;
        }
        std::uint32_t got = 0;
        if (!CrcRange(src, s_start, i + 9 + 16 - s_start, &got)) return ReadFailed(&r, src);
        if (got != s_crc) {
          r.error = "summary CRC mismatch" + At(i);
          return r;
        }
      }
      i += 9 + len;
      r.last_good_offset = i;
      const char* tail = n - i < sizeof kMagic ? nullptr : src.View(i, sizeof kMagic);
      if (src.failed()) return ReadFailed(&r, src);
      if (tail == nullptr || std::memcmp(tail, kMagic, sizeof kMagic) != 0) {
        r.truncated = true;
        r.error = "missing trailing magic";
        r.ok = true;
        return r;
      }
      r.ok = true;
      r.complete = true;
      return r;
    }
    if (!CrcRange(src, i, 9 + len, &crc_before)) return ReadFailed(&r, src);
    i += 9 + len;
    r.last_good_offset = i;
  }
  r.ok = true;
  r.truncated = true;
  if (r.error.empty()) r.error = "file ends before the footer";
  return r;
}

// Closes a file descriptor when it goes out of scope.
class Fd {
 public:
  explicit Fd(int fd) : fd_(fd) {}
  ~Fd() {
    if (fd_ >= 0) ::close(fd_);
  }
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  int get() const { return fd_; }

 private:
  int fd_;
};

}  // namespace

ReadResult ReadMcap(const std::string& bytes, const MessageCallback& on_message,
                    const ReadOptions& options) {
  MemorySource src(bytes);
  return Read(src, on_message, options);
}

ReadResult ReadMcapFile(const std::string& path, const MessageCallback& on_message,
                        const ReadOptions& options) {
  ReadResult r;
  const Fd fd(::open(path.c_str(), O_RDONLY | O_CLOEXEC));
  struct stat st {};
  if (fd.get() < 0 || ::fstat(fd.get(), &st) != 0) {
    r.error = path + ": cannot open: " + std::strerror(errno);
    return r;
  }
  if (S_ISREG(st.st_mode)) {
    FileSource src(fd.get(), static_cast<std::uint64_t>(st.st_size), path);
    return Read(src, on_message, options);
  }
  // A pipe or a device has no size to check lengths against: it is read whole first.
  std::string bytes;
  std::vector<char> buf(kBlock);
  for (;;) {
    const ssize_t got = ::read(fd.get(), buf.data(), buf.size());
    if (got < 0 && errno == EINTR) continue;
    if (got < 0) {
      r.error = path + ": read error: " + std::strerror(errno);
      return r;
    }
    if (got == 0) break;
    bytes.append(buf.data(), static_cast<std::size_t>(got));
  }
  return ReadMcap(bytes, on_message, options);
}

}  // namespace stewart::mcap
