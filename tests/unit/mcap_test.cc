#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <random>
#include <sstream>

#include <gtest/gtest.h>

#include "common/mcap/crc32.h"
#include "common/mcap/mcap_format.h"
#include "common/mcap/mcap_reader.h"
#include "common/mcap/mcap_writer.h"
#include "tests/mcap_layout.h"

namespace stewart::mcap {
namespace {

using testing_layout::MessageRecordEnds;
using testing_layout::U64At;

// A file of this process in the temporary directory (test processes run side by side); they
// are removed when the tests end.
std::string TempPrefix() { return "mcap_test-" + std::to_string(::getpid()) + "-"; }
std::string TempPath(const std::string& name) {
  return ::testing::TempDir() + TempPrefix() + name;  // TempDir() ends with a slash
}

class RemoveTempFiles : public ::testing::Environment {
 public:
  void TearDown() override {
    std::error_code ec;
    for (const auto& e : std::filesystem::directory_iterator(::testing::TempDir(), ec)) {
      if (e.path().filename().string().rfind(TempPrefix(), 0) == 0) {
        std::filesystem::remove_all(e.path(), ec);
      }
    }
  }
};
[[maybe_unused]] ::testing::Environment* const kRemoveTempFiles =
    ::testing::AddGlobalTestEnvironment(new RemoveTempFiles);

std::string Slurp(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  std::string s;
  char buf[65536];
  size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) s.append(buf, n);
  std::fclose(f);
  return s;
}

// Writes `n` messages on two channels in chunks of about 256 bytes; message i carries "msg-i".
std::string WriteSample(const std::string& path, int n, bool close = true) {
  McapWriter w(path, "", "test", /*chunk_size=*/256);
  const auto schema = w.AddSchema("test.Msg", "protobuf",
                                  std::string("\x0a\x03"
                                              "abc",
                                              5));
  const auto a = w.AddChannel(schema, "topic_a", "protobuf", {{"k", "v"}});
  const auto b = w.AddChannel(schema, "topic_b", "protobuf", {});
  w.WriteMetadata("run", {{"config_toml", "[plant]\ndt = 0.001\n"}});
  for (int i = 0; i < n; ++i) {
    w.WriteMessage(i % 2 == 0 ? a : b, static_cast<uint32_t>(i), 1000 + static_cast<uint64_t>(i),
                   500 + static_cast<uint64_t>(i), "msg-" + std::to_string(i));
  }
  if (close) {
    w.Close();
  } else {
    w.Flush();
  }
  return Slurp(path);
}

TEST(Crc32Test, KnownVectorAndChaining) {
  EXPECT_EQ(Crc32("123456789", 9), 0xCBF43926u);  // the CRC-32 check value
  EXPECT_EQ(Crc32("6789", 4, Crc32("12345", 5)), 0xCBF43926u);
}

// zlib's CRC against the definition, one bit at a time: every length up to 300 at every
// alignment, and split anywhere.
TEST(Crc32Test, EqualsBitwiseDefinition) {
  auto bitwise = [](const unsigned char* p, std::size_t n) {
    std::uint32_t crc = 0xFFFFFFFFu;
    for (std::size_t i = 0; i < n; ++i) {
      crc ^= p[i];
      for (int b = 0; b < 8; ++b) crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
    }
    return ~crc;
  };
  std::mt19937 rng(7);
  std::vector<unsigned char> buf(320);
  for (auto& b : buf) b = static_cast<unsigned char>(rng());
  for (std::size_t offset = 0; offset < 8; ++offset) {
    for (std::size_t n = 0; n <= 300; ++n) {
      const unsigned char* p = buf.data() + offset;
      const std::uint32_t want = bitwise(p, n);
      ASSERT_EQ(Crc32(p, n), want) << "offset " << offset << " length " << n;
      const std::size_t cut = n == 0 ? 0 : rng() % n;
      ASSERT_EQ(Crc32(p + cut, n - cut, Crc32(p, cut)), want) << "cut at " << cut;
    }
  }
}

TEST(McapTest, RoundTripWithSummaryAndCrcs) {
  const std::string bytes = WriteSample(TempPath("rt.mcap"), 100);
  std::vector<Message> got;
  std::vector<std::string> topics;
  const ReadResult r = ReadMcap(bytes, [&](const Channel& c, const Message& m) {
    got.push_back(m);
    topics.push_back(c.topic);
  });
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_TRUE(r.complete);
  EXPECT_FALSE(r.truncated);
  EXPECT_EQ(r.library, "test");
  ASSERT_EQ(got.size(), 100u);
  for (int i = 0; i < 100; ++i) {
    EXPECT_EQ(got[static_cast<size_t>(i)].data, "msg-" + std::to_string(i));
    EXPECT_EQ(got[static_cast<size_t>(i)].log_time, 1000u + static_cast<uint64_t>(i));
    EXPECT_EQ(got[static_cast<size_t>(i)].publish_time, 500u + static_cast<uint64_t>(i));
    EXPECT_EQ(topics[static_cast<size_t>(i)], i % 2 == 0 ? "topic_a" : "topic_b");
  }
  ASSERT_EQ(r.schemas.size(), 1u);
  EXPECT_EQ(r.schemas.at(1).name, "test.Msg");
  EXPECT_EQ(r.channels.at(0).metadata.at("k"), "v");
  ASSERT_TRUE(r.has_statistics);
  EXPECT_EQ(r.statistics.message_count, 100u);
  EXPECT_EQ(r.statistics.channel_count, 2u);
  EXPECT_EQ(r.statistics.metadata_count, 1u);
  EXPECT_EQ(r.statistics.channel_message_counts.at(0), 50u);
  EXPECT_EQ(r.statistics.message_start_time, 1000u);
  EXPECT_EQ(r.statistics.message_end_time, 1099u);
  ASSERT_EQ(r.metadata.size(), 1u);
  EXPECT_EQ(r.metadata[0].second.at("config_toml"), "[plant]\ndt = 0.001\n");
  // Ends with the magic; the footer points at the summary, and each Summary Offset record
  // points at a group of records of its opcode inside the summary section.
  EXPECT_EQ(bytes.substr(bytes.size() - 8), std::string(kMagic, 8));
  auto u64 = [&](size_t at) { return U64At(bytes, at); };
  const size_t footer = bytes.size() - 8 - (9 + 20);
  ASSERT_EQ(static_cast<uint8_t>(bytes[footer]), kFooter);
  const uint64_t summary_start = u64(footer + 9), offsets_start = u64(footer + 17);
  ASSERT_LT(summary_start, offsets_start);
  int groups = 0;
  for (size_t i = offsets_start; i < footer; ++groups) {
    ASSERT_EQ(static_cast<uint8_t>(bytes[i]), kSummaryOffset);
    const uint8_t opcode = static_cast<uint8_t>(bytes[i + 9]);
    const uint64_t start = u64(i + 10), length = u64(i + 18);
    EXPECT_GE(start, summary_start);
    EXPECT_LE(start + length, offsets_start);
    EXPECT_EQ(static_cast<uint8_t>(bytes[start]), opcode);
    i += 9 + u64(i + 1);
  }
  EXPECT_EQ(groups, 5);  // schemas, channels, statistics, metadata index, chunk index

  // Chunks: the summary's Chunk Index records describe the chunks the data section holds,
  // and each chunk's Message Index records list every message in it.
  ASSERT_GT(r.chunks.size(), 5u);
  ASSERT_EQ(r.chunk_indexes.size(), r.chunks.size());
  EXPECT_EQ(r.statistics.chunk_count, r.chunks.size());
  uint64_t indexed = 0;
  for (size_t k = 0; k < r.chunks.size(); ++k) {
    const ChunkInfo& c = r.chunks[k];
    const ChunkIndex& ci = r.chunk_indexes[k];
    EXPECT_EQ(ci.chunk_start_offset, c.offset);
    EXPECT_EQ(ci.chunk_length, c.length);
    EXPECT_EQ(ci.message_start_time, c.message_start_time);
    EXPECT_EQ(ci.message_end_time, c.message_end_time);
    EXPECT_EQ(static_cast<uint8_t>(bytes[ci.chunk_start_offset]), kChunk);
    EXPECT_EQ(ci.compression, "");
    EXPECT_EQ(c.indexed_messages, c.messages);
    indexed += c.indexed_messages;
    // Each message index entry points at a Message record of its channel with its log time.
    const size_t records = c.offset + 9 + 8 + 8 + 8 + 4 + 4 + 8;
    for (const auto& [channel, at] : ci.message_index_offsets) {
      ASSERT_EQ(static_cast<uint8_t>(bytes[at]), kMessageIndex);
      const size_t entries = at + 9 + 2 + 4;
      const uint32_t n = static_cast<uint32_t>(U64At(bytes, at + 9 + 2) & 0xFFFFFFFFu) / 16;
      for (uint32_t e = 0; e < n; ++e) {
        const uint64_t log_time = u64(entries + 16 * e), off = u64(entries + 16 * e + 8);
        const size_t m = records + off;
        ASSERT_EQ(static_cast<uint8_t>(bytes[m]), kMessage);
        EXPECT_EQ(static_cast<uint8_t>(bytes[m + 9]) | (static_cast<uint8_t>(bytes[m + 10]) << 8),
                  channel);
        EXPECT_EQ(u64(m + 9 + 2 + 4), log_time);
      }
    }
  }
  EXPECT_EQ(indexed, 100u);
}

// A time window delivers exactly the messages inside it and skips whole chunks outside it.
TEST(McapTest, TimeWindowSkipsChunks) {
  const std::string bytes = WriteSample(TempPath("window.mcap"), 100);
  ReadOptions window;
  window.start_time = 1040;
  window.end_time = 1059;
  std::vector<uint64_t> times;
  const ReadResult r = ReadMcap(
      bytes, [&](const Channel&, const Message& m) { times.push_back(m.log_time); }, window);
  ASSERT_TRUE(r.ok) << r.error;
  ASSERT_EQ(times.size(), 20u);
  EXPECT_EQ(times.front(), 1040u);
  EXPECT_EQ(times.back(), 1059u);
  int skipped = 0;
  for (const auto& c : r.chunks) skipped += c.skipped ? 1 : 0;
  EXPECT_GT(skipped, 0);
}

// A killed recorder: flushed but never closed. Every message is read; the file is truncated.
TEST(McapTest, UnclosedFileIsReadUpToTheLastRecord) {
  const std::string bytes = WriteSample(TempPath("open.mcap"), 40, /*close=*/false);
  uint64_t n = 0;
  const ReadResult r = ReadMcap(bytes, [&](const Channel&, const Message&) { ++n; });
  EXPECT_TRUE(r.ok) << r.error;
  EXPECT_TRUE(r.truncated);
  EXPECT_FALSE(r.complete);
  EXPECT_EQ(n, 40u);
}

// Cut at many random offsets: never a crash, and every message wholly before the cut is read.
TEST(McapTest, TruncationAtRandomOffsets) {
  const std::string bytes = WriteSample(TempPath("cut.mcap"), 200);
  const std::vector<size_t> ends = MessageRecordEnds(bytes);
  ASSERT_EQ(ends.size(), 200u);
  std::mt19937 rng(7);
  std::uniform_int_distribution<size_t> cut(0, bytes.size() - 1);
  for (int trial = 0; trial < 200; ++trial) {
    const size_t at = cut(rng);
    uint64_t n = 0;
    const ReadResult r =
        ReadMcap(bytes.substr(0, at), [&](const Channel&, const Message&) { ++n; });
    const auto expected =
        static_cast<uint64_t>(std::upper_bound(ends.begin(), ends.end(), at) - ends.begin());
    EXPECT_EQ(n, expected) << "cut at " << at;
    if (at >= 8) {
      EXPECT_TRUE(r.ok) << r.error << " (cut at " << at << ")";
      EXPECT_TRUE(r.truncated);
    } else {
      EXPECT_FALSE(r.ok);
    }
  }
}

TEST(McapTest, RejectsNonMcapAndCorruption) {
  EXPECT_FALSE(ReadMcap("").ok);
  EXPECT_FALSE(ReadMcap("hello, world, this is not mcap").ok);
  std::string bytes = WriteSample(TempPath("bad.mcap"), 20);
  // Flip one byte inside a message payload: the data section CRC catches it.
  std::string flipped = bytes;
  const size_t pos = flipped.find("msg-7");
  ASSERT_NE(pos, std::string::npos);
  flipped[pos] = 'X';
  ReadResult r = ReadMcap(flipped);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.error.find("CRC"), std::string::npos) << r.error;
  // A record length pointing past the end is truncation, not a crash.
  std::string huge = bytes.substr(0, 8 + 9 + 10);
  huge[8 + 1 + 7] = '\x7f';
  EXPECT_NO_FATAL_FAILURE(ReadMcap(huge));
  // Random garbage after a valid magic never crashes.
  std::mt19937 rng(3);
  for (int trial = 0; trial < 200; ++trial) {
    std::string junk(kMagic, 8);
    const size_t len = rng() % 400;
    for (size_t i = 0; i < len; ++i) junk.push_back(static_cast<char>(rng()));
    const ReadResult j = ReadMcap(junk);
    (void)j;
  }
}

// ---- ReadMcapFile streams the file; it must say exactly what ReadMcap says of its bytes. ----

void WriteFile(const std::string& path, const std::string& bytes) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  ASSERT_NE(f, nullptr) << path;
  ASSERT_EQ(std::fwrite(bytes.data(), 1, bytes.size(), f), bytes.size());
  ASSERT_EQ(std::fclose(f), 0);
}

// Everything a read reports, and every message it delivered, as text (so that a difference
// shows as a readable diff).
std::string Transcript(const ReadResult& r, const std::string& messages) {
  std::ostringstream os;
  os << "ok " << r.ok << " truncated " << r.truncated << " complete " << r.complete << "\nerror "
     << r.error << "\nprofile " << r.profile << " library " << r.library << "\n";
  for (const auto& [id, s] : r.schemas) {
    os << "schema " << id << " " << s.id << " " << s.name << " " << s.encoding << " "
       << testing::PrintToString(s.data) << "\n";
  }
  for (const auto& [id, c] : r.channels) {
    os << "channel " << id << " " << c.id << " " << c.schema_id << " " << c.topic << " "
       << c.message_encoding << " " << testing::PrintToString(c.metadata) << "\n";
  }
  for (const auto& [name, entries] : r.metadata) {
    os << "metadata " << name << " " << testing::PrintToString(entries) << "\n";
  }
  const Statistics& s = r.statistics;
  os << "statistics " << r.has_statistics << " " << s.message_count << " " << s.schema_count << " "
     << s.channel_count << " " << s.attachment_count << " " << s.metadata_count << " "
     << s.chunk_count << " " << s.message_start_time << " " << s.message_end_time << " "
     << testing::PrintToString(s.channel_message_counts) << "\n";
  os << "messages " << r.message_count << " last_good_offset " << r.last_good_offset << "\n";
  for (const ChunkInfo& c : r.chunks) {
    os << "chunk " << c.offset << " " << c.length << " " << c.message_start_time << " "
       << c.message_end_time << " " << c.messages << " " << c.indexed_messages << " " << c.skipped
       << "\n";
  }
  for (const ChunkIndex& c : r.chunk_indexes) {
    os << "chunk index " << c.message_start_time << " " << c.message_end_time << " "
       << c.chunk_start_offset << " " << c.chunk_length << " "
       << testing::PrintToString(c.message_index_offsets) << " " << c.message_index_length << " "
       << c.compression << " " << c.compressed_size << " " << c.uncompressed_size << "\n";
  }
  return os.str() + messages;
}

// Appends each delivered message, with the channel it came on, to *out.
MessageCallback Record(std::string* out) {
  return [out](const Channel& c, const Message& m) {
    std::ostringstream os;
    os << "message " << c.id << " " << c.topic << " " << m.channel_id << " " << m.sequence << " "
       << m.log_time << " " << m.publish_time << " " << testing::PrintToString(m.data) << "\n";
    *out += os.str();
  };
}

std::string ReadBytes(const std::string& bytes, const ReadOptions& options) {
  std::string messages;
  const ReadResult r = ReadMcap(bytes, Record(&messages), options);
  return Transcript(r, messages);
}

std::string ReadFile(const std::string& path, const ReadOptions& options) {
  std::string messages;
  const ReadResult r = ReadMcapFile(path, Record(&messages), options);
  return Transcript(r, messages);
}

ReadOptions Window(std::uint64_t start, std::uint64_t end) {
  ReadOptions o;
  o.start_time = start;
  o.end_time = end;
  return o;
}

// The windows every input is read with: none, the fuzz target's, one inside WriteSample's
// times, and one that holds nothing.
const std::vector<ReadOptions>& Windows() {
  static const std::vector<ReadOptions> windows = {ReadOptions{}, Window(1, 1000),
                                                   Window(1040, 1059), Window(5000, 4000)};
  return windows;
}

// Writes `bytes` to a file and checks that ReadMcapFile reports what ReadMcap does, in every
// window. True when they agree (so that callers can stop at the first difference).
bool FileReadMatches(const std::string& bytes, const std::string& what) {
  const std::string path = TempPath("same.mcap");
  std::remove(path.c_str());  // a new file: ext4 flushes a file truncated and rewritten on close
  WriteFile(path, bytes);
  for (const ReadOptions& o : Windows()) {
    const std::string want = ReadBytes(bytes, o);
    const std::string got = ReadFile(path, o);
    EXPECT_EQ(got, want) << what << ", window [" << o.start_time << ", " << o.end_time << "]";
    if (got != want) return false;
  }
  return true;
}

// Sets the CRCs of chunks, DataEnd and the footer to 0 (not checked), so that corrupted bytes
// reach the parser instead of failing a CRC check.
std::string WithoutCrcs(std::string bytes) {
  size_t i = 8;
  while (i + 9 <= bytes.size()) {
    const uint64_t len = U64At(bytes, i + 1);
    if (len > bytes.size() - i - 9) break;
    const auto op = static_cast<uint8_t>(bytes[i]);
    size_t crc_at = 0;
    if (op == kChunk) crc_at = i + 9 + 24;
    if (op == kDataEnd) crc_at = i + 9;
    if (op == kFooter) crc_at = i + 9 + 16;
    if (crc_at != 0) bytes.replace(crc_at, 4, 4, '\0');
    i += 9 + len;
  }
  return bytes;
}

std::filesystem::path FuzzCorpus() {
  // CMake compiles this file by its absolute path; the corpus is tests/fuzz/corpus/mcap.
  return std::filesystem::path(__FILE__).parent_path().parent_path() / "fuzz" / "corpus" / "mcap";
}

TEST(McapFileTest, FuzzCorpusReadsAsInMemory) {
  const std::filesystem::path dir = FuzzCorpus();
  ASSERT_TRUE(std::filesystem::is_directory(dir)) << dir;
  std::vector<std::filesystem::path> inputs;
  for (const auto& e : std::filesystem::directory_iterator(dir)) inputs.push_back(e.path());
  std::sort(inputs.begin(), inputs.end());
  ASSERT_GT(inputs.size(), 100u);
  for (const auto& input : inputs) {
    if (!FileReadMatches(Slurp(input.string()), input.filename().string())) return;
  }
}

TEST(McapFileTest, WriterFilesReadAsInMemory) {
  EXPECT_TRUE(FileReadMatches(WriteSample(TempPath("w100.mcap"), 100), "closed, 100"));
  EXPECT_TRUE(FileReadMatches(WriteSample(TempPath("w40.mcap"), 40, false), "unclosed, 40"));
  EXPECT_TRUE(FileReadMatches(WriteSample(TempPath("w0.mcap"), 0), "closed, empty"));
  EXPECT_TRUE(FileReadMatches(WithoutCrcs(WriteSample(TempPath("w9.mcap"), 9)), "no CRCs"));
  // Records larger than the file reader's 1 MiB window, in and out of chunks.
  const std::string path = TempPath("big.mcap");
  {
    McapWriter w(path, "", "test", /*chunk_size=*/3 << 20);
    const auto schema = w.AddSchema("s", "protobuf", std::string(2 << 20, 's'));
    const auto ch = w.AddChannel(schema, "t", "protobuf", {});
    for (int i = 0; i < 12; ++i) {
      w.WriteMessage(ch, static_cast<uint32_t>(i), static_cast<uint64_t>(i), 0,
                     std::string(static_cast<size_t>(i) << 17, static_cast<char>('a' + i)));
    }
    w.WriteMetadata("big", {{"k", std::string(1500000, 'm')}});
    w.Close();
  }
  EXPECT_TRUE(FileReadMatches(Slurp(path), "large records"));
}

// Every prefix of a small file: a record cut anywhere, inside a chunk too.
TEST(McapFileTest, EveryTruncationReadsAsInMemory) {
  const std::string bytes = WriteSample(TempPath("prefix.mcap"), 24);
  for (size_t n = 0; n <= bytes.size(); ++n) {
    if (!FileReadMatches(bytes.substr(0, n), "prefix of " + std::to_string(n))) return;
  }
}

// Seeded random byte flips, with the CRCs on (mostly CRC mismatches) and off (the parser sees
// the damage: bad lengths, unknown channels, malformed records).
TEST(McapFileTest, RandomByteFlipsReadAsInMemory) {
  const std::string sample = WriteSample(TempPath("flip.mcap"), 30);
  const std::string plain = WithoutCrcs(sample);
  std::mt19937 rng(11);
  for (int trial = 0; trial < 600; ++trial) {
    std::string bytes = trial % 2 == 0 ? sample : plain;
    const int flips = 1 + static_cast<int>(rng() % 3);
    for (int k = 0; k < flips; ++k) {
      const size_t at = rng() % bytes.size();
      bytes[at] = static_cast<char>(bytes[at] ^ static_cast<char>(1 + rng() % 255));
    }
    if (rng() % 4 == 0) bytes.resize(rng() % bytes.size());
    if (!FileReadMatches(bytes, "trial " + std::to_string(trial))) return;
  }
}

// Lengths far beyond the file (2^60, 2^64 - 1) on every kind of record: truncation, never an
// allocation of that size, and the same answer from the file.
TEST(McapFileTest, HostileLengthsReadAsInMemory) {
  const std::string sample = WithoutCrcs(WriteSample(TempPath("hostile.mcap"), 12));
  std::vector<size_t> length_fields;  // of the top-level records and those inside chunks
  for (size_t i = 8; i + 9 <= sample.size();) {
    length_fields.push_back(i + 1);
    const uint64_t len = U64At(sample, i + 1);
    if (static_cast<uint8_t>(sample[i]) == kChunk) {
      const size_t records = i + 9 + 8 + 8 + 8 + 4 + 4 + 8;
      length_fields.push_back(records - 8);  // the records' length
      for (size_t j = records; j < i + 9 + len; j += 9 + U64At(sample, j + 1)) {
        length_fields.push_back(j + 1);
      }
    }
    i += 9 + len;
  }
  ASSERT_GT(length_fields.size(), 20u);
  for (const uint64_t huge : {uint64_t{1} << 60, ~uint64_t{0}, uint64_t{1} << 32}) {
    for (const size_t at : length_fields) {
      std::string bytes = sample;
      for (int k = 0; k < 8; ++k)
        bytes[at + static_cast<size_t>(k)] = static_cast<char>(huge >> (8 * k));
      if (!FileReadMatches(bytes, "length " + std::to_string(huge) + " at " + std::to_string(at))) {
        return;
      }
    }
  }
}

TEST(McapFileTest, MissingFileAndDirectoryNameThePathAndReason) {
  const std::string missing = TempPath("no-such-dir") + "/x.mcap";
  ReadResult r = ReadMcapFile(missing);
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.error, missing + ": cannot open: No such file or directory");
  const std::string dir = TempPath("a-directory");
  std::filesystem::create_directories(dir);
  r = ReadMcapFile(dir);
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.error, dir + ": read error: Is a directory");
}

// A pipe has no size: it is read whole, with the same answer. (The file is smaller than the
// pipe's buffer, so it is written before it is read.)
TEST(McapFileTest, PipeReadsAsInMemory) {
  const std::string bytes = WriteSample(TempPath("pipe.mcap"), 50);
  ASSERT_LT(bytes.size(), 65536u);  // a Linux pipe holds 64 KiB
  int fds[2];
  ASSERT_EQ(::pipe(fds), 0);
  ASSERT_EQ(::write(fds[1], bytes.data(), bytes.size()), static_cast<ssize_t>(bytes.size()));
  ::close(fds[1]);
  const std::string got = ReadFile("/dev/fd/" + std::to_string(fds[0]), ReadOptions{});
  ::close(fds[0]);
  EXPECT_EQ(got, ReadBytes(bytes, ReadOptions{}));
}

// A read that fails half way (here the file is cut while it is read) ends the read: not ok,
// and the error names the file, the offset and the reason.
TEST(McapFileTest, ReadErrorIsAnErrorNotACrash) {
  const std::string path = TempPath("shrinks.mcap");
  {
    McapWriter w(path, "", "test", /*chunk_size=*/64 << 10);
    const auto schema = w.AddSchema("s", "protobuf", "");
    const auto ch = w.AddChannel(schema, "t", "protobuf", {});
    for (int i = 0; i < 4000; ++i) {
      w.WriteMessage(ch, static_cast<uint32_t>(i), static_cast<uint64_t>(i), 0,
                     std::string(1000, 'x'));
    }
    w.Close();
  }
  uint64_t delivered = 0;
  const ReadResult r = ReadMcapFile(path, [&](const Channel&, const Message&) {
    if (delivered++ == 0) {
      ASSERT_EQ(::truncate(path.c_str(), 100), 0);
    }
  });
  EXPECT_FALSE(r.ok);
  EXPECT_FALSE(r.truncated);
  EXPECT_FALSE(r.complete);
  EXPECT_EQ(r.error.rfind(path + ": read error at byte ", 0), 0u) << r.error;
  EXPECT_NE(r.error.find("the file shrank while being read"), std::string::npos) << r.error;
  EXPECT_GT(delivered, 0u);
  EXPECT_LT(delivered, 4000u);
}

long MaxRssKiB() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss;
}

// Memory is bounded by the largest record, not the file: reading a 256 MiB recording (1 MiB
// chunks of small messages) raises the peak RSS by far less than the file's size (about 1 s).
TEST(McapFileTest, ReadingALargeFileNeedsLittleMemory) {
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
  GTEST_SKIP() << "the sanitizer's allocator keeps freed memory";
#endif
  const std::string path = TempPath("large.mcap");
  const std::string payload(200, 'p');
  uint64_t written = 0;
  {
    McapWriter w(path, "", "test");
    const auto schema = w.AddSchema("s", "protobuf", "");
    const auto ch = w.AddChannel(schema, "t", "protobuf", {});
    for (uint32_t i = 0; w.bytes_written() < (uint64_t{256} << 20); ++i, ++written) {
      w.WriteMessage(ch, i, i, i, payload);
    }
    w.Close();
  }
  const long before = MaxRssKiB();
  uint64_t delivered = 0;
  const ReadResult r = ReadMcapFile(path, [&](const Channel&, const Message&) { ++delivered; });
  const long growth_kib = MaxRssKiB() - before;
  std::remove(path.c_str());
  ASSERT_TRUE(r.complete) << r.error;
  EXPECT_EQ(delivered, written);
  EXPECT_LT(growth_kib, 64 * 1024) << "peak RSS grew by " << growth_kib << " KiB";
  RecordProperty("rss_growth_kib", std::to_string(growth_kib));
}

}  // namespace
}  // namespace stewart::mcap
