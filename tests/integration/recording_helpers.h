#pragma once

// Helpers of the integration tests: waiting for a log line, a service's pid in a launched run,
// the plant's parked end, JSON comparison, the decoded messages of a recording, the paper
// scenario run in one process and through the lockstep deployment, and a real-time run's
// accounting (what was published is what was recorded; the recorded modes are the plant's log),
// which the tests assert instead of numbers of periods the scheduling may not give.

#include <sys/types.h>

#include <cctype>
#include <cmath>
#include <functional>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "common/mcap/mcap_reader.h"
#include "common/util/json_reader.h"
#include "tests/integration/process.h"

namespace stewart {

// Waits up to `seconds` for `text` to appear in the log at `path`.
inline void WaitForLog(const std::string& path, const std::string& text, int seconds = 30) {
  for (int i = 0; i < seconds * 20 && testing::ReadText(path).find(text) == std::string::npos;
       ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
}

inline pid_t PidOf(const std::string& run_dir, const std::string& service) {
  std::istringstream pids(testing::ReadText(run_dir + "/pids.txt"));
  std::string name;
  pid_t pid = -1;
  while (pids >> name >> pid) {
    if (name == service) return pid;
  }
  return -1;
}

// The plant's end of a real-time run: parked at the park pose, at rest, on the brakes.
inline void ExpectParkedAndBraked(const JsonValue& plant) {
  EXPECT_TRUE(plant["braked_at_exit"].boolean());
  EXPECT_FALSE(plant["stop_immediate"].boolean());
  EXPECT_EQ(plant["final_mode"].string(), "idle");
  const auto& pose = plant["final_pose"].array();
  EXPECT_NEAR(pose[2].number(), 0.55 - 0.15, 0.003);
  for (int i : {0, 1, 3, 4, 5}) EXPECT_NEAR(pose[static_cast<size_t>(i)].number(), 0.0, 0.003);
  for (const auto& v : plant["final_pose_dot"].array()) EXPECT_NEAR(v.number(), 0.0, 0.003);
}

// Every number of `a` within 1e-9 of the same path in `b`; strings and booleans equal.
inline void ExpectJsonNear(const JsonValue& a, const JsonValue& b, const std::string& path) {
  ASSERT_EQ(a.type(), b.type()) << path;
  switch (a.type()) {
    case JsonValue::Type::kNumber:
      EXPECT_NEAR(a.number(), b.number(), 1e-9) << path;
      break;
    case JsonValue::Type::kArray:
      ASSERT_EQ(a.array().size(), b.array().size()) << path;
      for (size_t i = 0; i < a.array().size(); ++i) {
        ExpectJsonNear(a.array()[i], b.array()[i], path + "[" + std::to_string(i) + "]");
      }
      break;
    case JsonValue::Type::kObject:
      for (const auto& [k, v] : a.object()) {
        ASSERT_TRUE(b.has(k)) << path << "." << k;
        ExpectJsonNear(v, b[k], path + "." + k);
      }
      break;
    case JsonValue::Type::kString:
      EXPECT_EQ(a.string(), b.string()) << path;
      break;
    case JsonValue::Type::kBool:
      EXPECT_EQ(a.boolean(), b.boolean()) << path;
      break;
    case JsonValue::Type::kNull:
      break;
  }
}

// Decoded messages of one topic from a recording.
template <typename Proto>
inline std::vector<std::pair<uint64_t, Proto>> Messages(const std::string& path,
                                                        const std::string& topic,
                                                        mcap::ReadResult* result = nullptr) {
  std::vector<std::pair<uint64_t, Proto>> out;
  const mcap::ReadResult r =
      mcap::ReadMcapFile(path, [&](const mcap::Channel& channel, const mcap::Message& m) {
        if (channel.topic != topic) return;
        Proto p;
        EXPECT_TRUE(p.ParseFromString(m.data));
        out.emplace_back(m.log_time, p);
      });
  if (result != nullptr) *result = r;
  return out;
}

// The paper scenario by stewart-sim (DIR/sim.json) and by the four-process lockstep deployment
// on `domain` (DIR/run/: statistics, run.mcap). Fails the calling test when either fails.
// `during`, when given, runs once the plant is running (e.g. a rogue participant);
// `launch_extra` are more stewart-launch arguments (e.g. --secure DIR).
inline void RunPaperSimAndLockstep(const std::string& dir, int domain,
                                   const std::function<void()>& during = {},
                                   const std::vector<std::string>& launch_extra = {}) {
  using testing::Exe;
  const std::string source = STEWART_SOURCE_DIR;
  testing::Process sim({Exe("stewart-sim"), "--quiet", "--config",
                        source + "/deploy/config/paper.toml", "--json", dir + "/sim.json"},
                       dir + "/sim.log");
  ASSERT_EQ(sim.Wait(std::chrono::seconds(60)), 0) << testing::ReadText(dir + "/sim.log");
  std::vector<std::string> argv = {Exe("stewart-launch"),
                                   "--config",
                                   source + "/deploy/config/paper-lockstep.toml",
                                   "--domain",
                                   std::to_string(domain),
                                   "--out",
                                   dir + "/run"};
  argv.insert(argv.end(), launch_extra.begin(), launch_extra.end());
  testing::Process launch(argv, dir + "/launch.log");
  if (during) {
    for (int i = 0;
         i < 600 && testing::ReadText(dir + "/run/plant.log").find("running") == std::string::npos;
         ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    during();
  }
  ASSERT_EQ(launch.Wait(std::chrono::seconds(180)), 0) << testing::ReadText(dir + "/launch.log");
}

// The lockstep run in DIR/run (RunPaperSimAndLockstep) is the stewart-sim run in DIR/sim.json
// on every summary field, with every state, reference, command and status recorded and none
// lost. (A state re-published when its answer is late, and the repeated answers, are
// duplicates, not new samples.) The cueing runs a step ahead: state k is answered with step
// k + 1's reference, and state 0 with step 0's too, so there is one reference more than there
// are states.
inline void ExpectLockstepRunIsTheSim(const std::string& dir) {
  const JsonValue expected = JsonValue::Parse(testing::ReadText(dir + "/sim.json"));
  const JsonValue actual = JsonValue::Parse(testing::ReadText(dir + "/run/controller.json"));
  EXPECT_EQ(actual["steps"].number(), 20000);
  ExpectJsonNear(expected, actual, "summary");
  const JsonValue rec = JsonValue::Parse(testing::ReadText(dir + "/run/recorder.json"));
  for (const char* t : {"stewart_platform_state", "stewart_reference", "stewart_actuator_cmd",
                        "stewart_controller_status"}) {
    const JsonValue& topic = rec["topics"][t];
    const double expected_samples = std::string(t) == "stewart_reference" ? 20001 : 20000;
    EXPECT_EQ(topic["samples"].number() - topic["duplicates"].number(), expected_samples) << t;
    EXPECT_EQ(topic["lost"].number(), 0) << t;
    EXPECT_EQ(topic["restarts"].number(), 0) << t;
  }
}

// Messages per topic in a recording, in one pass.
inline std::map<std::string, long long> MessageCounts(const std::string& path,
                                                      mcap::ReadResult* result = nullptr) {
  std::map<std::string, long long> counts;
  const mcap::ReadResult r = mcap::ReadMcapFile(
      path, [&](const mcap::Channel& channel, const mcap::Message&) { ++counts[channel.topic]; });
  if (result != nullptr) *result = r;
  return counts;
}

// What the `services` of the run in `run_dir` say they published, by topic (their statistics'
// telemetry_published, summed over platforms); a service without statistics (one killed) is
// skipped.
inline std::map<std::string, long long> PublishedCounts(const std::string& run_dir,
                                                        const std::vector<std::string>& services) {
  std::map<std::string, long long> published;
  for (const std::string& service : services) {
    const std::string text = testing::ReadText(run_dir + "/" + service + ".json");
    if (text.empty()) continue;
    const JsonValue stats = JsonValue::Parse(text);
    for (const JsonValue& t : stats["telemetry_published"].array()) {
      published[t["topic"].string()] += static_cast<long long>(t["samples"].number());
    }
  }
  return published;
}

// A real-time run's recording (DIR/run.mcap) against the run's own accounting, which holds
// however many periods the scheduling let the loop run: every sample the `services` say they
// published (PublishedCounts) the recorder took (recorder.json), lost none of, and wrote to the
// file, once. Returns what was published, by topic.
inline std::map<std::string, long long> ExpectRecordingHoldsWhatWasPublished(
    const std::string& run_dir,
    const std::vector<std::string>& services = {"plant", "controller", "cueing"}) {
  const std::map<std::string, long long> published = PublishedCounts(run_dir, services);
  EXPECT_FALSE(published.empty()) << run_dir << ": no service's statistics";
  const JsonValue rec = JsonValue::Parse(testing::ReadText(run_dir + "/recorder.json"));
  mcap::ReadResult r;
  std::map<std::string, long long> in_file = MessageCounts(run_dir + "/run.mcap", &r);
  EXPECT_TRUE(r.ok && r.complete) << r.error;
  for (const auto& [topic, samples] : published) {
    EXPECT_GT(samples, 0) << topic;
    const JsonValue& taken = rec["topics"][topic];
    EXPECT_EQ(taken["samples"].number(), samples) << topic;
    EXPECT_EQ(taken["lost"].number(), 0) << topic;
    EXPECT_EQ(taken["duplicates"].number(), 0) << topic;
    EXPECT_EQ(in_file[topic], samples) << topic;
  }
  return published;
}

// Of the `engaged` states a test compared with their recorded references, `checked` had one:
// nearly all of them (those without one are the few periods a stall left unanswered), a
// fraction of the run's own count however many periods it ran.
inline void ExpectMostEngagedStatesChecked(size_t checked, size_t engaged) {
  EXPECT_GT(engaged, 0u);
  EXPECT_GE(static_cast<double>(checked), 0.9 * static_cast<double>(engaged))
      << checked << " of " << engaged << " engaged states have a reference";
}

// The platform mode a recorded state carries, as the plant's statistics name it
// (msg::MODE_ENGAGED: "engaged").
template <typename State>
inline std::string ModeName(const State& s) {
  const auto* value =
      State::descriptor()->FindFieldByName("mode")->enum_type()->FindValueByNumber(s.mode());
  if (value == nullptr) return "mode " + std::to_string(s.mode());  // none the IDL names
  std::string name = value->name();
  if (name.rfind("MODE_", 0) == 0) name = name.substr(5);
  for (char& c : name) {
    c = c == '_' ? '-' : static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  }
  return name == "estop" ? "e-stop" : name;  // POWER_UP: "power-up", ESTOP: "e-stop"
}

// The modes of `states` (as recorded: one plant's, in seq order) in order, each once per stretch,
// e.g. {"engaged", "parking", "idle"}; and every change in them is one the plant logged (plant.json
// mode_changes, in order), at the state after the step that made it (a change in the step from
// state k, at t = k dt, is first carried by state k + 1). Holds whatever the scheduling: the
// modes change in platform time.
template <typename State>
inline std::vector<std::string> ExpectModesFollowThePlantsLog(
    const std::vector<std::pair<uint64_t, State>>& states, const JsonValue& plant, double dt) {
  std::vector<std::string> modes;
  const auto& log = plant["mode_changes"].array();
  size_t next = 0;
  for (const auto& [t, s] : states) {
    const std::string mode = ModeName(s);
    if (!modes.empty() && modes.back() == mode) continue;
    if (!modes.empty()) {
      EXPECT_LT(next, log.size()) << "state " << s.seq() << ": " << mode << " not in the log";
      if (next < log.size()) {
        EXPECT_EQ(log[next]["mode"].string(), mode) << "state " << s.seq();
        EXPECT_EQ(std::llround(log[next]["t"].number() / dt) + 1, static_cast<long long>(s.seq()))
            << mode;
        ++next;
      }
    }
    modes.push_back(mode);
  }
  EXPECT_EQ(next, log.size()) << "mode changes logged that no recorded state carries";
  return modes;
}

}  // namespace stewart
