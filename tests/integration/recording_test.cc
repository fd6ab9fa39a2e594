// Issue 17: a recording survives its recorder. Real processes over Cyclone DDS on 127.0.0.1
// (domains 148-152), bounded in time, cleaned up: a recorder killed and restarted within the
// catch-up window loses nothing and records nothing twice; restarted after it, the gap is
// counted exactly; rotated files are the same recording as an unrotated one; a full disk ends
// the recorder cleanly while the platform flies on.

#include <signal.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <string>

#include <gtest/gtest.h>

#include "common/mcap/file_set.h"
#include "common/mcap/mcap_reader.h"
#include "common/util/json_reader.h"
#include "stewart.pb.h"
#include "tests/integration/process.h"
#include "tests/integration/recording_helpers.h"

namespace stewart {
namespace {

using testing::Exe;
using testing::FreshDir;
using testing::Process;
using testing::ReadText;

constexpr const char* kLoopTopics[] = {"stewart_platform_state", "stewart_actuator_cmd",
                                       "stewart_reference", "stewart_controller_status"};

std::string WriteConfig(const std::string& d, const std::string& extra) {
  const std::string path = d + "/run.toml";
  std::ofstream(path) << "[service]\nloop = \"realtime\"\n[modes]\nstart_engaged = true\n"
                         "[scenario]\nmetrics_start = 1.0\n"
                      << extra;
  return path;
}

JsonValue SummaryJsonOf(const std::vector<std::string>& files, const std::string& out) {
  std::vector<std::string> argv = {Exe("stewart-telemetry"), "summary", "--json"};
  argv.insert(argv.end(), files.begin(), files.end());
  Process p(argv, out);
  EXPECT_EQ(p.Wait(std::chrono::seconds(120)), 0) << ReadText(out);
  // The log holds stderr too: a truncated file's notice comes before the JSON line.
  const std::string text = ReadText(out);
  const size_t json = text.empty() || text[0] == '{' ? 0 : text.find("\n{") + 1;
  return JsonValue::Parse(text.substr(json));
}

const JsonValue* Stream(const JsonValue& summary, const std::string& topic) {
  for (const auto& t : summary["topics"].array()) {
    if (t["topic"].string() == topic && t["platform_id"].number() == 0) return &t;
  }
  return nullptr;
}

// The highest and lowest seq of `topic` in one file.
std::pair<uint64_t, uint64_t> SeqRange(const std::string& path, const std::string& topic) {
  uint64_t lo = UINT64_MAX, hi = 0;
  mcap::ReadMcapFile(path, [&](const mcap::Channel& ch, const mcap::Message& m) {
    if (ch.topic != topic) return;
    lo = std::min<uint64_t>(lo, m.sequence);
    hi = std::max<uint64_t>(hi, m.sequence);
  });
  return {lo, hi};
}

// A real-time run of `seconds`; `act(run dir)` 2 s after the plant runs. Returns the launch's
// exit code.
int RunWith(const std::string& d, int domain, double seconds, const std::string& extra_config,
            const std::function<void(const std::string&)>& act) {
  const std::string config = WriteConfig(d, extra_config);
  Process launch({Exe("stewart-launch"), "--config", config, "--domain", std::to_string(domain),
                  "--out", d + "/run", "--duration", std::to_string(seconds)},
                 d + "/launch.log");
  WaitForLog(d + "/run/plant.log", "running");
  std::this_thread::sleep_for(std::chrono::seconds(2));
  act(d + "/run");
  return launch.Wait(std::chrono::seconds(120));
}

// The recorder of the run in `run`, started again into the same set.
std::unique_ptr<Process> RestartRecorder(const std::string& run, int domain,
                                         const std::string& config) {
  return std::make_unique<Process>(
      std::vector<std::string>{Exe("stewart-recorder"), "--config", config, "--domain",
                               std::to_string(domain), "--output", run + "/run.mcap", "--summary",
                               run + "/recorder2.json"},
      run + "/recorder2.log");
}

// A stewart-host-demo of the run in `run` (its own arguments after the common ones).
std::unique_ptr<Process> StartHost(const std::string& run, int domain, const std::string& config,
                                   const std::string& name, std::vector<std::string> args) {
  std::vector<std::string> argv = {Exe("stewart-host-demo"),
                                   "--config",
                                   config,
                                   "--domain",
                                   std::to_string(domain),
                                   "--rate",
                                   "100",
                                   "--duration",
                                   "60"};
  argv.insert(argv.end(), args.begin(), args.end());
  return std::make_unique<Process>(argv, run + "/" + name + ".log");
}

// Must show: SIGKILL of the recorder mid-run, restarted 1.5 s later: across the two files every
// state, command, reference and status of the run, and every pose demand and vehicle motion of
// two hosts publishing at 100 Hz, is present exactly once (0 lost, 0 duplicates), the second
// recorder skipped what the first had recorded, and the platform flew on without a fault.
TEST(RecordingTest, ARecorderKilledAndRestartedWithinTheCatchUpWindowLosesNothing) {
  const std::string d = FreshDir("recorder_restart");
  std::unique_ptr<Process> second, demands, motion;
  const int rc = RunWith(d, 148, 8.0, "", [&](const std::string& run) {
    demands = StartHost(run, 148, d + "/run.toml", "host-demands", {"--profile", "sine"});
    motion = StartHost(run, 148, d + "/run.toml", "host-motion", {"--manoeuvre", "turbulence"});
    std::this_thread::sleep_for(std::chrono::milliseconds(1000));
    ASSERT_EQ(kill(PidOf(run, "stewart-recorder"), SIGKILL), 0);
    std::this_thread::sleep_for(std::chrono::milliseconds(1500));
    second = RestartRecorder(run, 148, d + "/run.toml");
  });
  EXPECT_NE(rc, 0) << "a recorder that died fails the launch";  // but not the flight:
  const JsonValue plant = JsonValue::Parse(ReadText(d + "/run/plant.json"));
  EXPECT_EQ(plant["fault_bits"].number(), 0);
  ExpectParkedAndBraked(plant);
  ASSERT_NE(second, nullptr);
  kill(second->pid(), SIGTERM);
  ASSERT_EQ(second->Wait(std::chrono::seconds(30)), 0) << ReadText(d + "/run/recorder2.log");

  const auto files = mcap::ExpandFileSet({d + "/run"});
  ASSERT_EQ(files.size(), 2u);
  EXPECT_EQ(files[1], d + "/run/run-0001.mcap");
  const JsonValue sj = SummaryJsonOf(files, d + "/summary.json");
  // Each one the services published, in one file or the other (however many periods ran).
  const auto published = PublishedCounts(d + "/run", {"plant", "controller", "cueing"});
  for (const char* topic : kLoopTopics) {
    const JsonValue* s = Stream(sj, topic);
    ASSERT_NE(s, nullptr) << topic;
    EXPECT_EQ((*s)["lost"].number(), 0) << topic;
    EXPECT_EQ((*s)["duplicates"].number(), 0) << topic;
    ASSERT_EQ(published.count(topic), 1u) << topic;
    EXPECT_EQ((*s)["samples"].number(), static_cast<double>(published.at(topic))) << topic;
  }
  // Every state k of the run, 0 .. the plant's last, is in the set.
  const JsonValue* states = Stream(sj, "stewart_platform_state");
  EXPECT_EQ((*states)["samples"].number(), plant["steps"].number() + 1);
  // The first file stopped at the kill; the second starts before it (the writers' history),
  // with what the first already held skipped.
  const auto [lo0, hi0] = SeqRange(files[0], "stewart_platform_state");
  const auto [lo1, hi1] = SeqRange(files[1], "stewart_platform_state");
  EXPECT_EQ(lo0, 0u);
  EXPECT_EQ(lo1, hi0 + 1);
  const JsonValue rec2 = JsonValue::Parse(ReadText(d + "/run/recorder2.json"));
  EXPECT_GT(rec2["topics"]["stewart_platform_state"]["already_recorded"].number(), 0);
  // The hosts' inputs: the history their writers keep (HostWriterQos) filled the gap, and what
  // the second recorder's two readers both took is written once.
  for (const char* topic : {"stewart_pose_demand", "stewart_vehicle_motion"}) {
    const JsonValue* s = Stream(sj, topic);
    ASSERT_NE(s, nullptr) << topic;
    EXPECT_EQ((*s)["lost"].number(), 0) << topic;
    EXPECT_EQ((*s)["duplicates"].number(), 0) << topic;
    EXPECT_GT((*s)["samples"].number(), 0) << topic;
    EXPECT_GT(rec2["topics"][topic]["already_recorded"].number(), 0) << topic;
    EXPECT_GT(rec2["topics"][topic]["second_copies"].number(), 0) << topic;
    const auto [first0, last0] = SeqRange(files[0], topic);
    const auto [first1, last1] = SeqRange(files[1], topic);
    EXPECT_EQ(first0, 0u) << topic;
    EXPECT_EQ(first1, last0 + 1) << topic;  // the second file starts where the first ended
    EXPECT_GT(last1, last0) << topic;       // and on after the restart
  }
}

// Must show: restarted after the catch-up window (0.5 s here, 2.5 s of silence), the states in
// no file are reported by summary of the set with their exact count.
TEST(RecordingTest, ARecorderRestartedAfterTheCatchUpWindowReportsTheGapExactly) {
  const std::string d = FreshDir("recorder_gap");
  std::unique_ptr<Process> second;
  RunWith(d, 149, 8.0, "[recorder]\ncatch_up = 0.5\n", [&](const std::string& run) {
    ASSERT_EQ(kill(PidOf(run, "stewart-recorder"), SIGKILL), 0);
    std::this_thread::sleep_for(std::chrono::milliseconds(2500));
    second = RestartRecorder(run, 149, d + "/run.toml");
  });
  ASSERT_NE(second, nullptr);
  kill(second->pid(), SIGTERM);
  ASSERT_EQ(second->Wait(std::chrono::seconds(30)), 0);
  const auto files = mcap::ExpandFileSet({d + "/run"});
  ASSERT_EQ(files.size(), 2u);
  const JsonValue sj = SummaryJsonOf(files, d + "/summary.json");
  const auto [lo0, hi0] = SeqRange(files[0], "stewart_platform_state");
  const auto [lo1, hi1] = SeqRange(files[1], "stewart_platform_state");
  const JsonValue* states = Stream(sj, "stewart_platform_state");
  ASSERT_NE(states, nullptr);
  // Exactly the states between the two files, about 2.5 s - 0.5 s of catch-up at 1 kHz.
  EXPECT_EQ((*states)["lost"].number(), static_cast<double>(lo1 - hi0 - 1));
  EXPECT_GT((*states)["lost"].number(), 0);
  EXPECT_EQ((*states)["gaps"].number(), 1);
  EXPECT_EQ((*states)["duplicates"].number(), 0);
  EXPECT_EQ(sj["files"].array().size(), 2u);
  EXPECT_GT(sj["files"].array()[1]["gap_before_s"].number(), 0.5);
  // The window's worth was sent again: the second file's oldest states were published about
  // catch_up (0.5 s) before the restarted recorder took them.
  double replayed_age = 0.0;
  mcap::ReadMcapFile(files[1], [&](const mcap::Channel& ch, const mcap::Message& m) {
    if (ch.topic == "stewart_platform_state" && m.log_time > m.publish_time) {
      replayed_age =
          std::max(replayed_age, static_cast<double>(m.log_time - m.publish_time) * 1e-9);
    }
  });
  EXPECT_GT(replayed_age, 0.3);
  EXPECT_LT(replayed_age, 2.5);  // not the states of the silence: those are lost
}

// Must show: a recorder killed for good mid-run leaves the rest of the run in no file, and
// summary of the run directory counts it exactly, from the services' statistics files beside
// the recording, and the host's demands likewise from the host's. A second recorder, started
// before the run and never killed, hears all of it: the services and the host published what it
// holds, and the first set lacks exactly what it has more.
TEST(RecordingTest, ARecorderKilledForGoodLeavesTheTailOfTheRunCountedExactly) {
  const std::string d = FreshDir("recorder_tail");
  std::filesystem::create_directories(d + "/whole");
  std::ofstream(d + "/whole.toml") << "[service]\nloop = \"realtime\"\n";
  Process whole({Exe("stewart-recorder"), "--config", d + "/whole.toml", "--domain", "155",
                 "--output", d + "/whole/run.mcap"},
                d + "/whole.log");
  WaitForLog(d + "/whole.log", "recording domain");
  // The launcher reports the recorder's early end (exit 1); the platform flies on without it.
  // A host publishes 2.5 s of demands at 100 Hz, 1 s of them before the kill.
  std::unique_ptr<Process> host;
  EXPECT_EQ(
      RunWith(d, 155, 6.0, "",
              [&](const std::string& run) {
                host = std::make_unique<Process>(
                    std::vector<std::string>{Exe("stewart-host-demo"), "--config", d + "/run.toml",
                                             "--domain", "155", "--rate", "100", "--duration",
                                             "2.5", "--summary", run + "/host.json"},
                    run + "/host.log");
                std::this_thread::sleep_for(std::chrono::milliseconds(1000));
                ASSERT_EQ(kill(PidOf(run, "stewart-recorder"), SIGKILL), 0);
              }),
      1);
  ASSERT_NE(host, nullptr);
  ASSERT_EQ(host->Wait(std::chrono::seconds(30)), 0) << ReadText(d + "/run/host.log");
  const JsonValue plant = JsonValue::Parse(ReadText(d + "/run/plant.json"));
  EXPECT_EQ(plant["fault_bits"].number(), 0);
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  kill(whole.pid(), SIGTERM);
  ASSERT_EQ(whole.Wait(std::chrono::seconds(30)), 0);

  const JsonValue cut = SummaryJsonOf(mcap::ExpandFileSet({d + "/run"}), d + "/cut.json");
  const JsonValue all = SummaryJsonOf({d + "/whole/run.mcap"}, d + "/all.json");
  EXPECT_FALSE(cut["file"]["complete"].boolean());      // killed: no footer
  EXPECT_GE(cut["published_from"].array().size(), 4u);  // plant, controller, cueing, host
  const JsonValue host_stats = JsonValue::Parse(ReadText(d + "/run/host.json"));
  for (const char* topic :
       {kLoopTopics[0], kLoopTopics[1], kLoopTopics[2], kLoopTopics[3], "stewart_pose_demand"}) {
    const bool from_host = std::string(topic) == "stewart_pose_demand";
    const JsonValue* a = Stream(cut, topic);
    const JsonValue* b = Stream(all, topic);
    ASSERT_TRUE(a != nullptr && b != nullptr) << topic;
    ASSERT_TRUE((*a).has("published")) << topic;
    const double whole_distinct = (*b)["samples"].number() - (*b)["duplicates"].number();
    const double cut_distinct = (*a)["samples"].number() - (*a)["duplicates"].number();
    EXPECT_EQ((*b)["lost"].number(), 0) << topic;
    EXPECT_EQ((*a)["published"].number(), whole_distinct) << topic;
    EXPECT_EQ((*a)["in_no_file"].number(), whole_distinct - cut_distinct) << topic;
    EXPECT_EQ((*a)["in_no_file_at_the_ends"].number(), (*a)["in_no_file"].number()) << topic;
    // The run went on after the kill, and so did the host.
    EXPECT_GT((*a)["in_no_file"].number(), 0) << topic;
    if (from_host) {
      EXPECT_EQ(host_stats["pose_demands"].number(), whole_distinct);
    }
  }
  // The text says it too.
  Process text({Exe("stewart-telemetry"), "summary", d + "/run"}, d + "/cut.txt");
  ASSERT_EQ(text.Wait(std::chrono::seconds(60)), 0) << ReadText(d + "/cut.txt");
  EXPECT_NE(ReadText(d + "/cut.txt").find("in no file"), std::string::npos);
}

// Must show: a real-time run recorded by a rotating recorder (5 s files of a 61 s run) and, at the
// same time, by an unrotated one: 12+ files whose union is the unrotated recording (same counts per
// topic, same summary of the run).
TEST(RecordingTest, RotatedFilesAreTheSameRecordingAsAnUnrotatedOne) {
  const std::string d = FreshDir("recorder_rotation");
  std::unique_ptr<Process> whole;
  const std::string config = WriteConfig(d, "[recorder]\nmax_file_seconds = 5.0\n");
  {
    // The unrotated recorder first, so that it hears the whole run.
    std::filesystem::create_directories(d + "/whole");
    const std::string text = ReadText(config);
    std::ofstream(d + "/whole.toml") << text.substr(0, text.find("[recorder]"));
    whole = std::make_unique<Process>(
        std::vector<std::string>{Exe("stewart-recorder"), "--config", d + "/whole.toml", "--domain",
                                 "150", "--output", d + "/whole/run.mcap"},
        d + "/whole.log");
    WaitForLog(d + "/whole.log", "recording domain");
    Process launch({Exe("stewart-launch"), "--config", config, "--domain", "150", "--out",
                    d + "/run", "--duration", "61"},
                   d + "/launch.log");
    ASSERT_EQ(launch.Wait(std::chrono::seconds(120)), 0) << ReadText(d + "/launch.log");
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    kill(whole->pid(), SIGTERM);
    ASSERT_EQ(whole->Wait(std::chrono::seconds(30)), 0);
  }
  const auto files = mcap::ExpandFileSet({d + "/run"});
  EXPECT_GE(files.size(), 12u);
  const JsonValue rotated = SummaryJsonOf(files, d + "/rotated.json");
  const JsonValue unrotated = SummaryJsonOf({d + "/whole/run.mcap"}, d + "/unrotated.json");
  for (const char* topic : kLoopTopics) {
    const JsonValue* a = Stream(rotated, topic);
    const JsonValue* b = Stream(unrotated, topic);
    ASSERT_TRUE(a != nullptr && b != nullptr) << topic;
    EXPECT_EQ((*a)["samples"].number(), (*b)["samples"].number()) << topic;
    EXPECT_EQ((*a)["lost"].number(), 0) << topic;
    EXPECT_EQ((*b)["lost"].number(), 0) << topic;
  }
  // The run as summarised: the same tracking figures, to the last digit.
  ASSERT_GE(rotated["platforms"].array().size(), 1u);
  const auto& pa = rotated["platforms"].array()[0];
  const auto& pb = unrotated["platforms"].array()[0];
  EXPECT_EQ(pa["states"].number(), pb["states"].number());
  for (int i = 0; i < 6; ++i) {
    EXPECT_EQ(pa["summary"]["rms_error"].array()[i].number(),
              pb["summary"]["rms_error"].array()[i].number());
  }
  // Each file is complete and says where it is in the set.
  for (size_t i = 0; i < files.size(); ++i) {
    const auto r = mcap::ReadMcapFile(files[i]);
    EXPECT_TRUE(r.complete) << files[i];
    std::string index;
    for (const auto& [name, entries] : r.metadata) {
      if (name == "stewart_file") index = entries.at("index");
    }
    EXPECT_EQ(index, std::to_string(i)) << files[i];
  }
}

// Must show: the lockstep paper run recorded into 1 MiB files: 12+ complete files whose union
// summarises as stewart-sim does (every state, reference, command and status once, none lost).
TEST(RecordingTest, ARotatedRecordingOfTheLockstepPaperRunIsStewartSim) {
  const std::string d = FreshDir("recorder_rotation_lockstep");
  const std::string source = STEWART_SOURCE_DIR;
  Process sim({Exe("stewart-sim"), "--quiet", "--config", source + "/deploy/config/paper.toml",
               "--json", d + "/sim.json"},
              d + "/sim.log");
  ASSERT_EQ(sim.Wait(std::chrono::seconds(60)), 0) << ReadText(d + "/sim.log");
  std::ofstream(d + "/lockstep.toml") << ReadText(source + "/deploy/config/paper-lockstep.toml")
                                      << "\n[recorder]\nmax_file_bytes = 1048576\n";
  Process launch({Exe("stewart-launch"), "--config", d + "/lockstep.toml", "--domain", "152",
                  "--out", d + "/run"},
                 d + "/launch.log");
  ASSERT_EQ(launch.Wait(std::chrono::seconds(180)), 0) << ReadText(d + "/launch.log");
  ExpectLockstepRunIsTheSim(d);
  const auto files = mcap::ExpandFileSet({d + "/run"});
  EXPECT_GE(files.size(), 12u);
  const JsonValue sj = SummaryJsonOf(files, d + "/summary.json");
  EXPECT_TRUE(sj["file"]["complete"].boolean());
  ASSERT_EQ(sj["platforms"].array().size(), 1u);
  const JsonValue& p0 = sj["platforms"].array()[0];
  ExpectJsonNear(JsonValue::Parse(ReadText(d + "/sim.json")), p0["summary"], "summary");
  EXPECT_EQ(p0["summary"]["steps"].number(), 20000);
  EXPECT_EQ(p0["states_without_command"].number(), 0);
  for (const char* topic : kLoopTopics) {
    const JsonValue* t = Stream(sj, topic);
    ASSERT_NE(t, nullptr) << topic;
    EXPECT_EQ((*t)["lost"].number(), 0) << topic;
  }
}

// Must show: a full disk (a 3 MB file-size limit on the deployment) ends the recorder with a
// clear message and exit 4; the file written so far reads (stewart-telemetry summary); the
// platform flies on to the end without a fault.
TEST(RecordingTest, AFullDiskEndsTheRecorderCleanlyAndThePlatformFliesOn) {
  const std::string d = FreshDir("recorder_full_disk");
  const std::string config = WriteConfig(d, "");
  // ulimit -f counts 1024-byte blocks; every process of the deployment inherits it, and only
  // the recording grows past it.
  Process launch({"/bin/bash", "-c",
                  "ulimit -f 3000 && exec " + Exe("stewart-launch") + " --config " + config +
                      " --domain 151 --out " + d + "/run --duration 10"},
                 d + "/launch.log");
  const int rc = launch.Wait(std::chrono::seconds(120));
  EXPECT_NE(rc, 0);
  const std::string log = ReadText(d + "/run/recorder.log");
  EXPECT_NE(log.find("recording stopped: " + d + "/run/run.mcap: write failed: File too large"),
            std::string::npos)
      << log;
  EXPECT_NE(ReadText(d + "/launch.log").find("stewart-recorder: exit 4"), std::string::npos)
      << ReadText(d + "/launch.log");
  const JsonValue plant = JsonValue::Parse(ReadText(d + "/run/plant.json"));
  EXPECT_EQ(plant["fault_bits"].number(), 0);
  ExpectParkedAndBraked(plant);
  EXPECT_LE(std::filesystem::file_size(d + "/run/run.mcap"), 3000u * 1024u);
  const auto r = mcap::ReadMcapFile(d + "/run/run.mcap");
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_TRUE(r.complete) << "ended with a footer after the failed chunk gave its bytes back";
  EXPECT_GT(r.message_count, 0u);
  // The platform flew on past the recording's end.
  EXPECT_GT(plant["steps"].number(),
            static_cast<double>(SeqRange(d + "/run/run.mcap", "stewart_platform_state").second));
  const JsonValue sj = SummaryJsonOf({d + "/run/run.mcap"}, d + "/summary.json");
  const JsonValue* states = Stream(sj, "stewart_platform_state");
  ASSERT_NE(states, nullptr);
  EXPECT_EQ((*states)["lost"].number(), 0);  // a prefix of the run, nothing missing inside
  const JsonValue rec = JsonValue::Parse(ReadText(d + "/run/recorder.json"));
  EXPECT_GT(rec["unwritten"].number(), 0);
  EXPECT_NE(rec["error"].string().find("File too large"), std::string::npos);
}

}  // namespace
}  // namespace stewart
