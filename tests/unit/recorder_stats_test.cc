// The recorder's bookkeeping (common/util/recorder_stats.h): which samples it writes, the
// sequence accounting of those written per writer and platform, and its statistics file.

#include "common/util/recorder_stats.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <random>
#include <string>
#include <vector>

namespace stewart {
namespace {

TEST(ShouldRecordTest, NotWhatEarlierFilesHoldNorASecondCopy) {
  TopicRecordStats stats;
  // The set's earlier files hold this writer's samples up to 10.
  EXPECT_FALSE(ShouldRecord(0, 10, nullptr, &stats));
  EXPECT_FALSE(ShouldRecord(10, 10, nullptr, &stats));
  EXPECT_EQ(stats.already_recorded, 2);
  EXPECT_TRUE(ShouldRecord(11, 10, nullptr, &stats));
  // Nothing recorded before (-1), a volatile writer (no window): every sample, even again.
  EXPECT_TRUE(ShouldRecord(0, -1, nullptr, &stats));
  EXPECT_TRUE(ShouldRecord(0, -1, nullptr, &stats));
  // A writer that keeps a history: each seq once.
  SeqWindow seen;
  EXPECT_TRUE(ShouldRecord(5, -1, &seen, &stats));
  EXPECT_FALSE(ShouldRecord(5, -1, &seen, &stats));
  EXPECT_TRUE(ShouldRecord(4, -1, &seen, &stats));  // late, not seen: kept
  EXPECT_EQ(stats.second_copies, 1);
  // Already recorded is decided first: such a sample is not marked seen.
  EXPECT_FALSE(ShouldRecord(7, 8, &seen, &stats));
  EXPECT_EQ(stats.already_recorded, 3);
  EXPECT_TRUE(ShouldRecord(7, -1, &seen, &stats));
  EXPECT_EQ(stats.samples, 0);  // counted when written (TopicSequenceCounter), not here
}

TEST(TopicSequenceCounterTest, EachWriterAndPlatformNumbersItsOwnSamples) {
  TopicRecordStats stats;
  TopicSequenceCounter counter(&stats);
  // Two writers (channels 1, 2: a controller and its hot standby) of platform 0, both from 0.
  for (std::uint64_t s = 0; s < 10; ++s) {
    counter.Add(1, 0, s);
    counter.Add(2, 0, s);
  }
  // Platform 7 on channel 1 numbers its own too.
  counter.Add(1, 7, 0);
  counter.Add(1, 7, 1);
  EXPECT_EQ(stats.samples, 22);
  EXPECT_EQ(stats.lost, 0);
  EXPECT_EQ(stats.duplicates, 0);
  EXPECT_EQ(stats.restarts, 0);
  counter.Add(1, 0, 13);  // 10, 11, 12 lost
  EXPECT_EQ(stats.lost, 3);
  counter.Add(1, 0, 11);  // late: it fills its gap
  EXPECT_EQ(stats.lost, 2);
  counter.Add(2, 0, 9);  // seen before on its writer
  EXPECT_EQ(stats.duplicates, 1);
  counter.Add(2, 0, 0);  // not a restart: within the window
  EXPECT_EQ(stats.duplicates, 2);
  for (std::uint64_t s = 10; s < 200; ++s) counter.Add(2, 0, s);
  counter.Add(2, 0, 0);  // 199 back: the writer restarted
  EXPECT_EQ(stats.restarts, 1);
  EXPECT_EQ(stats.samples, 22 + 4 + 190 + 1);
}

TEST(TopicSequenceCounterTest, AgreesWithOneSequenceTrackerPerStream) {
  // Randomised streams (fixed seed) against a SequenceTracker per (channel, platform): the
  // counter's totals are theirs summed.
  std::mt19937 rng(16);
  TopicRecordStats stats;
  TopicSequenceCounter counter(&stats);
  SequenceTracker reference[3][2];
  std::uint64_t next[3][2] = {};
  for (int i = 0; i < 20000; ++i) {
    const auto channel = static_cast<std::uint16_t>(rng() % 3);
    const auto platform = static_cast<std::uint32_t>(rng() % 2);
    std::uint64_t& n = next[channel][platform];
    const auto r = rng() % 100;
    std::uint64_t seq = 0;
    if (r < 5) {  // a gap
      n += 1 + rng() % 5;
      seq = n++;
    } else if (r < 10 && n > 3) {  // late, or again
      seq = n - 1 - rng() % 3;
    } else if (r == 99) {  // the writer restarts
      n = 0;
      seq = n++;
    } else {
      seq = n++;
    }
    counter.Add(channel, platform, seq);
    reference[channel][platform].Add(seq);
  }
  SequenceCounts sum;
  for (auto& c : reference) {
    for (auto& t : c) sum += t.counts();
  }
  EXPECT_EQ(stats.samples, sum.samples);
  EXPECT_EQ(stats.lost, sum.lost);
  EXPECT_EQ(stats.duplicates, sum.duplicates);
  EXPECT_EQ(stats.restarts, sum.restarts);
  EXPECT_GT(sum.lost, 0);
  EXPECT_GT(sum.duplicates, 0);
  EXPECT_GT(sum.restarts, 0);
}

TEST(FormatRecorderStatsJsonTest, TheStatisticsFile) {
  RecorderRunStats stats;
  EXPECT_EQ(FormatRecorderStatsJson(stats),
            "{\"messages\":0,\"bytes\":0,\"files\":0,\"last_file\":\"\",\"unwritten\":0,"
            "\"error\":\"\",\"writers_seen\":0,\"topics\":{}}");
  stats.messages = 12;
  stats.bytes = 3456;
  stats.files = 2;
  stats.last_file = "run/run-0001.mcap";
  stats.unwritten = 1;
  stats.error = "disk \"full\"";
  stats.writers_seen = 4;
  stats.topics["stewart_platform_state"] = {10, 1, 2, 3, 4, 5};
  stats.topics["stewart_mode_request"] = {};
  EXPECT_EQ(FormatRecorderStatsJson(stats),
            "{\"messages\":12,\"bytes\":3456,\"files\":2,\"last_file\":\"run/run-0001.mcap\","
            "\"unwritten\":1,\"error\":\"disk \\\"full\\\"\",\"writers_seen\":4,\"topics\":{"
            "\"stewart_mode_request\":{\"samples\":0,\"lost\":0,\"duplicates\":0,\"restarts\":0,"
            "\"already_recorded\":0,\"second_copies\":0},"
            "\"stewart_platform_state\":{\"samples\":10,\"lost\":1,\"duplicates\":2,"
            "\"restarts\":3,\"already_recorded\":4,\"second_copies\":5}}}");
}

}  // namespace
}  // namespace stewart
