// What a recording set holds already (common/mcap/recorded_set.h): the highest sequence per
// channel over the files a restarted recorder reads back, newest first, as far as its catch-up
// window reaches.

#include "common/mcap/recorded_set.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>

#include "common/mcap/file_set.h"
#include "common/mcap/rotating_writer.h"

namespace stewart::mcap {
namespace {

namespace fs = std::filesystem;

constexpr std::uint64_t kMs = 1'000'000;
constexpr std::uint64_t kT0 = 1'000'000'000'000;

std::string FreshDir(const std::string& name) {
  const std::string d = std::string(::testing::TempDir()) + "/recorded_set_" + name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

using Meta = std::map<std::string, std::string>;

Meta Writer(const std::string& guid, const std::string& topic) {
  return {{"dds_participant_guid", "p-" + guid},
          {"dds_writer_guid", guid},
          {"dds_topic", topic},
          {"proto_type", "stewart.msg.X"}};
}

// One file of the set: on each channel (topic, writer), messages seq first .. last, 1 ms of
// log time apart from `t0`.
struct Written {
  std::string topic, guid;
  std::uint32_t first, last;
};
void WriteFile(const std::string& base, std::uint64_t t0, const std::vector<Written>& channels) {
  RotatingWriter w(base, "", "test", RotationLimits{}, t0);
  const auto schema = w.AddSchema("stewart.msg.X", "protobuf", "");
  std::uint64_t t = t0;
  for (const Written& c : channels) {
    const auto ch = w.AddChannel(schema, c.topic, "protobuf", Writer(c.guid, c.topic));
    for (std::uint32_t s = c.first; s <= c.last; ++s) {
      w.WriteMessage(ch, s, t, t, "x");
      t += kMs;
    }
  }
  ASSERT_TRUE(w.Close());
}

TEST(RecordedSetTest, NothingBeforeTheFirstRun) {
  const std::string d = FreshDir("none");
  const RecordedSet set = ScanRecordedSet(d + "/run.mcap", 10 * kMs);
  EXPECT_TRUE(set.highest.empty());
  EXPECT_TRUE(set.files.empty());
  EXPECT_EQ(set.HighestSequence("stewart_platform_state", {}), -1);
}

TEST(RecordedSetTest, HighestSequencePerChannelOverTheFilesTheWindowReaches) {
  const std::string d = FreshDir("window");
  const std::string base = d + "/run.mcap";
  // Three runs of the recorder: run.mcap, run-0001.mcap, run-0002.mcap, each later in time.
  WriteFile(base, kT0, {{"stewart_platform_state", "a", 0, 99}});
  WriteFile(base, kT0 + 1000 * kMs,
            {{"stewart_platform_state", "a", 100, 149}, {"stewart_mode_request", "h", 0, 4}});
  WriteFile(base, kT0 + 2000 * kMs, {{"stewart_platform_state", "a", 150, 159}});
  ASSERT_EQ(FileSetIndices(base), (std::vector<int>{0, 1, 2}));

  // A short window: the newest file covers it (10 messages, 9 ms of log time).
  RecordedSet set = ScanRecordedSet(base, 5 * kMs);
  ASSERT_EQ(set.files.size(), 1u);
  EXPECT_EQ(set.files[0].path, FileSetPath(base, 2));
  EXPECT_EQ(set.files[0].messages, 10u);
  EXPECT_TRUE(set.files[0].ok);
  EXPECT_EQ(set.HighestSequence("stewart_platform_state", Writer("a", "stewart_platform_state")),
            159);
  EXPECT_EQ(set.HighestSequence("stewart_mode_request", Writer("h", "stewart_mode_request")), -1);

  // A window back into the second file: its writers too.
  set = ScanRecordedSet(base, 500 * kMs);
  ASSERT_EQ(set.files.size(), 2u);
  EXPECT_EQ(set.files[1].path, FileSetPath(base, 1));
  EXPECT_EQ(set.files[1].messages, 55u);
  EXPECT_EQ(set.HighestSequence("stewart_mode_request", Writer("h", "stewart_mode_request")), 4);
  EXPECT_EQ(set.highest.size(), 2u);

  // Longer than the whole set: every file, newest first.
  set = ScanRecordedSet(base, 100'000 * kMs);
  ASSERT_EQ(set.files.size(), 3u);
  EXPECT_EQ(set.files[2].path, base);
  EXPECT_EQ(set.files[2].messages, 100u);
  EXPECT_EQ(set.HighestSequence("stewart_platform_state", Writer("a", "stewart_platform_state")),
            159);
}

TEST(RecordedSetTest, AChannelMatchesWhenItsMetadataHoldsEveryEntryAsked) {
  const std::string d = FreshDir("match");
  const std::string base = d + "/run.mcap";
  WriteFile(base, kT0,
            {{"stewart_platform_state", "a", 0, 9}, {"stewart_platform_state", "b", 0, 19}});
  const RecordedSet set = ScanRecordedSet(base, 1000 * kMs);
  // The recorder asks with the writer's identity and the topic (not proto_type): a subset.
  EXPECT_EQ(
      set.HighestSequence("stewart_platform_state", {{"dds_participant_guid", "p-a"},
                                                     {"dds_writer_guid", "a"},
                                                     {"dds_topic", "stewart_platform_state"}}),
      9);
  EXPECT_EQ(set.HighestSequence("stewart_platform_state", {{"dds_writer_guid", "b"}}), 19);
  EXPECT_EQ(set.HighestSequence("stewart_platform_state", {{"dds_writer_guid", "c"}}), -1);
  EXPECT_EQ(set.HighestSequence("stewart_platform_state",
                                {{"dds_writer_guid", "a"}, {"dds_participant_guid", "p-b"}}),
            -1);
  EXPECT_EQ(set.HighestSequence("stewart_reference", {{"dds_writer_guid", "a"}}), -1);
  // Nothing asked: any channel of the topic, the last in key order ("b").
  EXPECT_EQ(set.HighestSequence("stewart_platform_state", {}), 19);
}

TEST(RecordedSetTest, ADamagedFileCountsUpToTheFaultAndSaysWhy) {
  const std::string d = FreshDir("damaged");
  const std::string base = d + "/run.mcap";
  WriteFile(base, kT0, {{"stewart_platform_state", "a", 0, 9}});
  { std::ofstream(FileSetPath(base, 1)) << "not an MCAP file"; }
  const RecordedSet set = ScanRecordedSet(base, 1000 * kMs);
  ASSERT_EQ(set.files.size(), 2u);
  EXPECT_FALSE(set.files[0].ok);
  EXPECT_FALSE(set.files[0].error.empty());
  EXPECT_EQ(set.files[0].messages, 0u);
  EXPECT_TRUE(set.files[1].ok);  // the window is not covered by the bad file: read on
  EXPECT_EQ(set.HighestSequence("stewart_platform_state", {{"dds_writer_guid", "a"}}), 9);
}

}  // namespace
}  // namespace stewart::mcap
