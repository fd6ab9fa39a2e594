// The actuator bridge over the cyclic UDP drive protocol (docs/drives.md), through real
// processes: stewart-drive-sim is the hardware, the plant drives it with `backend = "udp"`.
// The lockstep paper run over UDP is the stewart-sim run while a hostile sender throws
// malformed and forged datagrams at the drives; SIGKILL of the plant during motion ends in the
// drives' Safe Torque Off and the brakes, a restarted plant finds the drives in STO, stays
// braked, and RESET + ENGAGE resumes; a stalled drive simulator faults the plant onto the
// brakes. DDS on 127.0.0.1, domains 145-147; UDP on 127.0.0.1 ports 47145-47147.

#include <arpa/inet.h>
#include <signal.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <fstream>
#include <random>
#include <sstream>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "common/drive/drive_protocol.h"
#include "common/util/json_reader.h"
#include "stewart.pb.h"
#include "tests/integration/operator.h"
#include "tests/integration/process.h"
#include "tests/integration/recording_helpers.h"

namespace stewart {
namespace {

using testing::Exe;
using testing::FreshDir;
using testing::Operator;
using testing::Process;
using testing::ReadText;

// Sends hostile datagrams to 127.0.0.1:port until stopped: random bytes of random lengths,
// truncated and corrupted setpoints, another version, and well-formed setpoints (valid CRC) of
// another platform, another period, an old sequence and a far-future one, and feedback
// datagrams (the wrong direction). All from one socket that is not the bridge's.
class HostileSender {
 public:
  explicit HostileSender(int port) : fd_(socket(AF_INET, SOCK_DGRAM, 0)) {
    to_.sin_family = AF_INET;
    to_.sin_port = htons(static_cast<uint16_t>(port));
    inet_pton(AF_INET, "127.0.0.1", &to_.sin_addr);
    thread_ = std::thread([this] { Run(); });
  }
  ~HostileSender() { Stop(); }
  void Stop() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
    if (fd_ >= 0) close(fd_);
    fd_ = -1;
  }
  long long sent() const { return sent_; }

 private:
  void Send(const std::uint8_t* data, size_t n) {
    if (sendto(fd_, data, n, 0, reinterpret_cast<const sockaddr*>(&to_), sizeof to_) >= 0) ++sent_;
  }
  // A setpoint with a correct CRC after `edit` changed its fields.
  template <typename Edit>
  void SendSetpoint(Edit edit, int byte_offset = -1, std::uint8_t value = 0) {
    drive::Setpoint sp;
    sp.sequence = 1;  // the bridge's sequences start at the wall clock in µs: this is old
    sp.period_ns = 1000000;
    sp.control =
        drive::kControlSwitchOn | drive::kControlEnableOperation | drive::kControlReleaseBrake;
    sp.value.setConstant(4900.0);
    edit(&sp);
    auto bytes = drive::EncodeSetpoint(sp);
    if (byte_offset >= 0) bytes[static_cast<size_t>(byte_offset)] ^= value;  // CRC now wrong
    Send(bytes.data(), bytes.size());
  }
  void Run() {
    std::mt19937_64 rng(145);
    std::vector<std::uint8_t> junk(300);
    while (!stop_) {
      const auto n = static_cast<size_t>(rng() % junk.size());
      for (auto& b : junk) b = static_cast<std::uint8_t>(rng());
      Send(junk.data(), n);
      SendSetpoint([](drive::Setpoint*) {});                             // out of order
      SendSetpoint([](drive::Setpoint* s) { s->platform_id = 9; });      // another platform
      SendSetpoint([](drive::Setpoint* s) { s->period_ns = 2000000; });  // another period
      SendSetpoint([](drive::Setpoint* s) { s->sequence = ~0ull >> 1; },
                   static_cast<int>(rng() % 88), static_cast<std::uint8_t>(1 + rng() % 255));
      SendSetpoint([](drive::Setpoint* s) { s->sequence = ~0ull >> 1; }, 4, 3);  // version 2
      // A forged, well-formed setpoint far ahead in sequence: not the bridge the drives serve.
      SendSetpoint([](drive::Setpoint* s) { s->sequence = ~0ull >> 1; });
      drive::Feedback fb;
      fb.sequence = 1;
      const auto f = drive::EncodeFeedback(fb);
      Send(f.data(), f.size());  // the other direction's datagram
      auto sp = drive::EncodeSetpoint(drive::Setpoint{});
      Send(sp.data(), 40);  // truncated
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
  }

  int fd_;
  sockaddr_in to_{};
  std::atomic<bool> stop_{false};
  std::atomic<long long> sent_{0};
  std::thread thread_;
};

double Count(const JsonValue& counts, const char* reason) { return counts[reason].number(); }

// Must show: the lockstep paper scenario with backend "udp" reproduces stewart-sim (the
// protocol carries the doubles bit for bit), while a hostile sender's datagrams are refused by
// reason and never applied.
TEST(DrivesTest, LockstepPaperRunOverUdpIsStewartSimDespiteHostileDatagrams) {
  const std::string d = FreshDir("udp_lockstep");
  std::unique_ptr<HostileSender> hostile;
  RunPaperSimAndLockstep(d, 145, [&] { hostile = std::make_unique<HostileSender>(47145); },
                         {"--backend", "udp", "--drives-address", "127.0.0.1:47145"});
  if (HasFatalFailure()) return;
  hostile->Stop();
  ExpectLockstepRunIsTheSim(d);
  const JsonValue drive = JsonValue::Parse(ReadText(d + "/run/drive-sim.json"));
  const JsonValue& sp = drive["setpoints"];
  // Every kind of hostile datagram came and was refused by its reason; no more refusals than
  // it sent.
  double refused = 0;
  for (const char* reason : {"size", "magic", "version", "crc", "source"}) {
    EXPECT_GT(Count(sp, reason), 0) << reason;
    refused += Count(sp, reason);
  }
  EXPECT_LE(refused, static_cast<double>(hostile->sent()));
  // The drives took exactly the setpoints the plant sent (resends aside), one per step: none
  // of the hostile ones.
  const JsonValue plant = JsonValue::Parse(ReadText(d + "/run/plant.json"));
  EXPECT_EQ(Count(sp, "taken"), plant["actuators"]["drives"]["setpoints_sent"].number());
  EXPECT_EQ(Count(sp, "taken"), drive["steps"].number());
  EXPECT_GE(drive["steps"].number(), 20000);
  EXPECT_EQ(drive["watchdog_trips"].number(), 0);
  EXPECT_EQ(drive["final_state"].string(), "disabled");  // the plant's clean exit
  EXPECT_EQ(plant["actuators"]["backend"].string(), "udp");
  EXPECT_EQ(plant["actuators"]["drives"]["exchanges_lost"].number(), 0);
  EXPECT_EQ(plant["fault_bits"].number(), 0);
}

struct TraceRow {
  double t;
  int state;
  bool brakes;
  double length[6];
  double rate[6];
};

std::vector<TraceRow> ReadTrace(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);  // header
  std::vector<TraceRow> rows;
  while (std::getline(in, line)) {
    std::istringstream ss(line);
    TraceRow r{};
    char c = 0;
    int brakes = 0;
    ss >> r.t >> c >> r.state >> c >> brakes;
    r.brakes = brakes != 0;
    for (double& v : r.length) ss >> c >> v;
    for (double& v : r.rate) ss >> c >> v;
    if (ss) rows.push_back(r);
  }
  return rows;
}

// The watchdog at 20 ms: these processes run with normal scheduling on a shared two-core
// machine, where the plant's loop stalls beyond 5 ms several times a minute (measured here:
// wake-up jitter up to 27 ms, 43 overruns in 15 s); with SCHED_FIFO (service.realtime_priority)
// the default 5 ms holds. The STO logic is the same at any timeout.
constexpr double kTestWatchdog = 0.02;

class RealTimeDrives {
 public:
  RealTimeDrives(const std::string& dir, int domain, int port) : dir_(dir), domain_(domain) {
    config_ = dir + "/rt.toml";
    std::ofstream(config_) << "[service]\nloop = \"realtime\"\n"
                              "[modes]\nengage_duration = 0.5\nfallback_duration = 1.0\n"
                              "park_duration = 1.0\n"
                              "[plant]\nbackend = \"udp\"\n"
                              "[drives]\nwatchdog_timeout = 0.02\naddress = \"127.0.0.1:" +
                                  std::to_string(port) + "\"\n";
    drive_ = Start("stewart-drive-sim", "drive-sim",
                   {"--summary", dir + "/drive-sim.json", "--trace", dir + "/drive-sim.csv"});
    WaitForLog(dir + "/drive-sim.log", "drives on udp");
    controller_ = Start("stewart-controller", "controller", {});
    cueing_ = Start("stewart-cueing", "cueing", {});
    plant_ = StartPlant("plant");
  }
  std::unique_ptr<Process> Start(const std::string& exe, const std::string& name,
                                 std::vector<std::string> extra) {
    std::vector<std::string> argv = {Exe(exe), "--config", config_, "--domain",
                                     std::to_string(domain_)};
    argv.insert(argv.end(), extra.begin(), extra.end());
    return std::make_unique<Process>(argv, dir_ + "/" + name + ".log");
  }
  std::unique_ptr<Process> StartPlant(const std::string& name) {
    auto p = Start("stewart-plant", name, {"--summary", dir_ + "/" + name + ".json"});
    WaitForLog(dir_ + "/" + name + ".log", "running");
    return p;
  }
  // SIGTERM: the plant parks and brakes first, the drive simulator last.
  void StopAll() {
    for (auto* p : {&plant_, &cueing_, &controller_, &drive_}) {
      if (*p) (*p)->Wait(std::chrono::seconds(0), std::chrono::seconds(15));
    }
  }
  std::unique_ptr<Process>& plant() { return plant_; }
  // RESET (when not idle) and ENGAGE until the platform has been ENGAGED on the trajectory for
  // `seconds`: a machine stall beyond the watchdog trips the drives (the hardware's answer), and
  // the operator resets again, as an operator would.
  static bool EngageAndRun(Operator& op, double seconds) {
    op.RequestUntil(-1, stewart_msg_MODE_IDLE, 10);  // the plant's first mode, or a fault
    for (int attempt = 0; attempt < 4; ++attempt) {
      if (op.Mode() != stewart_msg_MODE_IDLE &&
          !op.RequestUntil(stewart_msg_REQUEST_RESET, stewart_msg_MODE_IDLE, 15)) {
        continue;
      }
      if (!op.RequestUntil(stewart_msg_REQUEST_ENGAGE, stewart_msg_MODE_ENGAGED, 15)) continue;
      std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
      if (op.Mode() == stewart_msg_MODE_ENGAGED) return true;
    }
    return false;
  }
  std::unique_ptr<Process>& drive() { return drive_; }

 private:
  std::string dir_, config_;
  int domain_;
  std::unique_ptr<Process> drive_, controller_, cueing_, plant_;
};

// The drive simulator's STO trips so far, as its log tells them.
size_t StoCount(const std::string& log) {
  size_t n = 0;
  for (size_t at = log.find("-> STO"); at != std::string::npos; at = log.find("-> STO", at + 1)) {
    ++n;
  }
  return n;
}

// Must show: SIGKILL of stewart-plant during motion -> the drive simulator's STO within
// watchdog_timeout (+1 period), legs braked to a stop with bounded deceleration, recorded in its
// log and statistics; a restarted plant reads the drives' state, stays braked, and RESET +
// ENGAGE resumes.
TEST(DrivesTest, AKilledPlantEndsInStoAndBrakesAndARestartedPlantResumesAfterResetAndEngage) {
  const std::string d = FreshDir("udp_plant_kill");
  RealTimeDrives run(d, 146, 47146);
  Operator op(146);
  ASSERT_TRUE(RealTimeDrives::EngageAndRun(op, 2.5)) << ReadText(d + "/plant.log");
  // A loaded machine can stall the plant past the 20 ms watchdog before the kill (an STO that
  // EngageAndRun resets): the kill's STO is the one after those.
  const size_t stos_before = StoCount(ReadText(d + "/drive-sim.log"));
  ASSERT_EQ(kill(run.plant()->pid(), SIGKILL), 0);  // on the paper trajectory
  run.plant()->Wait(std::chrono::seconds(5));
  std::this_thread::sleep_for(std::chrono::seconds(1));

  // The restarted plant finds the drives in STO: FAULT, on the brakes.
  run.plant() = run.StartPlant("plant2");
  ASSERT_TRUE(op.RequestUntil(-1, stewart_msg_MODE_FAULT, 10)) << ReadText(d + "/plant2.log");
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  EXPECT_EQ(op.Mode(), stewart_msg_MODE_FAULT);
  // RESET: the drives clear their STO, the local law parks from where the brakes held the
  // platform; then ENGAGE.
  EXPECT_TRUE(RealTimeDrives::EngageAndRun(op, 1.0)) << ReadText(d + "/plant2.log");
  run.StopAll();

  const JsonValue drive = JsonValue::Parse(ReadText(d + "/drive-sim.json"));
  ASSERT_GT(drive["brake_events"].array().size(), stos_before) << ReadText(d + "/drive-sim.log");
  const JsonValue& sto = drive["brake_events"].array()[stos_before];
  const double timeout = kTestWatchdog, dt = 0.001, decel = 5.0;
  // Tripped at the first drive period past the watchdog timeout.
  EXPECT_LE(sto["previous_step_since"].number(), timeout);
  EXPECT_GT(sto["since_last_setpoint"].number(), timeout);
  EXPECT_EQ(sto["cause"].number(), drive::kStatusStoActive);
  std::printf(
      "STO %.3f ms after the last setpoint (the period before: %.3f ms); legs at %.3f m/s "
      "stopped in %.1f ms (%.1f ms on the clock) over %.2f mm, peak deceleration %.3f m/s^2\n",
      sto["since_last_setpoint"].number() * 1e3, sto["previous_step_since"].number() * 1e3,
      sto["leg_speed"].number(), sto["stop_time"].number() * 1e3,
      sto["stop_wall_time"].number() * 1e3, sto["travel"].number() * 1e3,
      sto["peak_deceleration"].number());
  EXPECT_GT(sto["leg_speed"].number(), 0.01);  // it was moving
  EXPECT_GE(sto["stop_time"].number(), 0.0);   // and came to rest
  // In the drives' periods: a stalled period stretches the clock, not the braking.
  EXPECT_LE(sto["stop_time"].number(), sto["leg_speed"].number() / decel + 3 * dt);
  EXPECT_GE(sto["stop_wall_time"].number(), sto["stop_time"].number() - 3 * dt);
  EXPECT_LE(sto["peak_deceleration"].number(), decel * (1 + 1e-6));
  EXPECT_GE(drive["fault_resets"].number(), 1);
  EXPECT_GE(drive["enables"].number(), 2);
  EXPECT_NE(ReadText(d + "/drive-sim.log").find("STO (watchdog"), std::string::npos);
  EXPECT_NE(ReadText(d + "/plant2.log").find("STO"), std::string::npos);

  // From the trace: while braking no leg sped up and the fastest lost at most decel·dt per
  // period; from rest to the fault reset (the plant killed, restarted, in FAULT) the legs
  // did not move at all.
  const auto rows = ReadTrace(d + "/drive-sim.csv");
  ASSERT_FALSE(rows.empty());
  // The kill's STO: the trace's (stos_before + 1)-th entry into state 3.
  size_t trip = 0;
  for (size_t entered = 0;; ++trip) {
    ASSERT_LT(trip, rows.size());
    if (rows[trip].state == 3 && (trip == 0 || rows[trip - 1].state != 3) &&
        entered++ == stos_before) {
      break;
    }
  }
  size_t reset = trip;
  while (reset < rows.size() && rows[reset].state == 3) ++reset;
  ASSERT_LT(reset, rows.size()) << "never reset";
  auto fastest = [](const TraceRow& r) {
    double v = 0;
    for (double x : r.rate) v = std::max(v, std::abs(x));
    return v;
  };
  size_t rest = trip;
  for (size_t i = trip + 1; i < reset && fastest(rows[i - 1]) > 0.0; ++i) {
    EXPECT_LE(fastest(rows[i - 1]) - fastest(rows[i]), decel * dt * (1 + 1e-6) + 1e-12) << i;
    EXPECT_LE(fastest(rows[i]), fastest(rows[i - 1]) + 1e-12) << i;
    rest = i;
  }
  // Braked for the kill, the restart and the wait: at least the test's own 1 s sleep after the
  // kill and 0.5 s in FAULT, less the braking (the drives' clock, rows' t).
  EXPECT_GE(rows[reset].t - rows[rest].t, 1.0);
  for (size_t i = rest + 1; i < reset; ++i) {
    for (int j = 0; j < 6; ++j) ASSERT_EQ(rows[i].length[j], rows[rest].length[j]) << i;
  }
  const JsonValue plant2 = JsonValue::Parse(ReadText(d + "/plant2.json"));
  EXPECT_TRUE(plant2["braked_at_exit"].boolean());
  EXPECT_EQ(plant2["nonfinite_forces"].number(), 0);
}

// Must show: a drive simulator stopped (SIGSTOP) for 100 ms faults the plant onto the brakes
// (no feedback within feedback_timeout), nothing non-finite is commanded, and RESET + ENGAGE
// resumes after it continues.
TEST(DrivesTest, AStalledDriveSimulatorFaultsThePlantOntoTheBrakes) {
  const std::string d = FreshDir("udp_drive_stall");
  RealTimeDrives run(d, 147, 47147);
  Operator op(147);
  ASSERT_TRUE(RealTimeDrives::EngageAndRun(op, 1.5)) << ReadText(d + "/plant.log");
  kill(run.drive()->pid(), SIGSTOP);
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  kill(run.drive()->pid(), SIGCONT);
  EXPECT_TRUE(op.RequestUntil(-1, stewart_msg_MODE_FAULT, 5));
  EXPECT_TRUE(RealTimeDrives::EngageAndRun(op, 1.0)) << ReadText(d + "/plant.log");
  run.StopAll();
  const JsonValue plant = JsonValue::Parse(ReadText(d + "/plant.json"));
  EXPECT_NE(ReadText(d + "/plant.log").find("no drive feedback"), std::string::npos);
  EXPECT_EQ(plant["nonfinite_forces"].number(), 0);
  EXPECT_TRUE(plant["braked_at_exit"].boolean());
  bool faulted = false;
  for (const auto& m : plant["mode_changes"].array()) faulted |= m["mode"].string() == "fault";
  EXPECT_TRUE(faulted);
}

}  // namespace
}  // namespace stewart
