#include <cstdio>
#include <random>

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

std::string TempPath(const std::string& name) {
  return std::string(::testing::TempDir()) + "/" + name;
}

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

// The eight-bytes-at-a-time CRC against the definition, one bit at a time: every length up to
// 300 at every alignment, and split anywhere.
TEST(Crc32Test, SlicedEqualsBitwiseDefinition) {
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

}  // namespace
}  // namespace stewart::mcap
