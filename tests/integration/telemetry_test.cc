// Process-level tests of stewart-telemetry on real recordings of the loopback deployment:
// each test on its own domain id, bounded in time, cleaned up.

#include <chrono>
#include <fstream>
#include <optional>
#include <random>
#include <sstream>
#include <thread>

#include <gtest/gtest.h>

#include "common/mcap/mcap_reader.h"
#include "common/util/json_reader.h"
#include "tests/integration/process.h"
#include "tests/integration/recording_helpers.h"
#include "tests/mcap_layout.h"

namespace stewart {
namespace {

using testing::Exe;
using testing::FreshDir;
using testing::Process;
using testing::ReadText;

const std::string kSource = STEWART_SOURCE_DIR;

// Runs stewart-telemetry with `args`; returns its exit code, its output in *out.
int Telemetry(const std::vector<std::string>& args, const std::string& log, std::string* out) {
  std::vector<std::string> argv{Exe("stewart-telemetry")};
  argv.insert(argv.end(), args.begin(), args.end());
  Process p(argv, log);
  const int rc = p.Wait(std::chrono::seconds(120));
  *out = ReadText(log);
  return rc;
}

// Must show: a recording of a lockstep run reproduces, through `summary --json`, the tracking
// error of stewart-sim on the same config. The same recording is then cut short, exported
// and plotted.
TEST(TelemetryTest, RecordingOfALockstepRunGivesStewartSimsSummary) {
  const std::string d = FreshDir("telemetry_summary");
  RunPaperSimAndLockstep(d, 104);
  if (HasFatalFailure()) return;
  const std::string rec = d + "/run/run.mcap";

  // Only stdout is JSON; the log file takes stderr too, so write the JSON to a file.
  std::string out;
  ASSERT_EQ(Telemetry({"summary", "--json", rec}, d + "/summary.json", &out), 0) << out;
  const JsonValue summary = JsonValue::Parse(out);
  EXPECT_TRUE(summary["file"]["complete"].boolean());
  ASSERT_EQ(summary["platforms"].array().size(), 1u);
  const JsonValue& p0 = summary["platforms"].array()[0];
  ExpectJsonNear(JsonValue::Parse(ReadText(d + "/sim.json")), p0["summary"], "summary");
  EXPECT_EQ(p0["summary"]["steps"].number(), 20000);
  EXPECT_EQ(p0["states_without_command"].number(), 0);
  for (const auto& t : summary["topics"].array()) {
    EXPECT_EQ(t["lost"].number(), 0) << t["topic"].string();
  }

  // Cut at 50 random offsets: the reader never fails on it, says it is truncated, and reports
  // every message whose record ends before the cut.
  const std::string bytes = ReadText(rec);
  const std::vector<size_t> ends = mcap::testing_layout::MessageRecordEnds(bytes);
  ASSERT_EQ(ends.size(), static_cast<size_t>(summary["file"]["messages"].number()));
  std::mt19937_64 rng(20261214);
  std::uniform_int_distribution<size_t> cut(8, bytes.size() - 1);
  for (int trial = 0; trial < 50; ++trial) {
    const size_t at = cut(rng);
    uint64_t n = 0;
    const mcap::ReadResult r = mcap::ReadMcap(
        bytes.substr(0, at), [&](const mcap::Channel&, const mcap::Message&) { ++n; });
    EXPECT_TRUE(r.ok) << r.error << " (cut at " << at << ")";
    EXPECT_TRUE(r.truncated) << at;
    EXPECT_EQ(n,
              static_cast<uint64_t>(std::upper_bound(ends.begin(), ends.end(), at) - ends.begin()))
        << "cut at " << at;
    if (trial < 3) {  // and the tool says so, and still summarises what is there
      const std::string cut_file = d + "/cut.mcap";
      std::ofstream(cut_file, std::ios::binary) << bytes.substr(0, at);
      std::string text;
      EXPECT_EQ(Telemetry({"summary", cut_file}, d + "/cut.log", &text), 0) << text;
      EXPECT_NE(text.find("truncated"), std::string::npos) << text;
    }
  }
  // Not MCAP: a clear error and exit 1.
  std::ofstream(d + "/not.mcap") << "this is not an MCAP file";
  EXPECT_EQ(Telemetry({"summary", d + "/not.mcap"}, d + "/not.log", &out), 1);
  EXPECT_NE(out.find("not an MCAP file"), std::string::npos) << out;

  // Export: one CSV per topic, and the joined table on the platform's clock.
  ASSERT_EQ(Telemetry({"export", rec, "--out", d + "/csv"}, d + "/export.log", &out), 0) << out;
  std::ifstream states(d + "/csv/stewart_platform_state_p0.csv");
  std::string header, line;
  std::getline(states, header);
  EXPECT_EQ(header.rfind("log_time_s,platform_id,seq,stamp_ns,platform_time,pose_x,", 0), 0u);
  int rows = 0;
  while (std::getline(states, line)) ++rows;
  double state_samples = 0;  // every sample, a lockstep re-publish included
  for (const auto& t : summary["topics"].array()) {
    if (t["topic"].string() == "stewart_platform_state") state_samples = t["samples"].number();
  }
  EXPECT_GE(state_samples, 20000);
  EXPECT_EQ(rows, state_samples);
  ASSERT_EQ(
      Telemetry({"export", rec, "--joined", "--start", "5", "--end", "6", "--out", d + "/joined"},
                d + "/joined.log", &out),
      0)
      << out;
  std::ifstream joined(d + "/joined/platform_0.csv");
  std::getline(joined, header);
  rows = 0;
  while (std::getline(joined, line)) ++rows;
  EXPECT_EQ(rows, 1001);  // t = 5.000 .. 6.000 s

  // Plot: the paper's figure set as PNGs, with titles and labelled axes in the script.
  ASSERT_EQ(
      Telemetry({"plot", rec, "--out", d + "/plots", "--title", "paper"}, d + "/plot.log", &out), 0)
      << out;
  for (const char* f : {"position", "tracking_error", "leg_lengths", "leg_forces", "sliding"}) {
    const std::string png = ReadText(d + "/plots/platform_0_" + f + ".png");
    ASSERT_GT(png.size(), 10000u) << f;
    EXPECT_EQ(png.substr(1, 3), "PNG") << f;
  }
  const std::string gp = ReadText(d + "/plots/platform_0.gp");
  for (const char* label : {"x (m)", "position error (mm)", "angle error (mrad)", "leg length (m)",
                            "leg force (N)", "platform time (s)"}) {
    EXPECT_NE(gp.find(label), std::string::npos) << label;
  }
}

// Must show: `replay` of a recorded flight into a fresh deployment reproduces its tracking
// summary (lockstep) exactly. Flight A: a lockstep run with a live host publishing pose
// demands on its own clock. B: a fresh lockstep deployment with a lockstep host, fed by
// `replay --lockstep` from A's recording. C: the same with the replay started first, its
// first second of demands written before the cueing exists (it must still get them all: a
// replay's writer can match the cueing, and send, before the cueing's reader has matched it).
TEST(TelemetryTest, ReplayOfARecordedFlightReproducesItExactly) {
  const std::string d = FreshDir("telemetry_replay");
  const std::string base =
      "[scenario]\nduration = 10.0\nmetrics_start = 1.0\n[service]\nloop = \"lockstep\"\n"
      "[modes]\nstart_engaged = true\n[cueing]\nsource = \"demand\"\n";
  std::ofstream(d + "/a.toml") << base;
  std::ofstream(d + "/b.toml") << base << "host_lockstep = true\n";

  Process host({Exe("stewart-host-demo"), "--config", d + "/a.toml", "--domain", "105", "--profile",
                "sine", "--rate", "100", "--jitter", "0.002", "--duration", "6"},
               d + "/host.log");
  Process a(
      {Exe("stewart-launch"), "--config", d + "/a.toml", "--domain", "105", "--out", d + "/a"},
      d + "/a.log");
  ASSERT_EQ(a.Wait(std::chrono::seconds(120)), 0) << ReadText(d + "/a.log");
  host.Wait(std::chrono::seconds(30));
  std::string sa, out;
  ASSERT_EQ(Telemetry({"summary", "--json", d + "/a/run.mcap"}, d + "/sa.json", &sa), 0);
  const JsonValue ja = JsonValue::Parse(sa);
  const JsonValue& pa = ja["platforms"].array()[0];
  // A's flight did use the host's demands (the platform moved).
  EXPECT_GT(pa["leg_length_max"].number() - pa["leg_length_min"].number(), 0.02);
  EXPECT_EQ(pa["summary"]["steps"].number(), 10000);

  // Replays A into a fresh deployment on `domain`, and checks it is A, state by state.
  auto replay_into = [&](const std::string& name, const std::string& domain, bool replay_first) {
    SCOPED_TRACE(name);
    const std::vector<std::string> launch{
        Exe("stewart-launch"), "--config", d + "/b.toml", "--domain", domain, "--out",
        d + "/" + name};
    std::vector<std::string> replay{
        Exe("stewart-telemetry"), "replay", d + "/a/run.mcap", "--lockstep", "--domain", domain};
    if (replay_first) replay.insert(replay.end(), {"--wait-readers", "0"});
    std::optional<Process> run, player;
    if (replay_first) {
      player.emplace(replay, d + "/" + name + "-replay.log");
      // Its first second is written, to no reader, once the replay logs its schedule.
      for (int i = 0; i < 500 && ReadText(d + "/" + name + "-replay.log").find("inputs over") ==
                                     std::string::npos;
           ++i) {
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(300));
      run.emplace(launch, d + "/" + name + ".log");
    } else {
      run.emplace(launch, d + "/" + name + ".log");
      player.emplace(replay, d + "/" + name + "-replay.log");
    }
    EXPECT_EQ(player->Wait(std::chrono::seconds(120)), 0)
        << ReadText(d + "/" + name + "-replay.log");
    ASSERT_EQ(run->Wait(std::chrono::seconds(120)), 0) << ReadText(d + "/" + name + ".log");

    std::string sb;
    ASSERT_EQ(Telemetry({"summary", "--json", d + "/" + name + "/run.mcap"},
                        d + "/s" + name + ".json", &sb),
              0);
    const JsonValue jb = JsonValue::Parse(sb);
    const JsonValue& pb = jb["platforms"].array()[0];
    for (const char* k : {"rms_error", "max_error", "max_abs_sliding"}) {
      for (size_t i = 0; i < 6; ++i) {
        EXPECT_EQ(pa["summary"][k].array()[i].number(), pb["summary"][k].array()[i].number())
            << k << "[" << i << "]";
      }
    }
    for (const char* k : {"peak_leg_force", "force_total_variation", "leg_length_min",
                          "leg_length_max", "steps", "window_samples"}) {
      EXPECT_EQ(pa["summary"][k].number(), pb["summary"][k].number()) << k;
    }
    EXPECT_EQ(Telemetry({"compare", d + "/a/run.mcap", d + "/" + name + "/run.mcap",
                         "--expect-identical"},
                        d + "/compare-" + name + ".log", &out),
              0)
        << out;
    EXPECT_NE(out.find("the runs are identical"), std::string::npos) << out;
    // Every demand the replay sent was applied: none lost on the way.
    const std::string cueing = ReadText(d + "/" + name + "/cueing.log");
    const std::string sent = ReadText(d + "/" + name + "-replay.log");
    const auto inputs = sent.find("replay: ");
    ASSERT_NE(inputs, std::string::npos) << sent;
    const long long n_sent = std::stoll(sent.substr(inputs + 8));
    const auto taken = cueing.find(" demands taken");
    ASSERT_NE(taken, std::string::npos) << cueing;
    const auto from = cueing.rfind(' ', taken - 1) + 1;
    EXPECT_EQ(std::stoll(cueing.substr(from, taken - from)), n_sent) << cueing;
  };
  replay_into("b", "107", false);
  replay_into("c", "157", true);
}

}  // namespace
}  // namespace stewart
