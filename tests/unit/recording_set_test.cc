// A recording as a set of files: the names (file_set.h), rotation by size and by time
// (rotating_writer.h), a restarted writer continuing the numbering, and the set read back as
// one run (LoadRecording), with what no file holds counted exactly.

#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <random>

#include <gtest/gtest.h>

#include "common/mcap/file_set.h"
#include "common/mcap/mcap_reader.h"
#include "common/mcap/rotating_writer.h"
#include "common/telemetry/recording.h"
#include "stewart.pb.h"

namespace stewart {
namespace {

namespace fs = std::filesystem;

std::string FreshDir(const std::string& name) {
  const std::string d = std::string(::testing::TempDir()) + "/recording_set_" + name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

void Touch(const std::string& path) { std::ofstream(path) << "x"; }

std::string ReadText(const std::string& path) {
  std::ifstream in(path);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

TEST(FileSetTest, NamesIndicesAndTheOrderOfASet) {
  EXPECT_EQ(mcap::FileSetPath("/d/run.mcap", 0), "/d/run.mcap");
  EXPECT_EQ(mcap::FileSetPath("/d/run.mcap", 1), "/d/run-0001.mcap");
  EXPECT_EQ(mcap::FileSetPath("run.mcap", 12345), "run-12345.mcap");
  EXPECT_EQ(mcap::FileSetPath("/d/run", 2), "/d/run-0002.mcap");

  const std::string d = FreshDir("names");
  EXPECT_EQ(mcap::NextFileIndex(d + "/run.mcap"), 0);
  Touch(d + "/run.mcap");
  EXPECT_EQ(mcap::NextFileIndex(d + "/run.mcap"), 1);
  Touch(d + "/run-0003.mcap");
  Touch(d + "/other-0009.mcap");  // another set: not counted
  Touch(d + "/run-12.mcap");      // not a set name (fewer than four digits)
  EXPECT_EQ(mcap::NextFileIndex(d + "/run.mcap"), 4);

  // A shell glob orders run-0001 before run.mcap; the set puts the base first.
  Touch(d + "/run-0001.mcap");
  Touch(d + "/run-0010.mcap");
  const auto set = mcap::ExpandFileSet(
      {d + "/run-0010.mcap", d + "/run-0001.mcap", d + "/run.mcap", d + "/run-0003.mcap"});
  const std::vector<std::string> want = {d + "/run.mcap", d + "/run-0001.mcap",
                                         d + "/run-0003.mcap", d + "/run-0010.mcap"};
  EXPECT_EQ(set, want);
  // A directory stands for its .mcap files; one named twice is read once.
  const auto all = mcap::ExpandFileSet({d, d + "/run.mcap"});
  EXPECT_EQ(all.size(), 6u);
  EXPECT_EQ(std::count(all.begin(), all.end(), d + "/run.mcap"), 1);
  EXPECT_THROW(mcap::ExpandFileSet({d + "/missing.mcap"}), std::runtime_error);
  const std::string empty = FreshDir("empty");
  try {
    mcap::ExpandFileSet({empty});
    ADD_FAILURE() << "an empty directory is not a recording";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(empty), std::string::npos);
  }
}

// Writes PlatformState messages seq = first .. first + n - 1 on one channel, a millisecond of
// log time apart, rotating as the limits say.
struct SetWriter {
  SetWriter(const std::string& base, mcap::RotationLimits limits, std::uint64_t t0)
      : w(base, "", "test", limits, t0, /*chunk_size=*/2048) {
    w.WriteMetadata("stewart_run", {{"loop", "realtime"}, {"config_toml", ""}}, true);
    const auto schema = w.AddSchema("stewart.msg.PlatformState", "protobuf", "");
    channel = w.AddChannel(schema, "stewart_platform_state", "protobuf",
                           {{"dds_participant_guid", "p1"}, {"dds_batch_writer_guid", "w1"}});
  }
  void Write(std::uint64_t first, std::uint64_t n, std::uint64_t t0) {
    msg::PlatformState s;
    std::string bytes;
    for (std::uint64_t k = first; k < first + n; ++k) {
      s.set_seq(k);
      s.set_platform_time(static_cast<double>(k) * 1e-3);
      s.SerializeToString(&bytes);
      const std::uint64_t t = t0 + k * 1000000;
      w.WriteMessage(channel, static_cast<std::uint32_t>(k), t, t, bytes);
      if (k % 50 == 49) rotated += w.MaybeRotate(t);  // between drains, as the recorder does
    }
  }
  mcap::RotatingWriter w;
  std::uint16_t channel = 0;
  int rotated = 0;
};

TEST(RotatingWriterTest, FilesEndAtTheLimitsAndTheirUnionIsEveryMessageOnce) {
  for (const bool by_time : {false, true}) {
    const std::string d = FreshDir(by_time ? "by_time" : "by_size");
    mcap::RotationLimits limits;
    if (by_time) {
      limits.max_duration_ns = 400'000'000;  // 0.4 s of log time: 400 messages a file
    } else {
      limits.max_bytes = 8192;
    }
    const std::uint64_t t0 = 1'000'000'000'000;
    {
      SetWriter sw(d + "/run.mcap", limits, t0);
      sw.Write(0, 3000, t0);
      EXPECT_TRUE(sw.w.Close());
      EXPECT_EQ(sw.w.message_count(), 3000u);
      EXPECT_EQ(sw.w.messages_unwritten(), 0u);
      EXPECT_EQ(sw.w.files(), sw.rotated + 1);
      EXPECT_GE(sw.rotated, by_time ? 7 : 10);
    }
    const auto files = mcap::ExpandFileSet({d});
    ASSERT_GE(files.size(), by_time ? 8u : 11u);
    std::uint64_t next = 0;
    for (size_t i = 0; i < files.size(); ++i) {
      // Each file reads on its own: complete, its channel and the run metadata, its index.
      std::uint64_t first = UINT64_MAX, last = 0;
      const auto r =
          mcap::ReadMcapFile(files[i], [&](const mcap::Channel& ch, const mcap::Message& m) {
            EXPECT_EQ(ch.topic, "stewart_platform_state");
            EXPECT_EQ(m.sequence, next) << files[i];
            ++next;
            first = std::min(first, m.log_time);
            last = std::max(last, m.log_time);
          });
      ASSERT_TRUE(r.ok && r.complete) << files[i] << ": " << r.error;
      EXPECT_EQ(r.channels.size(), 1u);
      std::string index, has_run;
      for (const auto& [name, entries] : r.metadata) {
        if (name == "stewart_file") index = entries.at("index");
        if (name == "stewart_run") has_run = entries.at("loop");
      }
      EXPECT_EQ(index, std::to_string(i));
      EXPECT_EQ(has_run, "realtime");
      if (by_time && i + 1 < files.size()) {
        EXPECT_LE(last - first, 400'000'000u + 49'000'000u) << files[i];  // + one drain
      }
      if (!by_time && i + 1 < files.size()) {
        EXPECT_LE(fs::file_size(files[i]), 8192u + 2048u + 4096u) << files[i];
      }
    }
    EXPECT_EQ(next, 3000u);
  }
}

// A recorder restarted after a silence: it continues the numbering; the set read as one run
// has every message once and counts the silence's samples as lost, exactly.
TEST(RotatingWriterTest, ARestartContinuesTheSetAndTheGapIsCountedExactly) {
  const std::string d = FreshDir("restart");
  const std::uint64_t t0 = 2'000'000'000'000;
  mcap::RotationLimits limits;
  limits.max_bytes = 16384;
  int files_first = 0;
  {
    SetWriter first(d + "/run.mcap", limits, t0);
    first.Write(0, 1000, t0);
    first.w.Flush();
    files_first = first.w.files();
    // Killed: no Close(); the destructor of a real crash would not run either, but the files
    // so far are complete up to their last flush. (The writer closes here; the point is the
    // numbering and the accounting.)
  }
  {
    SetWriter second(d + "/run.mcap", limits, t0);
    EXPECT_EQ(second.w.path(), mcap::FileSetPath(d + "/run.mcap", files_first));
    second.Write(1684 + 1000, 1316, t0);  // 1 684 states published while none ran
    EXPECT_TRUE(second.w.Close());
  }
  // A file of the set made meanwhile (another recorder on the same base) is never written over.
  const int next = mcap::NextFileIndex(d + "/run.mcap");
  EXPECT_GT(next, files_first);
  {
    // Constructed when `next` is still free; the file appears before it rotates.
    SetWriter third(d + "/run.mcap", limits, t0);
    EXPECT_EQ(third.w.path(), mcap::FileSetPath(d + "/run.mcap", next));
    Touch(mcap::FileSetPath(d + "/run.mcap", next + 1));
    third.Write(0, 600, t0);  // rotates at least once
    EXPECT_TRUE(third.w.Close());
    EXPECT_EQ(ReadText(mcap::FileSetPath(d + "/run.mcap", next + 1)), "x");
    EXPECT_GT(mcap::NextFileIndex(d + "/run.mcap"), next + 2);
  }
  for (int i = next, end = mcap::NextFileIndex(d + "/run.mcap"); i < end; ++i) {
    std::filesystem::remove(mcap::FileSetPath(d + "/run.mcap", i));
  }
  const auto files = mcap::ExpandFileSet({d});
  const telemetry::Recording rec = telemetry::LoadRecording(files);
  ASSERT_TRUE(rec.file.ok) << rec.file.error;
  EXPECT_EQ(rec.files.size(), files.size());
  const auto& s = rec.streams.at({"stewart_platform_state", 0});
  EXPECT_EQ(s.seq.samples, 2316);
  EXPECT_EQ(s.seq.lost, 1684);
  EXPECT_EQ(s.seq.gaps, 1);
  EXPECT_EQ(s.seq.duplicates, 0);
  // One channel across the set: the writer's identity, not each file's channel id.
  EXPECT_EQ(rec.file.channels.size(), 1u);
  EXPECT_EQ(rec.platforms.at(0).states.size(), 2316u);
}

// What the services published, from their statistics files beside the recording: only files
// with a "telemetry_published" array count (others, and files that are not JSON, are skipped);
// counts of several files add up; a malformed array names its file.
TEST(PublishedCountsTest, StatisticsFilesBesideTheRecordingSayWhatIsInNoFile) {
  const std::string d = FreshDir("published");
  std::ofstream(d + "/plant.json")
      << R"({"steps": 3, "telemetry_published": [{"topic": "t", "platform_id": 0, "samples": 10}]})";
  std::ofstream(d + "/standby.json")
      << R"({"telemetry_published": [{"topic": "t", "platform_id": 0, "samples": 5},
                                    {"topic": "u", "platform_id": 2, "samples": 7}]})";
  std::ofstream(d + "/summary.json") << R"({"plant": {"telemetry_published": []}})";  // nested
  std::ofstream(d + "/notes.json") << "not JSON at all";
  std::ofstream(d + "/list.json") << "[1, 2]";
  Touch(d + "/run.mcap");
  telemetry::Recording rec;
  telemetry::ReadPublishedCounts({d + "/run.mcap"}, &rec);
  ASSERT_EQ(rec.published_sources.size(), 2u);
  EXPECT_EQ(rec.published.size(), 2u);
  EXPECT_EQ(rec.published.at({"t", 0}), 15u);
  EXPECT_EQ(rec.published.at({"u", 2}), 7u);

  telemetry::TopicStream stream;
  stream.seq.samples = 12;  // 2 of them duplicates, 3 lost in a gap
  stream.seq.duplicates = 2;
  stream.seq.lost = 3;
  EXPECT_EQ(telemetry::SamplesInNoFile(rec, {"t", 0}, stream), 5);
  EXPECT_EQ(telemetry::SamplesInNoFile(rec, {"v", 0}, stream), std::nullopt);

  // Several runs side by side (the compose deployment's /data): "<set>.<service>.json" is the
  // set's own; a bare "<service>.json" belongs to no one there.
  const std::string shared = FreshDir("published_shared");
  for (const char* run : {"run", "run2"}) {
    Touch(shared + "/" + run + ".mcap");
    std::ofstream(shared + "/" + run + ".plant.json")
        << R"({"telemetry_published": [{"topic": "t", "platform_id": 0, "samples": )"
        << (std::string(run) == "run" ? 100 : 200) << "}]}";
  }
  Touch(shared + "/run-0001.mcap");
  std::ofstream(shared + "/plant.json")
      << R"({"telemetry_published": [{"topic": "t", "platform_id": 0, "samples": 1000}]})";
  telemetry::Recording one;
  telemetry::ReadPublishedCounts({shared + "/run.mcap", shared + "/run-0001.mcap"}, &one);
  ASSERT_EQ(one.published_sources.size(), 1u);
  EXPECT_EQ(one.published_sources[0], shared + "/run.plant.json");
  EXPECT_EQ(one.published.at({"t", 0}), 100u);

  std::ofstream(d + "/broken.json")
      << R"({"telemetry_published": [{"topic": "t", "platform_id": -1, "samples": 1}]})";
  telemetry::Recording again;
  try {
    telemetry::ReadPublishedCounts({d + "/run.mcap"}, &again);
    ADD_FAILURE() << "a negative platform id was read";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("broken.json: telemetry_published"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace stewart
