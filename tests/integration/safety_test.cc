// Process-level tests of the plant's safety supervisor (docs/safety.md): a rogue participant,
// a killed controller, a stopped plant, two platforms on one domain. Real processes over Cyclone
// DDS on 127.0.0.1, each test on its own domain id, bounded in time, cleaned up.

#include <signal.h>

#include <cmath>
#include <map>
#include <set>

#include <gtest/gtest.h>

#include "common/dds/topics.h"
#include "common/mcap/mcap_reader.h"
#include "common/security/identity.h"
#include "common/util/json_reader.h"
#include "stewart.pb.h"
#include "tests/integration/operator.h"
#include "tests/integration/process.h"
#include "tests/integration/recording_helpers.h"
#include "tests/integration/rogue.h"

namespace stewart {
namespace {

using testing::Exe;
using testing::FreshDir;
using testing::Operator;
using testing::Process;
using testing::ReadText;
using testing::Rogue;

double Refused(const JsonValue& plant, const char* what, const char* reason) {
  return plant[what][reason].number();
}

// Must show: a rogue that copies the QoS from discovery and publishes commands (right answers
// with violent forces, far-future seqs), spoofed states and references and mode requests moves
// nothing: the platform tracks its reference within the bound, no fault, every refusal counted
// (in the statistics and the recording); the end of the run parks on the brakes.
TEST(SafetyTest, ARogueParticipantCannotMoveThePlatform) {
  const std::string d = FreshDir("rogue");
  const std::string config = d + "/rogue.toml";
  std::ofstream(config) << "[service]\nloop = \"realtime\"\ncommand_deadline = 0.05\n"
                           "[modes]\nstart_engaged = true\n[scenario]\nmetrics_start = 1.0\n";
  Rogue rogue(120, 0, /*mode_requests=*/true);
  Process launch({Exe("stewart-launch"), "--config", config, "--domain", "120", "--out", d + "/run",
                  "--duration", "8"},
                 d + "/launch.log");
  WaitForLog(d + "/run/plant.log", "running");
  ASSERT_TRUE(rogue.CopyQosFromDiscovery());
  ASSERT_TRUE(rogue.Start());
  std::this_thread::sleep_for(std::chrono::seconds(4));
  rogue.Stop();
  ASSERT_EQ(launch.Wait(std::chrono::seconds(60)), 0) << ReadText(d + "/launch.log");
  ASSERT_GT(rogue.commands(), 0);

  // Each kind of the rogue's samples reached the plant or the cueing and was refused there:
  // never more refusals than it wrote (a refusal per sample taken; a keep-last reader may
  // overwrite some before they are taken, so no more is certain of a real-time run).
  const JsonValue plant = JsonValue::Parse(ReadText(d + "/run/plant.json"));
  EXPECT_EQ(plant["fault_bits"].number(), 0);
  const double foreign_commands = Refused(plant, "refused_commands", "foreign writer");
  const double future_commands = Refused(plant, "refused_commands", "future state");
  EXPECT_GT(foreign_commands, 0);
  EXPECT_GT(future_commands, 0);
  EXPECT_LE(foreign_commands + future_commands, static_cast<double>(rogue.commands()));
  EXPECT_GT(Refused(plant, "refused_references", "foreign writer"), 0);
  EXPECT_LE(Refused(plant, "refused_references", "foreign writer"),
            static_cast<double>(rogue.references()));
  EXPECT_GT(plant["reset_refused"].number(), 0);
  EXPECT_LE(plant["reset_refused"].number(), static_cast<double>(rogue.requests()));
  EXPECT_GE(plant["foreign_writers"].array().size(), 1u);
  ExpectParkedAndBraked(plant);
  const JsonValue cueing = JsonValue::Parse(ReadText(d + "/run/cueing.json"));
  EXPECT_GT(cueing["foreign_states"].number(), 0);
  EXPECT_LE(cueing["foreign_states"].number(), static_cast<double>(rogue.states()));

  // The platform followed the real reference while the rogue published.
  const std::string mcap = d + "/run/run.mcap";
  const auto refs = Messages<msg::Reference>(mcap, "stewart_reference");
  const auto states = Messages<msg::PlatformState>(mcap, "stewart_platform_state");
  std::map<uint64_t, const msg::Reference*> ref_of;
  for (const auto& [t, r] : refs) ref_of[r.state_seq()] = &r;
  size_t engaged = 0, checked = 0;
  double worst = 0.0;
  for (const auto& [t, s] : states) {
    if (s.mode() != msg::MODE_ENGAGED || s.platform_time() < 2.0) continue;
    ++engaged;
    ASSERT_TRUE(s.force_source() == msg::FORCE_CONTROLLER ||
                s.force_source() == msg::FORCE_RIDE_THROUGH)
        << s.seq();
    for (double f : s.leg_force()) ASSERT_LE(std::abs(f), 3500.0) << s.seq();
    const auto it = ref_of.find(s.seq());
    if (it == ref_of.end()) continue;
    for (int i = 0; i < 6; ++i) worst = std::max(worst, std::abs(s.pose(i) - it->second->pose(i)));
    ++checked;
  }
  ExpectMostEngagedStatesChecked(checked, engaged);
  EXPECT_LT(worst, 0.002) << "m or rad from the reference";
  // The recording shows the refusals, with the rogue's GUID.
  const auto events = Messages<msg::SafetyEvent>(mcap, "stewart_safety_event");
  size_t foreign = 0;
  for (const auto& [t, e] : events) {
    if (e.kind() == msg::EVENT_COMMAND_REFUSED && e.reason() == 0) {
      ++foreign;
      ASSERT_EQ(e.writer_guid_size(), 2);
      EXPECT_NE(e.writer_guid(0) | e.writer_guid(1), 0u);
    }
  }
  EXPECT_GT(foreign, 0u);
  EXPECT_LE(static_cast<double>(foreign), foreign_commands);  // throttled, never more
  Process summary({Exe("stewart-telemetry"), "summary", mcap}, d + "/summary.txt");
  ASSERT_EQ(summary.Wait(std::chrono::seconds(60)), 0) << ReadText(d + "/summary.txt");
  EXPECT_NE(ReadText(d + "/summary.txt").find("refused commands"), std::string::npos)
      << ReadText(d + "/summary.txt");
  // Every writer seen per topic: the rogue's command writer among the ActuatorCommand writers
  // with its refusals, the real controller's with the commands recorded from it; the rogue's
  // mode requests recorded from its own writer.
  Process summary_json({Exe("stewart-telemetry"), "summary", "--json", mcap}, d + "/summary.json");
  ASSERT_EQ(summary_json.Wait(std::chrono::seconds(60)), 0);
  const JsonValue sj = JsonValue::Parse(ReadText(d + "/summary.json"));
  const std::string rogue_guid = rogue.CommandWriterGuid();
  ASSERT_EQ(rogue_guid.size(), 32u);
  bool rogue_listed = false;
  long long controller_messages = 0, mode_request_writers = 0;
  for (const auto& w : sj["writers"].array()) {
    if (w["topic"].string() == "stewart_actuator_cmd") {
      if (w["writer_guid"].string() == rogue_guid) {
        rogue_listed = true;
        EXPECT_GE(w["refused"].array().size(), 2u);  // foreign writer, future state
        EXPECT_EQ(w["messages"].number(), 0);        // none of its commands reached the telemetry
      } else {
        controller_messages =
            std::max(controller_messages, static_cast<long long>(w["messages"].number()));
      }
    }
    if (w["topic"].string() == "stewart_mode_request" && w["messages"].number() > 0)
      ++mode_request_writers;
  }
  EXPECT_TRUE(rogue_listed) << ReadText(d + "/summary.json");
  EXPECT_EQ(controller_messages,
            PublishedCounts(d + "/run", {"controller"})["stewart_actuator_cmd"]);
  EXPECT_GE(mode_request_writers, 1);
}

// Must show: the same rogue during the lockstep paper run leaves it identical to stewart-sim.
TEST(SafetyTest, ARogueDuringTheLockstepPaperRunLeavesItIdenticalToStewartSim) {
  const std::string d = FreshDir("rogue_lockstep");
  Rogue rogue(121, 0, /*mode_requests=*/false);
  RunPaperSimAndLockstep(d, 121, [&] {
    ASSERT_TRUE(rogue.CopyQosFromDiscovery());
    ASSERT_TRUE(rogue.Start());
  });
  if (HasFatalFailure()) return;
  rogue.Stop();
  const JsonValue expected = JsonValue::Parse(ReadText(d + "/sim.json"));
  const JsonValue actual = JsonValue::Parse(ReadText(d + "/run/controller.json"));
  EXPECT_EQ(actual["steps"].number(), 20000);
  ExpectJsonNear(expected, actual, "summary");
  const JsonValue plant = JsonValue::Parse(ReadText(d + "/run/plant.json"));
  EXPECT_GT(Refused(plant, "refused_commands", "foreign writer"), 0);
  EXPECT_EQ(plant["fault_bits"].number(), 0);
}

// Must show: kill -9 of the controller, then RESET + ENGAGE: refused until a new controller
// answers; the dead controller's last command is never applied.
TEST(SafetyTest, AfterAControllerKillEngageIsRefusedUntilANewControllerAnswers) {
  const std::string d = FreshDir("reengage");
  const std::string config = d + "/reengage.toml";
  std::ofstream(config) << "[service]\nloop = \"realtime\"\ndomain = 122\n"
                           "[modes]\nengage_duration = 0.5\nfallback_duration = 1.0\n"
                           "park_duration = 1.0\n";
  Process launch({Exe("stewart-launch"), "--config", config, "--out", d + "/run", "--duration",
                  "40", "--keep-going"},
                 d + "/launch.log");
  WaitForLog(d + "/run/plant.log", "running");
  Operator op(122);
  ASSERT_TRUE(op.RequestUntil(-1, stewart_msg_MODE_IDLE, 10));
  ASSERT_TRUE(op.RequestUntil(stewart_msg_REQUEST_ENGAGE, stewart_msg_MODE_ENGAGED, 10));
  const pid_t controller = PidOf(d + "/run", "stewart-controller");
  ASSERT_GT(controller, 0);
  ASSERT_EQ(kill(controller, SIGKILL), 0);
  ASSERT_TRUE(op.RequestUntil(-1, stewart_msg_MODE_FAULT, 5));
  ASSERT_TRUE(op.RequestUntil(stewart_msg_REQUEST_RESET, stewart_msg_MODE_IDLE, 10));
  // No controller: every ENGAGE is refused, the brakes stay on.
  EXPECT_FALSE(op.RequestUntil(stewart_msg_REQUEST_ENGAGE, stewart_msg_MODE_ENGAGING, 2));
  EXPECT_EQ(op.Mode(), stewart_msg_MODE_IDLE);
  // A new controller: after it has answered the states, ENGAGE is taken.
  Process second({Exe("stewart-controller"), "--config", config, "--domain", "122"},
                 d + "/second.log");
  EXPECT_TRUE(op.RequestUntil(stewart_msg_REQUEST_ENGAGE, stewart_msg_MODE_ENGAGED, 20))
      << ReadText(d + "/run/plant.log");
  std::this_thread::sleep_for(std::chrono::seconds(1));
  kill(launch.pid(), SIGTERM);
  ASSERT_EQ(launch.Wait(std::chrono::seconds(60)), 0) << ReadText(d + "/launch.log");
  kill(second.pid(), SIGTERM);
  second.Wait(std::chrono::seconds(10));

  const JsonValue plant = JsonValue::Parse(ReadText(d + "/run/plant.json"));
  EXPECT_GE(plant["engage_refused"].number(), 5);
  ExpectParkedAndBraked(plant);
  // Between the fault and the new engage no controller force reached the legs.
  const auto states = Messages<msg::PlatformState>(d + "/run/run.mcap", "stewart_platform_state");
  bool faulted = false, reengaged = false;
  size_t braked_idle = 0;
  for (const auto& [t, s] : states) {
    if (s.mode() == msg::MODE_FAULT) faulted = true;
    if (faulted && s.mode() == msg::MODE_ENGAGING) reengaged = true;
    if (faulted && !reengaged) {
      ASSERT_NE(s.force_source(), msg::FORCE_CONTROLLER) << s.seq();
      if (s.mode() == msg::MODE_IDLE) {
        ASSERT_EQ(s.force_source(), msg::FORCE_BRAKES) << s.seq();
        ++braked_idle;
      }
    }
  }
  EXPECT_TRUE(faulted && reengaged);
  EXPECT_GT(braked_idle, 0u);  // and every idle state there on the brakes
}

// Must show: SIGTERM of the plant mid-motion: parked on the local law and braked before exit.
TEST(SafetyTest, SigtermOfThePlantParksAndBrakesBeforeItExits) {
  const std::string d = FreshDir("sigterm");
  const std::string config = d + "/sigterm.toml";
  std::ofstream(config) << "[service]\nloop = \"realtime\"\ndomain = 123\n"
                           "[modes]\nstart_engaged = true\n";
  Process launch({Exe("stewart-launch"), "--config", config, "--out", d + "/run", "--duration",
                  "60", "--keep-going"},
                 d + "/launch.log");
  WaitForLog(d + "/run/plant.log", "running");
  std::this_thread::sleep_for(std::chrono::seconds(3));
  const pid_t plant_pid = PidOf(d + "/run", "stewart-plant");
  ASSERT_GT(plant_pid, 0);
  ASSERT_EQ(kill(plant_pid, SIGTERM), 0);
  ASSERT_EQ(launch.Wait(std::chrono::seconds(60)), 0) << ReadText(d + "/launch.log");

  const JsonValue plant = JsonValue::Parse(ReadText(d + "/run/plant.json"));
  ExpectParkedAndBraked(plant);
  EXPECT_GT(plant["stop_park_time"].number(), 0.0);
  EXPECT_LE(plant["stop_park_time"].number(), 4.0 + 2.0);
  ExpectRecordingHoldsWhatWasPublished(d + "/run", {"plant"});
  const auto states = Messages<msg::PlatformState>(d + "/run/run.mcap", "stewart_platform_state");
  ASSERT_FALSE(states.empty());
  bool parking = false;
  size_t local = 0;
  const msg::PlatformState* prev = nullptr;
  for (const auto& [t, s] : states) {
    if (s.mode() == msg::MODE_PARKING) parking = true;
    if (parking) {
      ASSERT_NE(s.force_source(), msg::FORCE_CONTROLLER) << s.seq();
      if (s.force_source() == msg::FORCE_LOCAL_LAW) ++local;
    }
    if (prev != nullptr && s.seq() == prev->seq() + 1) {
      for (int i = 0; i < 6; ++i) ASSERT_LT(std::abs(s.pose(i) - prev->pose(i)), 1e-3);
    }
    prev = &s;
  }
  // The park ramp (park_duration, 4 s of platform time) on the local law, then the brakes.
  EXPECT_GE(local, 4000u);
  EXPECT_EQ(ExpectModesFollowThePlantsLog(states, plant, 0.001),
            (std::vector<std::string>{"engaged", "parking", "idle"}));
  EXPECT_EQ(states.back().second.mode(), msg::MODE_IDLE);
  EXPECT_EQ(states.back().second.force_source(), msg::FORCE_BRAKES);
}

// Must show: two platforms' stacks and two hosts on one domain, writes interleaved: every demand
// of each platform is applied by its own platform, none by the other.
TEST(SafetyTest, TwoPlatformsOnOneDomainEachApplyExactlyTheirOwnDemands) {
  const std::string d = FreshDir("two_platforms");
  const std::string config = d + "/two.toml";
  std::ofstream(config) << "[service]\nloop = \"realtime\"\ndomain = 124\n"
                           "[cueing]\nsource = \"demand\"\ndemand_timeout = 5.0\n";
  Process p0({Exe("stewart-launch"), "--config", config, "--platform-id", "0", "--out", d + "/p0",
              "--duration", "9"},
             d + "/p0.log");
  Process p7({Exe("stewart-launch"), "--config", config, "--platform-id", "7", "--out", d + "/p7",
              "--duration", "9"},
             d + "/p7.log");
  WaitForLog(d + "/p0/plant.log", "running");
  WaitForLog(d + "/p7/plant.log", "running");
  // A host of both platforms: in both partitions.
  dds::Participant participant(124, security::PlatformsParticipantOptions({0, 7}));
  dds::Topics topics(participant);
  dds::Writer<stewart_msg_PoseDemand> hosts(
      participant, topics.pose_demand, dds::TopicQos(dds::kPoseDemandTopic, dds::Role::kWriter));
  for (int i = 0; i < 200 && hosts.MatchedReaders() < 4; ++i) {  // 2 cueings, 2 recorders
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  ASSERT_GE(hosts.MatchedReaders(), 4u);
  constexpr int kDemands = 180;  // 3 s at 60 Hz per platform
  constexpr uint64_t kOffset7 = 1000000;
  for (int i = 0; i < kDemands; ++i) {
    for (uint32_t id : {0u, 7u}) {
      stewart_msg_PoseDemand m{};
      m.platform_id = id;
      m.seq = (id == 7 ? kOffset7 : 0) + static_cast<uint64_t>(i);
      m.pose[2] = 0.55 + (id == 7 ? -0.05 : 0.05) * std::sin(0.1 * i);
      ASSERT_EQ(hosts.Write(m), DDS_RETCODE_OK);
    }
    std::this_thread::sleep_for(std::chrono::microseconds(16667));
  }
  ASSERT_EQ(p0.Wait(std::chrono::seconds(60)), 0) << ReadText(d + "/p0.log");
  ASSERT_EQ(p7.Wait(std::chrono::seconds(60)), 0) << ReadText(d + "/p7.log");

  for (uint32_t id : {0u, 7u}) {
    const std::string dir = d + (id == 0 ? "/p0" : "/p7");
    const JsonValue cue = JsonValue::Parse(ReadText(dir + "/cueing.json"));
    // Each platform took its own demands (a keep-last-1 reader keeps the newer of two that
    // arrive within one of its periods, so a stalled cueing may take a few less).
    EXPECT_LE(cue["demands"].number(), kDemands) << id;
    EXPECT_GE(cue["demands"].number(), kDemands * 9 / 10) << id;
    EXPECT_EQ(cue["rejected_demands"].number(), 0) << id;
    std::set<int64_t> applied;
    for (const auto& [t, r] : Messages<msg::Reference>(dir + "/run.mcap", "stewart_reference")) {
      if (r.platform_id() != id || r.demand_seq() < 0) continue;
      applied.insert(r.demand_seq());
    }
    // Every reference of this platform followed one of its own demands, and nearly all of them
    // were in effect for at least one step (two taken in one step: the newer wins).
    const int64_t first = id == 7 ? static_cast<int64_t>(kOffset7) : 0;
    ASSERT_FALSE(applied.empty()) << id;
    EXPECT_GE(*applied.begin(), first) << id;
    EXPECT_LE(*applied.rbegin(), first + kDemands - 1) << id;
    EXPECT_GE(applied.size(), static_cast<size_t>(kDemands) * 9 / 10) << id;
    EXPECT_EQ(*applied.rbegin(), first + kDemands - 1) << id;
  }
}

}  // namespace
}  // namespace stewart
