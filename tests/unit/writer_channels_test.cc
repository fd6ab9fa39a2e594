// The recorder's channels per writer (common/mcap/writer_channels.h): one channel a writer,
// named by its identity; a re-discovered writer keeps its channel and the samples it was seen
// to send; what the set's earlier files hold of a writer is found by that identity.

#include "common/mcap/writer_channels.h"

#include <gtest/gtest.h>

#include <map>
#include <string>
#include <vector>

namespace stewart::mcap {
namespace {

using Meta = std::map<std::string, std::string>;

struct Made {
  std::vector<Meta> channels;  // channel id i + 1: channels[i]
  WriterChannels::MakeChannel Make() {
    return [this](const Meta& m) {
      channels.push_back(m);
      return static_cast<std::uint16_t>(channels.size());
    };
  }
};

TEST(WriterChannelsTest, OneChannelPerWriterNamedByItsIdentity) {
  Made made;
  WriterChannels direct(made.Make(), /*batched=*/false, "stewart_pose_demand", nullptr);
  EXPECT_EQ(direct.Find(11), nullptr);
  WriterChannels::Entry& a = direct.Add(11, {"wa", "pa", /*keeps_history=*/true});
  EXPECT_EQ(a.writer, 11u);
  EXPECT_EQ(a.channel, 1);
  EXPECT_EQ(a.recorded_up_to, -1);
  EXPECT_EQ(a.writer_guid, "wa");
  ASSERT_NE(a.seen, nullptr);  // a history: its samples can come twice
  EXPECT_EQ(direct.Add(12, {"wb", "pb", false}).seen, nullptr);  // volatile: every sample
  EXPECT_EQ(made.channels[0], (Meta{{"dds_participant_guid", "pa"}, {"dds_writer_guid", "wa"}}));
  EXPECT_EQ(made.channels[1], (Meta{{"dds_participant_guid", "pb"}, {"dds_writer_guid", "wb"}}));
  ASSERT_NE(direct.Find(11), nullptr);
  EXPECT_EQ(direct.Find(11)->channel, 1);
  EXPECT_EQ(direct.Find(12)->channel, 2);

  // Read from telemetry batches: the batch writer is named as such.
  WriterChannels batched(made.Make(), /*batched=*/true, "stewart_platform_state", nullptr);
  batched.Add(21, {"wc", "pc", true});
  EXPECT_EQ(made.channels[2],
            (Meta{{"dds_participant_guid", "pc"}, {"dds_batch_writer_guid", "wc"}}));
}

TEST(WriterChannelsTest, ARediscoveredWriterKeepsItsChannelAndWhatItSent) {
  Made made;
  WriterChannels ch(made.Make(), false, "stewart_mode_request", nullptr);
  ch.Add(1, {"w", "p", true}).seen->Insert(7);
  // Its lease expired and discovery found it again: a new handle, the same GUID.
  WriterChannels::Entry& again = ch.Add(2, {"w", "p", true});
  EXPECT_EQ(again.writer, 2u);
  EXPECT_EQ(again.channel, 1);
  ASSERT_NE(again.seen, nullptr);
  EXPECT_FALSE(again.seen->Insert(7));  // the history sent again is a second copy
  EXPECT_EQ(ch.Find(1)->seen, ch.Find(2)->seen);
  EXPECT_EQ(made.channels.size(), 1u);
}

TEST(WriterChannelsTest, AnUnknownWriterIsNeverTakenForAnother) {
  Made made;
  RecordedSet previous;
  previous.highest[{"stewart_mode_request", {{"dds_writer_guid", "?"}}}] = 50;
  WriterChannels ch(made.Make(), false, "stewart_mode_request", &previous);
  const WriterChannels::Entry first = ch.Add(1, {});  // discovery did not say: "?"
  const WriterChannels::Entry second = ch.Add(2, {});
  EXPECT_NE(first.channel, second.channel);
  EXPECT_EQ(first.recorded_up_to, -1);  // nor matched with what earlier files hold
  EXPECT_EQ(second.seen, nullptr);
  EXPECT_EQ(made.channels[0], (Meta{{"dds_participant_guid", "?"}, {"dds_writer_guid", "?"}}));
}

TEST(WriterChannelsTest, WhatTheEarlierFilesHoldOfTheWriter) {
  RecordedSet previous;
  const Meta recorded = {{"dds_participant_guid", "p"},
                         {"dds_batch_writer_guid", "w"},
                         {"dds_topic", "stewart_platform_state"},
                         {"proto_type", "stewart.msg.PlatformState"}};
  previous.highest[{"stewart_platform_state", recorded}] = 1234;
  previous.highest[{"stewart_reference", recorded}] = 99;  // another topic
  Made made;
  WriterChannels batched(made.Make(), true, "stewart_platform_state", &previous);
  EXPECT_EQ(batched.Add(1, {"w", "p", true}).recorded_up_to, 1234);
  EXPECT_EQ(batched.Add(2, {"w2", "p", true}).recorded_up_to, -1);  // another writer
  // The same writer read directly is another channel (dds_writer_guid, not the batch's).
  WriterChannels direct(made.Make(), false, "stewart_platform_state", &previous);
  EXPECT_EQ(direct.Add(1, {"w", "p", true}).recorded_up_to, -1);
  // The channel made carries no dds_topic: the recorder's MakeChannel adds it.
  EXPECT_EQ(made.channels[0].count("dds_topic"), 0u);
}

}  // namespace
}  // namespace stewart::mcap
