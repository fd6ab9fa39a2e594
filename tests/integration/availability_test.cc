// Availability of the real-time loop (docs/service.md, "Ride-through"): each process stalled
// (SIGSTOP for 50 ms, then SIGCONT) in the middle of an engaged real-time run, and the cueing
// killed. A late controller or cueing is ridden through on the plant's own law and the
// extrapolated reference, with no fault and the platform within 5 mm of its reference; a
// stalled plant or recorder costs nothing; a silence longer than command_deadline faults and
// parks; a hot-standby controller takes over from a killed primary; the whole deployment
// paused at once (a paused machine) for longer than the deadline and the liveliness lease
// resumes without a fault, and past the participants' lease it loses its matches and finds
// them again without a duplicate in the recording or a cueing taken for a stranger. Real
// processes over Cyclone DDS on 127.0.0.1, domains 125-133 and 153-154, bounded in time.

#include <signal.h>
#include <stdlib.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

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

struct StallRun {
  JsonValue plant;
  std::string mcap;
};

// A `seconds` (9 s) engaged real-time paper run on `domain` with `standbys` hot-standby
// controllers (and `extra_toml` added to its configuration); 2.5 s after the plant runs,
// act(run directory) (stalls, kills).
StallRun RunAndAct(const std::string& name, int domain, int standbys, bool keep_going,
                   const std::function<void(const std::string&)>& act,
                   const std::string& extra_toml = "", int seconds = 9) {
  const std::string d = FreshDir(name);
  const std::string config = d + "/run.toml";
  std::ofstream(config) << "[service]\nloop = \"realtime\"\n"
                           "[modes]\nstart_engaged = true\n[scenario]\nmetrics_start = 1.0\n"
                        << extra_toml;
  std::vector<std::string> argv = {Exe("stewart-launch"),
                                   "--config",
                                   config,
                                   "--domain",
                                   std::to_string(domain),
                                   "--out",
                                   d + "/run",
                                   "--duration",
                                   std::to_string(seconds),
                                   "--standby-controllers",
                                   std::to_string(standbys)};
  if (keep_going) argv.push_back("--keep-going");  // the others run on without the killed
  Process launch(argv, d + "/launch.log");
  WaitForLog(d + "/run/plant.log", "running");
  std::this_thread::sleep_for(std::chrono::milliseconds(2500));
  act(d + "/run");
  const int rc = launch.Wait(std::chrono::seconds(60));
  if (!keep_going) {
    EXPECT_EQ(rc, 0) << ReadText(d + "/launch.log");
  }
  StallRun r;
  r.plant = JsonValue::Parse(ReadText(d + "/run/plant.json"));
  r.mcap = d + "/run/run.mcap";
  return r;
}

// `service` stopped for `stall` three times, 1.5 s apart (or killed, when `kill_it`).
StallRun RunWithStalls(const std::string& name, int domain, const std::string& service,
                       std::chrono::milliseconds stall, bool kill_it = false) {
  return RunAndAct(name, domain, 0, kill_it, [&](const std::string& run) {
    const pid_t pid = PidOf(run, "stewart-" + service);
    ASSERT_GT(pid, 0) << service;
    if (kill_it) {
      kill(pid, SIGKILL);
      return;
    }
    for (int i = 0; i < 3; ++i) {
      kill(pid, SIGSTOP);
      std::this_thread::sleep_for(stall);
      kill(pid, SIGCONT);
      std::this_thread::sleep_for(std::chrono::milliseconds(1500));
    }
  });
}

// The services in `paused` stopped at once for `pause` (the machine paused), then continued,
// in an 11 s run. With `host`, the cueing follows pose demands from a stewart-host-demo
// started 1 s before the pause (and paused with them), which outlives the run.
StallRun RunWithPause(const std::string& name, int domain, std::chrono::milliseconds pause,
                      const std::vector<std::string>& paused,
                      std::optional<Process>* host = nullptr) {
  return RunAndAct(
      name, domain, 0, false,
      [&](const std::string& run) {
        std::vector<pid_t> pids;
        for (const std::string& service : paused) {
          pids.push_back(PidOf(run, service));
          ASSERT_GT(pids.back(), 0) << service;
        }
        if (host != nullptr) {
          host->emplace(
              std::vector<std::string>{Exe("stewart-host-demo"), "--config", run + "/../run.toml",
                                       "--domain", std::to_string(domain), "--profile", "sine",
                                       "--rate", "50", "--duration", "60"},
              run + "/../host.log");
          pids.push_back((*host)->pid());
          std::this_thread::sleep_for(std::chrono::seconds(1));
        }
        for (const pid_t pid : pids) kill(pid, SIGSTOP);
        std::this_thread::sleep_for(pause);
        for (const pid_t pid : pids) kill(pid, SIGCONT);
      },
      host != nullptr ? "[cueing]\nsource = \"demand\"\n" : "", 11);
}

// Every platform state, reference and command recorded once and none missing: their seqs are
// unique and without a gap (one writer of each here; a history sent again after a re-discovery
// is not written twice), whatever number of periods the loop ran.
void ExpectNoDuplicates(const std::string& mcap) {
  auto expect_once_each = [](const auto& messages, const char* topic) {
    std::set<uint64_t> seqs;
    for (const auto& [t, m] : messages) seqs.insert(m.seq());
    ASSERT_FALSE(seqs.empty()) << topic;
    EXPECT_EQ(seqs.size(), messages.size()) << topic << ": recorded twice";
    EXPECT_EQ(*seqs.rbegin() - *seqs.begin() + 1, seqs.size()) << topic << ": a gap";
  };
  expect_once_each(Messages<msg::PlatformState>(mcap, "stewart_platform_state"), "states");
  expect_once_each(Messages<msg::Reference>(mcap, "stewart_reference"), "references");
  expect_once_each(Messages<msg::ActuatorCommand>(mcap, "stewart_actuator_cmd"), "commands");
}

// With one hot-standby controller, the `victims` (names in pids.txt) SIGKILLed.
StallRun RunWithStandby(const std::string& name, int domain,
                        const std::vector<std::string>& victims) {
  return RunAndAct(name, domain, 1, true, [&](const std::string& run) {
    for (const auto& v : victims) {
      const pid_t pid = PidOf(run, v);
      EXPECT_GT(pid, 0) << v;
      if (pid > 0) kill(pid, SIGKILL);
    }
  });
}

struct Tracking {
  size_t engaged = 0;  // engaged states after 1 s
  size_t checked = 0, ride_through = 0, faulted = 0;
  double worst_m = 0.0, worst_rad = 0.0;
  bool finite = true;
};

// Every engaged state after 1 s against the recorded reference for it: the largest deviation
// (translation, rotation), the states on ride-through, any state in FAULT.
Tracking TrackingOf(const std::string& mcap) {
  const auto refs = Messages<msg::Reference>(mcap, "stewart_reference");
  const auto states = Messages<msg::PlatformState>(mcap, "stewart_platform_state");
  std::map<uint64_t, const msg::Reference*> ref_of;
  for (const auto& [t, r] : refs) ref_of[r.state_seq()] = &r;
  Tracking k;
  for (const auto& [t, s] : states) {
    for (double f : s.leg_force()) k.finite = k.finite && std::isfinite(f);
    if (s.mode() == msg::MODE_FAULT) ++k.faulted;
    if (s.mode() != msg::MODE_ENGAGED || s.platform_time() < 1.0) continue;
    ++k.engaged;
    if (s.force_source() == msg::FORCE_RIDE_THROUGH) ++k.ride_through;
    const auto it = ref_of.find(s.seq());
    if (it == ref_of.end()) continue;
    for (int i = 0; i < 3; ++i) {
      k.worst_m = std::max(k.worst_m, std::abs(s.pose(i) - it->second->pose(i)));
      k.worst_rad = std::max(k.worst_rad, std::abs(s.pose(i + 3) - it->second->pose(i + 3)));
    }
    ++k.checked;
  }
  return k;
}

// No fault, engaged to the end of the run then parked and braked, no non-finite force, and
// every engaged state after 1 s that has a reference within `bound` (m, and rad) of it.
Tracking ExpectRiddenThrough(const StallRun& r, double bound) {
  EXPECT_EQ(r.plant["fault_bits"].number(), 0);
  ExpectParkedAndBraked(r.plant);
  EXPECT_EQ(ExpectModesFollowThePlantsLog(
                Messages<msg::PlatformState>(r.mcap, "stewart_platform_state"), r.plant, 0.001),
            (std::vector<std::string>{"engaged", "parking", "idle"}));
  const Tracking k = TrackingOf(r.mcap);
  EXPECT_TRUE(k.finite);
  EXPECT_EQ(k.faulted, 0u);
  ExpectMostEngagedStatesChecked(k.checked, k.engaged);
  EXPECT_LT(k.worst_m, bound);
  EXPECT_LT(k.worst_rad, bound);
  return k;
}

// A command-timeout fault latched, the brakes holding at the end, no non-finite force.
void ExpectFaultedAndBraked(const StallRun& r) {
  EXPECT_NE(static_cast<int>(r.plant["fault_bits"].number()) & 0x1, 0);  // command timeout
  EXPECT_TRUE(r.plant["braked_at_exit"].boolean());
  const Tracking k = TrackingOf(r.mcap);
  EXPECT_TRUE(k.finite);
  EXPECT_GT(k.faulted, 0u);
}

// Must show: a controller silent for 50 ms (three times) is ridden through on the plant's own
// law: no fault latched, ride-through ticks counted, the platform within 5 mm of its reference.
TEST(AvailabilityTest, AControllerStalledFor50msIsRiddenThroughWithoutAFault) {
  const StallRun r =
      RunWithStalls("stall_controller", 125, "controller", std::chrono::milliseconds(50));
  EXPECT_GE(r.plant["ride_through_ticks"].number(), 3 * 40);
  const Tracking k = ExpectRiddenThrough(r, 0.005);
  EXPECT_GE(k.ride_through, 3u * 40u);
}

// Must show: a cueing silent for 50 ms: the controller and the plant carry the last reference
// on (extrapolated, at most reference_max_age), no fault; the states that have a reference stay
// within 5 mm of it.
TEST(AvailabilityTest, ACueingStalledFor50msIsExtrapolatedWithoutAFault) {
  ExpectRiddenThrough(RunWithStalls("stall_cueing", 126, "cueing", std::chrono::milliseconds(50)),
                      0.005);
}

// Must show: a plant stalled for 50 ms resumes; no fault, the loop goes on.
TEST(AvailabilityTest, APlantStalledFor50msResumesWithoutAFault) {
  ExpectRiddenThrough(RunWithStalls("stall_plant", 127, "plant", std::chrono::milliseconds(50)),
                      0.005);
}

// Must show: a recorder stalled for 300 ms (three times) loses nothing (the telemetry queues
// and the reliable batch writers hold what it has not taken) and the loop never notices.
TEST(AvailabilityTest, ARecorderStalledFor300msLosesNothing) {
  const StallRun r =
      RunWithStalls("stall_recorder", 128, "recorder", std::chrono::milliseconds(300));
  EXPECT_EQ(r.plant["fault_bits"].number(), 0);
  // Every sample the plant, the controller and the cueing published, in the file.
  const auto published = ExpectRecordingHoldsWhatWasPublished(std::string(STEWART_TEST_WORK_DIR) +
                                                              "/stall_recorder/run");
  for (const char* topic :
       {"stewart_platform_state", "stewart_actuator_cmd", "stewart_reference"}) {
    EXPECT_EQ(published.count(topic), 1u) << topic;
  }
}

// Must show: a controller silent for longer than command_deadline (0.1 s; here 300 ms) faults:
// the plant parks on its own law, then brakes; no non-finite force ever.
TEST(AvailabilityTest, AControllerSilentPastTheDeadlineFaultsAndParks) {
  const StallRun r =
      RunWithStalls("stall_controller_long", 129, "controller", std::chrono::milliseconds(300));
  ExpectFaultedAndBraked(r);
}

// Must show: a killed cueing: the last reference is carried on for reference_max_age, then
// the controller has none to answer with and the plant holds its pose on its own law until the
// command deadline faults it and it parks; the brakes hold at the end, no non-finite force.
TEST(AvailabilityTest, AKilledCueingFadesThenFaultsAndParks) {
  const StallRun r = RunWithStalls("kill_cueing", 130, "cueing", std::chrono::milliseconds(0),
                                   /*kill_it=*/true);
  ExpectFaultedAndBraked(r);
}

// Must show: the whole deployment paused at once for 1.5 s (a paused machine: past the command
// deadline, 0.1 s, and the control topics' liveliness lease, 1 s; within the participants'
// lease, 5 s) resumes as if nothing happened: the plant counts its own stall and does not
// charge it to the controller, no fault, the platform within 5 mm of its reference, the
// recording whole (nothing lost, nothing twice), no reference refused; the flight-sim host,
// paused with them, is not taken for silent: the cueing counts its own stall, no demand
// timeout, no fade to neutral.
TEST(AvailabilityTest, TheWholeDeploymentPausedFor1500msResumesWithoutAFault) {
  std::optional<Process> host;
  const StallRun r = RunWithPause(
      "pause_all", 153, std::chrono::milliseconds(1500),
      {"stewart-plant", "stewart-controller", "stewart-cueing", "stewart-recorder"}, &host);
  EXPECT_GE(r.plant["plant_stalls"].number(), 1);
  EXPECT_GT(r.plant["longest_plant_stall"].number(), 1.4);
  ExpectRiddenThrough(r, 0.005);
  for (const auto& [reason, n] : r.plant["refused_references"].object()) {
    EXPECT_EQ(n.number(), 0) << reason;
  }
  ExpectNoDuplicates(r.mcap);
  const std::string run = std::string(STEWART_TEST_WORK_DIR) + "/pause_all/run";
  const JsonValue cueing = JsonValue::Parse(ReadText(run + "/cueing.json"));
  EXPECT_GT(cueing["demands"].number(), 0);
  EXPECT_LE(cueing["demands"].number(),
            static_cast<double>(Messages<msg::PoseDemand>(r.mcap, "stewart_pose_demand").size()));
  EXPECT_GE(cueing["stalls"].number(), 1);
  EXPECT_EQ(cueing["demand_timeouts"].number(), 0);
  const JsonValue rec = JsonValue::Parse(ReadText(run + "/recorder.json"));
  for (const char* topic :
       {"stewart_platform_state", "stewart_actuator_cmd", "stewart_reference"}) {
    EXPECT_EQ(rec["topics"][topic]["lost"].number(), 0) << topic;
    EXPECT_EQ(rec["topics"][topic]["duplicates"].number(), 0) << topic;
  }
}

// Must show: plant, controller and cueing paused past the participants' lease (1 s here, a
// Cyclone configuration of the test's own) while the recorder runs on: the recorder forgets
// them (its lease thread runs: certain) and discovers them again under new DDS handles, and
// the transient-local telemetry history they send again is not recorded twice, nothing lost.
// Among the paused ones the leases may or may not expire (who runs first after the pause):
// either way the cueing stays the bound one (no reference refused as a stranger's; it is bound
// by its participant, not its handle) and the plant parks and brakes; it may fault meanwhile.
TEST(AvailabilityTest, APausePastTheLeaseRediscoversWithoutDuplicatesOrStrangers) {
  const char* uri = std::getenv("CYCLONEDDS_URI");
  ASSERT_NE(uri, nullptr);
  std::string xml = ReadText(std::string(uri).substr(std::string("file://").size()));
  const std::string lease = "<LeaseDuration>5 s</LeaseDuration>";
  const size_t at = xml.find(lease);
  ASSERT_NE(at, std::string::npos) << uri;
  xml.replace(at, lease.size(), "<LeaseDuration>1 s</LeaseDuration>");
  const std::string dir = FreshDir("pause_past_lease_config");
  std::ofstream(dir + "/cyclonedds.xml") << xml;
  struct RestoreUri {  // the other tests of this process (a whole-binary run) keep theirs
    std::string was;
    ~RestoreUri() { setenv("CYCLONEDDS_URI", was.c_str(), 1); }
  } restore{uri};
  setenv("CYCLONEDDS_URI", ("file://" + dir + "/cyclonedds.xml").c_str(), 1);
  const StallRun r = RunWithPause("pause_past_lease", 154, std::chrono::milliseconds(1500),
                                  {"stewart-plant", "stewart-controller", "stewart-cueing"});
  EXPECT_EQ(r.plant["refused_references"]["foreign writer"].number(), 0);
  EXPECT_GE(r.plant["plant_stalls"].number(), 1);
  EXPECT_TRUE(r.plant["braked_at_exit"].boolean());
  ExpectNoDuplicates(r.mcap);
  const JsonValue rec = JsonValue::Parse(
      ReadText(std::string(STEWART_TEST_WORK_DIR) + "/pause_past_lease/run/recorder.json"));
  EXPECT_GT(rec["topics"]["stewart_platform_state"]["second_copies"].number(), 0)
      << "the history was not sent again: the lease did not expire";
  EXPECT_EQ(rec["topics"]["stewart_platform_state"]["lost"].number(), 0);
}

std::string GuidText(const msg::PlatformState& s) {
  std::string g;
  for (int i = 0; i < s.controller_guid_size(); ++i)
    g += std::to_string(s.controller_guid(i)) + ":";
  return g;
}

// Must show: SIGKILL of the primary controller in the middle of the paper scenario with a hot
// standby running: no fault, commands continuous (every engaged state driven by a controller
// or, for the few periods of the hand-over, ridden through), tracking within 2 mm of the
// reference, and the recording names the controller of every step: the primary, then the
// standby, one hand-over. Prints the hand-over time.
TEST(AvailabilityTest, HotStandbyTakesOverWhenThePrimaryControllerIsKilled) {
  const StallRun r = RunWithStandby("standby_kill_primary", 132, {"stewart-controller"});
  EXPECT_EQ(r.plant["fault_bits"].number(), 0);
  // At least the one of the kill (at start-up the owner can change once more while the
  // ownership settles: the standby's first commands may arrive before the primary's).
  EXPECT_GE(r.plant["controller_handovers"].number(), 1);
  ExpectParkedAndBraked(r.plant);
  const Tracking k = TrackingOf(r.mcap);
  EXPECT_TRUE(k.finite);
  EXPECT_EQ(k.faulted, 0u);
  ExpectMostEngagedStatesChecked(k.checked, k.engaged);
  EXPECT_LT(k.worst_m, 0.002);
  EXPECT_LT(k.worst_rad, 0.002);
  // Who commanded each engaged step.
  const auto states = Messages<msg::PlatformState>(r.mcap, "stewart_platform_state");
  std::vector<std::string> owners;  // in order, each change once
  double last_primary_t = -1.0, first_standby_t = -1.0;
  size_t brakes = 0;
  for (const auto& [t, s] : states) {
    if (s.mode() != msg::MODE_ENGAGED || s.platform_time() < 1.0) continue;
    if (s.force_source() == msg::FORCE_BRAKES || s.force_source() == msg::FORCE_LOCAL_LAW) ++brakes;
    if (s.force_source() != msg::FORCE_CONTROLLER) continue;
    ASSERT_EQ(s.controller_guid_size(), 2);
    const std::string g = GuidText(s);
    if (owners.empty() || owners.back() != g) owners.push_back(g);
    if (owners.size() == 1) last_primary_t = s.platform_time();
    if (owners.size() == 2 && first_standby_t < 0) first_standby_t = s.platform_time();
  }
  EXPECT_EQ(brakes, 0u);
  ASSERT_EQ(owners.size(), 2u) << "one hand-over, primary to standby";
  std::printf(
      "hot standby: hand-over %.1f ms (last primary step t = %.3f s, first standby "
      "step t = %.3f s), %lld ride-through ticks in the run\n",
      (first_standby_t - last_primary_t) * 1e3, last_primary_t, first_standby_t,
      static_cast<long long>(r.plant["ride_through_ticks"].number()));
  EXPECT_LT(first_standby_t - last_primary_t, 0.1);  // before the command deadline
}

// Must show: SIGKILL of both controllers: the plant rides through, then faults at the
// command deadline, parks on its own law and holds the brakes; never a non-finite force.
TEST(AvailabilityTest, KillingBothControllersFaultsAndParks) {
  const StallRun r = RunWithStandby("standby_kill_both", 133,
                                    {"stewart-controller", "stewart-controller-standby-1"});
  ExpectFaultedAndBraked(r);
  const auto states = Messages<msg::PlatformState>(r.mcap, "stewart_platform_state");
  size_t local = 0;
  for (const auto& [t, s] : states) {
    if (s.mode() == msg::MODE_FAULT) {
      ASSERT_NE(s.force_source(), msg::FORCE_CONTROLLER) << s.seq();
      if (s.force_source() == msg::FORCE_LOCAL_LAW) ++local;
    }
  }
  // Parked on its own law: the whole ramp to the park pose (fallback_duration, 5 s of platform
  // time) before the brakes, not cut short by the end of the run.
  EXPECT_FALSE(r.plant["stop_immediate"].boolean());
  EXPECT_GE(local, 5000u);
  EXPECT_EQ(states.back().second.force_source(), msg::FORCE_BRAKES);
}

}  // namespace
}  // namespace stewart
