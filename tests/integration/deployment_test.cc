// Process-level tests of the loopback deployment: real processes over Cyclone DDS on
// 127.0.0.1, each test on its own domain id, bounded in time, cleaned up.

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include <gtest/gtest.h>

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

const std::string kSource = STEWART_SOURCE_DIR;

// Must show: the lockstep four-process run matches stewart-sim to 1e-9 on the paper scenario.
TEST(DeploymentTest, LockstepRunMatchesStewartSim) {
  const std::string d = FreshDir("lockstep");
  RunPaperSimAndLockstep(d, 101);
  if (HasFatalFailure()) return;

  ExpectLockstepRunIsTheSim(d);
  mcap::ReadResult r;
  const auto states =
      Messages<msg::PlatformState>(d + "/run/run.mcap", "stewart_platform_state", &r);
  EXPECT_TRUE(r.ok && r.complete) << r.error;
  std::set<uint64_t> seqs;
  for (const auto& [t, s] : states) seqs.insert(s.seq());
  ASSERT_EQ(seqs.size(), 20000u);
  EXPECT_EQ(*seqs.rbegin(), 19999u);
}

// Must show (issue 15): a law beyond the paper's and the platform effects run the same in the
// distributed loop as in stewart-sim: the controller service's integral law (its state kept
// across states, started afresh only when its commands did not drive the legs) on a plant
// with a payload, a force lag, a one-period delay and noisy encoders equals the in-process
// run on every summary field.
TEST(DeploymentTest, LockstepRunWithTheIntegralLawAndPlatformEffectsMatchesStewartSim) {
  const std::string d = FreshDir("lockstep-law");
  const std::string config = d + "/law.toml";
  std::ofstream(config) << ReadText(kSource + "/deploy/config/paper-lockstep.toml")
                        << "[controller]\nlaw = \"integral\"\n"
                           "[plant]\nmass_scale = 1.5\ninertia_scale = 1.5\npayload_mass = 50\n"
                           "payload_com = [0.05, 0.0, 0.2]\nactuator_bandwidth = 80\n"
                           "delay_periods = 1\nencoder_resolution = 1e-6\n"
                           "encoder_noise = 2e-7\nnoise_seed = 9\nfriction_coulomb = 20\n"
                           "[scenario]\nduration = 6\nmetrics_start = 1\n";
  Process sim({Exe("stewart-sim"), "--quiet", "--config", config, "--json", d + "/sim.json"},
              d + "/sim.log");
  ASSERT_EQ(sim.Wait(std::chrono::seconds(60)), 0) << ReadText(d + "/sim.log");
  Process launch(
      {Exe("stewart-launch"), "--config", config, "--domain", "171", "--out", d + "/run"},
      d + "/launch.log");
  ASSERT_EQ(launch.Wait(std::chrono::seconds(120)), 0) << ReadText(d + "/launch.log");
  const JsonValue expected = JsonValue::Parse(ReadText(d + "/sim.json"));
  const JsonValue actual = JsonValue::Parse(ReadText(d + "/run/controller.json"));
  EXPECT_EQ(actual["steps"].number(), 6000);
  EXPECT_EQ(expected["law"].string(), "integral");
  ExpectJsonNear(expected, actual, "summary");
  // And the law did its work: the heavy plant tracked to µm where the paper's law is 1.2 mm off.
  EXPECT_LT(expected["rms_error"].array()[2].number(), 2e-5);
}

// A service that crashes says where: "fatal signal 11" and its stack in its log, and it still
// dies of the signal (the launcher and the tests see SIGSEGV, not an exit code).
TEST(DeploymentTest, AServiceThatCrashesLeavesItsStackInItsLog) {
  const std::string d = FreshDir("crash_report");
  Process controller({Exe("stewart-controller"), "--domain", "172"}, d + "/controller.log");
  WaitForLog(d + "/controller.log", "controller ready");
  ASSERT_EQ(kill(controller.pid(), SIGSEGV), 0);
  EXPECT_EQ(controller.Wait(std::chrono::seconds(20)), 128 + SIGSEGV);
  const std::string log = ReadText(d + "/controller.log");
  EXPECT_NE(log.find("fatal signal 11, stack:"), std::string::npos) << log;
  EXPECT_NE(log.find("stewart-controller("), std::string::npos) << log;  // frames in the binary
}

// Must show: SIGKILL of the controller mid-run: the plant detects the loss within its deadline
// plus one period, parks without a NaN or a force over its limit, and latches the fault; the
// recording stays readable and holds the run up to the kill and after it.
TEST(DeploymentTest, ControllerKillParksThePlatformAndLatchesTheFault) {
  const std::string d = FreshDir("kill");
  const std::string config = d + "/kill.toml";
  std::ofstream(config) << "[service]\nloop = \"realtime\"\ncommand_deadline = 0.02\n"
                           "[modes]\nstart_engaged = true\nfallback_duration = 2.0\n"
                           "[scenario]\nmetrics_start = 1.0\n";
  Process launch({Exe("stewart-launch"), "--config", config, "--domain", "102", "--out", d + "/run",
                  "--duration", "8", "--keep-going"},
                 d + "/launch.log");
  // Wait for the loop to run (the plant logs its start), then kill the controller.
  for (int i = 0; i < 300 && ReadText(d + "/run/plant.log").find("running") == std::string::npos;
       ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  std::this_thread::sleep_for(std::chrono::seconds(3));
  std::istringstream pids(ReadText(d + "/run/pids.txt"));
  std::string name;
  pid_t pid = -1, controller = -1;
  while (pids >> name >> pid) {
    if (name == "stewart-controller") controller = pid;
  }
  ASSERT_GT(controller, 0);
  ASSERT_EQ(kill(controller, SIGKILL), 0);
  ASSERT_EQ(launch.Wait(std::chrono::seconds(60)), 0) << ReadText(d + "/launch.log");

  const JsonValue plant = JsonValue::Parse(ReadText(d + "/run/plant.json"));
  const auto faults = static_cast<uint32_t>(plant["fault_bits"].number());
  EXPECT_TRUE(faults & 1u) << "command-timeout fault latched";
  // Detected at the first tick after the deadline passed: one tick earlier the newest command
  // was still within the deadline, at the fault tick it was not. Ticks are one period apart,
  // so the loss is detected within the deadline plus one period (plus that tick's jitter).
  EXPECT_GT(plant["fault_detect_latency"].number(), 0.02);
  EXPECT_GE(plant["fault_previous_tick_age"].number(), 0.0);
  EXPECT_LE(plant["fault_previous_tick_age"].number(), 0.02);
  EXPECT_EQ(plant["nonfinite_forces"].number(), 0);
  EXPECT_LE(plant["peak_applied_force"].number(), 5000.0);

  // Every state the plant published and every reference is in the recording (the killed
  // controller left no statistics; its commands are counted against the plant's below).
  ExpectRecordingHoldsWhatWasPublished(d + "/run", {"plant", "cueing"});
  const auto states = Messages<msg::PlatformState>(d + "/run/run.mcap", "stewart_platform_state");
  ASSERT_FALSE(states.empty());
  const auto commands = Messages<msg::ActuatorCommand>(d + "/run/run.mcap", "stewart_actuator_cmd");
  // The controller's commands up to the kill, none lost on the way to the recorder (what its
  // telemetry had not yet sent when it was killed is not in the file, nor counted lost).
  ASSERT_GT(plant["commands"].number(), 0);
  ASSERT_FALSE(commands.empty());
  const JsonValue rec = JsonValue::Parse(ReadText(d + "/run/recorder.json"));
  EXPECT_EQ(rec["topics"]["stewart_actuator_cmd"]["lost"].number(), 0);
  for (size_t i = 1; i < commands.size(); ++i) {
    ASSERT_EQ(commands[i].second.seq(), commands[i - 1].second.seq() + 1) << i;
  }
  uint64_t last_answered = 0;  // the newest state a command answered
  for (const auto& [t, c] : commands) last_answered = std::max(last_answered, c.state_seq());
  size_t fault_states = 0;
  uint64_t first_fault = 0;
  for (const auto& [t, s] : states) {
    ASSERT_EQ(s.leg_force_size(), 6);
    for (double f : s.leg_force()) {
      ASSERT_TRUE(std::isfinite(f));
      ASSERT_LE(std::abs(f), 5000.0);
    }
    for (double p : s.pose()) ASSERT_TRUE(std::isfinite(p));
    if (s.mode() == msg::MODE_FAULT && fault_states++ == 0) first_fault = s.seq();
  }
  // Engaged, then the fault, latched to the end: the controller's loss is the only change.
  EXPECT_EQ(ExpectModesFollowThePlantsLog(states, plant, 0.001),
            (std::vector<std::string>{"engaged", "fault"}));
  // The fault came after every state the controller answered (states, not the recorder's
  // clock), and the park on the plant's own law ran its whole ramp (fallback_duration, 2 s of
  // platform time) before the run ended.
  EXPECT_GT(first_fault, last_answered) << "a fault while the controller still answered";
  EXPECT_GE(fault_states, 2000u);
  const msg::PlatformState& last = states.back().second;
  EXPECT_EQ(last.mode(), msg::MODE_FAULT);
  EXPECT_TRUE(last.fault_bits() & 1u);
  // Parked: at the park pose (neutral lowered 0.15 m) and at rest.
  EXPECT_NEAR(last.pose(2), 0.55 - 0.15, 0.003);
  for (int i : {0, 1, 3, 4, 5}) EXPECT_NEAR(last.pose(i), 0.0, 0.003) << i;
  for (double v : last.pose_dot()) EXPECT_NEAR(v, 0.0, 0.003);
}

// Must show: a host publishing 50 Hz PoseDemands with jitter and out-of-envelope steps makes
// the platform follow smoothly and stay inside the envelope.
TEST(DeploymentTest, JitteryOutOfEnvelopeHostDemandsAreFollowedSmoothly) {
  const std::string d = FreshDir("host");
  const std::string config = d + "/host.toml";
  // A generous command deadline: this test is about cueing, and ctest runs it beside others
  // on two cores (the deadline itself is the kill test's subject).
  std::ofstream(config) << "[service]\nloop = \"realtime\"\ndomain = 103\ncommand_deadline = 0.1\n"
                           "[modes]\nengage_duration = 0.5\n"
                           "[cueing]\nsource = \"demand\"\n"
                           "[scenario]\nmetrics_start = 1.0\n";
  Process launch(
      {Exe("stewart-launch"), "--config", config, "--out", d + "/run", "--duration", "13"},
      d + "/launch.log");
  Process host({Exe("stewart-host-demo"), "--config", config, "--engage", "--profile", "steps",
                "--rate", "50", "--jitter", "0.005", "--duration", "11.5"},
               d + "/host.log");
  EXPECT_EQ(host.Wait(std::chrono::seconds(60)), 0) << ReadText(d + "/host.log");
  ASSERT_EQ(launch.Wait(std::chrono::seconds(60)), 0) << ReadText(d + "/launch.log");

  const double margin = 0.005;
  const double env_min[6] = {-0.4, -0.4, 0.30, -0.45, -0.45, -0.5};
  const double env_max[6] = {0.4, 0.4, 0.80, 0.45, 0.45, 0.5};
  const double vmax[6] = {0.5, 0.5, 0.5, 0.8, 0.8, 0.8};
  const double amax[6] = {4.0, 4.0, 4.0, 6.0, 6.0, 6.0};
  const auto refs = Messages<msg::Reference>(d + "/run/run.mcap", "stewart_reference");
  const auto states = Messages<msg::PlatformState>(d + "/run/run.mcap", "stewart_platform_state");
  ExpectRecordingHoldsWhatWasPublished(d + "/run");
  ASSERT_FALSE(refs.empty());
  double max_x = -1.0, max_roll = -1.0;
  size_t engaged = 0;
  for (const auto& [t, r] : refs) {
    for (int i = 0; i < 6; ++i) {
      ASSERT_GE(r.pose(i), env_min[i] + margin - 1e-12) << "axis " << i;
      ASSERT_LE(r.pose(i), env_max[i] - margin + 1e-12) << "axis " << i;
      ASSERT_LE(std::abs(r.pose_dot(i)), vmax[i] + 1e-9) << "axis " << i;
      // Acceleration limited (the engage blend adds its own, bounded, term).
      ASSERT_LE(std::abs(r.pose_ddot(i)), amax[i] + 2.0) << "axis " << i;
    }
  }
  for (const auto& [t, s] : states) {
    for (int i = 0; i < 6; ++i) {
      ASSERT_GE(s.pose(i), env_min[i]) << "axis " << i << " at seq " << s.seq();
      ASSERT_LE(s.pose(i), env_max[i]) << "axis " << i << " at seq " << s.seq();
    }
    if (s.mode() == msg::MODE_ENGAGED) {
      ++engaged;
      max_x = std::max(max_x, s.pose(0));
      max_roll = std::max(max_roll, s.pose(3));
    }
    EXPECT_EQ(s.fault_bits(), 0u);
  }
  // Engaged once by the host, for the run, and parked at its end.
  const JsonValue plant = JsonValue::Parse(ReadText(d + "/run/plant.json"));
  EXPECT_EQ(
      ExpectModesFollowThePlantsLog(states, plant, 0.001),
      (std::vector<std::string>{"power-up", "idle", "engaging", "engaged", "parking", "idle"}));
  EXPECT_GT(engaged, 0u);
  // The out-of-envelope steps were followed up to the (shrunk) envelope.
  EXPECT_NEAR(max_x, 0.4 - margin, 0.002);
  EXPECT_NEAR(max_roll, 0.45 - margin, 0.002);
  // The host's demands reached the cueing: each one it took was in the recording too.
  const JsonValue cue = JsonValue::Parse(ReadText(d + "/run/cueing.json"));
  const auto demands = Messages<msg::PoseDemand>(d + "/run/run.mcap", "stewart_pose_demand");
  EXPECT_GT(cue["demands"].number(), 0);
  EXPECT_LE(cue["demands"].number() + cue["rejected_demands"].number(),
            static_cast<double>(demands.size()));
}

}  // namespace
}  // namespace stewart

namespace stewart {
namespace {

// Bumpless switching between pose demands and washout cueing (source "host"), and a lost host
// fading to neutral: every reference within a rate bound of the one before (a jump would be
// decimetres in a millisecond), the switch taken, and the platform back at neutral at the end.
TEST(DeploymentTest, HostSwitchesFromDemandsToWashoutWithoutAJumpAndFadesWhenLost) {
  const std::string d = FreshDir("switch");
  const std::string config = d + "/switch.toml";
  std::ofstream(config) << "[service]\nloop = \"realtime\"\ncommand_deadline = 0.1\n"
                           "[modes]\nstart_engaged = true\n"
                           "[cueing]\nsource = \"host\"\ndemand_timeout = 0.5\n"
                           "[scenario]\nmetrics_start = 1.0\n";
  Process launch({Exe("stewart-launch"), "--config", config, "--domain", "109", "--out", d + "/run",
                  "--duration", "13"},
                 d + "/launch.log");
  for (int i = 0; i < 300 && ReadText(d + "/run/plant.log").find("running") == std::string::npos;
       ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  Process demands({Exe("stewart-host-demo"), "--config", config, "--domain", "109", "--profile",
                   "sine", "--rate", "50", "--duration", "3"},
                  d + "/demands.log");
  ASSERT_EQ(demands.Wait(std::chrono::seconds(30)), 0) << ReadText(d + "/demands.log");
  Process motion({Exe("stewart-host-demo"), "--config", config, "--domain", "109", "--manoeuvre",
                  "turbulence", "--rate", "60", "--duration", "4"},
                 d + "/motion.log");
  ASSERT_EQ(motion.Wait(std::chrono::seconds(30)), 0) << ReadText(d + "/motion.log");
  ASSERT_EQ(launch.Wait(std::chrono::seconds(60)), 0) << ReadText(d + "/launch.log");

  const JsonValue cueing = JsonValue::Parse(ReadText(d + "/run/cueing.json"));
  EXPECT_GE(cueing["source_switches"].number(), 1);
  EXPECT_GE(cueing["motion_timeouts"].number(), 1);
  // Both hosts' samples reached the cueing, and each one it took is in the recording too.
  const std::string mcap = d + "/run/run.mcap";
  const auto motions = Messages<msg::VehicleMotion>(mcap, "stewart_vehicle_motion");
  const auto demanded = Messages<msg::PoseDemand>(mcap, "stewart_pose_demand");
  ASSERT_FALSE(motions.empty());
  EXPECT_GT(cueing["vehicle_motions"].number(), 0);
  EXPECT_GT(cueing["demands"].number(), 0);
  EXPECT_LE(cueing["vehicle_motions"].number() + cueing["rejected_motions"].number(),
            static_cast<double>(motions.size()));
  EXPECT_LE(cueing["demands"].number() + cueing["rejected_demands"].number(),
            static_cast<double>(demanded.size()));

  ExpectRecordingHoldsWhatWasPublished(d + "/run");
  const auto refs = Messages<msg::Reference>(mcap, "stewart_reference");
  ASSERT_FALSE(refs.empty());
  double worst_step = 0.0, moved = 0.0;
  const msg::Reference* prev = nullptr;
  for (const auto& [t, ref] : refs) {
    if (prev != nullptr && ref.state_seq() == prev->state_seq() + 1) {
      for (int i = 0; i < 6; ++i) {
        worst_step = std::max(worst_step, std::abs(ref.pose(i) - prev->pose(i)));
        moved = std::max(moved, std::abs(ref.pose(i) - refs.front().second.pose(i)));
      }
    }
    prev = &ref;
  }
  EXPECT_GT(moved, 0.05);         // demands and washout both moved it
  EXPECT_LT(worst_step, 1.5e-3);  // m or rad per 1 ms step: ≤ 1.5 m/s, never a jump
  // Host silent since ~7 s: back at neutral (0.55 m, level) by the end of the engaged run (the
  // plant then parks at the end of the run, and the references follow it down).
  const auto states = Messages<msg::PlatformState>(mcap, "stewart_platform_state");
  uint64_t last_engaged = 0, last_engaged_time = 0;
  for (const auto& [t, s] : states) {
    if (s.mode() == msg::MODE_ENGAGED) {
      last_engaged = s.seq();
      last_engaged_time = t;
    }
  }
  // Engaged for the run, the hosts' whole time and after (the fade is the cueing's own).
  const JsonValue plant = JsonValue::Parse(ReadText(d + "/run/plant.json"));
  EXPECT_EQ(ExpectModesFollowThePlantsLog(states, plant, 0.001),
            (std::vector<std::string>{"engaged", "parking", "idle"}));
  ASSERT_GT(last_engaged_time, motions.back().first);
  const msg::Reference* last_ptr = nullptr;
  for (const auto& [t, ref] : refs) {
    if (ref.state_seq() == last_engaged) last_ptr = &ref;
  }
  ASSERT_NE(last_ptr, nullptr);
  const msg::Reference& last = *last_ptr;
  EXPECT_NEAR(last.pose(2), 0.55, 5e-3);
  for (int i : {0, 1, 3, 4, 5}) EXPECT_NEAR(last.pose(i), 0.0, 5e-3) << i;

  // The fidelity tool on this recording: the turbulence's heave was there and partly felt.
  Process fidelity({Exe("stewart-telemetry"), "fidelity", "--json", d + "/run/run.mcap"},
                   d + "/fidelity.json");
  ASSERT_EQ(fidelity.Wait(std::chrono::seconds(60)), 0) << ReadText(d + "/fidelity.json");
  const JsonValue f = JsonValue::Parse(ReadText(d + "/fidelity.json"));
  EXPECT_TRUE(f["ok"].boolean());
  EXPECT_GT(f["samples"].number(), 0);
  EXPECT_LE(f["samples"].number(), static_cast<double>(states.size()));
  EXPECT_GT(f["axes"]["f_z"]["aircraft_rms"].number(), 0.3);
  EXPECT_GT(f["axes"]["f_z"]["felt_rms"].number(), 0.01);
  // Every axis's comparison is one: correlations in [-1, 1] (not NaN, which a constant felt
  // series would give without the tool's guard), the best of the delays searched (0 .. 0.5 s,
  // FidelityParams' default) no worse than the undelayed one.
  for (const char* axis : {"f_x", "f_y", "f_z", "p", "q", "r"}) {
    const double c = f["axes"][axis]["correlation"].number();
    const double best = f["axes"][axis]["best_correlation"].number();
    const double delay = f["axes"][axis]["delay"].number();
    EXPECT_TRUE(c >= -1.0 && c <= 1.0) << axis << " " << c;
    EXPECT_TRUE(best >= c - 1e-12 && best <= 1.0) << axis << " " << best << " vs " << c;
    EXPECT_TRUE(delay >= 0.0 && delay <= 0.5) << axis << " " << delay;
  }
}

}  // namespace
}  // namespace stewart
