// stewart-drive-sim: the hardware behind the plant's UDP backend. Six simulated drives and the
// platform's physics (common/drive/drive_simulator.h) behind the cyclic drive protocol
// (docs/drives.md) on [drives] address. Lockstep: each setpoint is answered at once, after one
// period of physics (a repeated sequence is answered again without stepping). Real time: its own
// 1 kHz clock, like hardware: each period it takes what arrived, steps, and sends its feedback to
// the bridge of the last setpoint taken; no valid setpoint for watchdog_timeout -> STO.
// Not a DDS participant: its statistics (--summary) and log are its record.

#include <arpa/inet.h>

#include <cmath>
#include <fstream>
#include <optional>

#include <spdlog/spdlog.h>

#include "common/drive/drive_simulator.h"
#include "common/service/clock.h"
#include "common/service/service.h"
#include "common/service/udp_socket.h"
#include "common/util/durations.h"
#include "common/util/json_writer.h"

namespace {

using stewart::drive::DatagramFault;
using stewart::drive::DriveSimulator;

stewart::drive::DriveSimParams MakeParams(const stewart::StewartConfig& c) {
  const stewart::ScenarioConfig scenario = stewart::MakeScenarioConfig(c);
  stewart::drive::DriveSimParams p;
  p.plant = scenario.plant;
  p.disturbance = scenario.disturbance;
  p.initial_pose = stewart::InitialPose(c);
  p.dt = c.dt;
  p.platform_id = c.service.platform_id;
  p.watchdog_timeout = c.drives.watchdog_timeout;
  p.force_bandwidth = c.drives.force_bandwidth;
  p.brake_deceleration = c.drives.brake_deceleration;
  p.encoder_resolution = c.drives.encoder_resolution;
  p.continuous_force = c.drives.continuous_force;
  p.thermal_time_constant = c.drives.thermal_time_constant;
  return p;
}

double MonotonicSeconds() { return stewart::NsToSeconds(stewart::MonotonicNs()); }

constexpr int kMaxPerPeriod = 64;

class DriveSimNode {
 public:
  DriveSimNode(const stewart::StewartConfig& c, stewart::StopSignal* stop)
      : config_(c), stop_(stop), sim_(MakeParams(c)), socket_(c.drives.address) {}

  int Run(double wall_duration, std::ofstream* trace) {
    trace_ = trace;
    spdlog::info("drives on udp {} ({}, {} Hz, watchdog {} ms, force bandwidth {})",
                 config_.drives.address,
                 config_.service.loop == stewart::LoopMode::kLockstep ? "lockstep" : "real time",
                 1.0 / config_.dt, config_.drives.watchdog_timeout * 1e3,
                 config_.drives.force_bandwidth > 0.0
                     ? std::to_string(config_.drives.force_bandwidth) + " Hz"
                     : std::string("ideal"));
    stewart::NotifyReady();
    if (config_.service.loop == stewart::LoopMode::kLockstep) {
      RunLockstep();
    } else {
      RunRealTime(wall_duration);
    }
    return 0;
  }

  std::string StatsJson() const {
    stewart::JsonWriter w;
    const auto& k = sim_.counters();
    w.BeginObject();
    w.Key("steps").Value(static_cast<long long>(k.steps));
    w.Key("overruns").Value(static_cast<long long>(overruns_));
    w.Key("setpoints").BeginObject();
    for (int i = 0; i < static_cast<int>(DatagramFault::kCount); ++i) {
      w.Key(stewart::drive::ToString(static_cast<DatagramFault>(i)))
          .Value(static_cast<long long>(k.setpoints.by_reason[static_cast<size_t>(i)]));
    }
    w.EndObject();
    w.Key("feedback_sent").Value(static_cast<long long>(feedback_sent_));
    w.Key("watchdog_trips").Value(static_cast<long long>(k.watchdog_trips));
    w.Key("fault_resets").Value(static_cast<long long>(k.fault_resets));
    w.Key("enables").Value(static_cast<long long>(k.enables));
    w.Key("sessions").Value(static_cast<long long>(k.sessions));
    w.Key("final_state").Value(stewart::drive::ToString(sim_.state()));
    w.Key("brakes_engaged").Value(sim_.brakes_engaged());
    w.Key("final_pose").Array(sim_.plant_state().pose);
    w.Key("final_pose_dot").Array(sim_.plant_state().pose_dot);
    w.Key("brake_events").BeginArray();
    for (const auto& e : sim_.brake_events()) {
      w.BeginObject();
      w.Key("t").Value(e.t - t0_);
      w.Key("since_last_setpoint").Value(e.since_last_setpoint);
      w.Key("previous_step_since").Value(e.previous_step_since);
      w.Key("cause").Value(static_cast<long long>(e.cause));
      w.Key("leg_speed").Value(e.leg_speed);
      w.Key("stop_time").Value(e.stop_time);
      w.Key("stop_wall_time").Value(e.stop_wall_time);
      w.Key("travel").Value(e.travel);
      w.Key("peak_deceleration").Value(e.peak_deceleration);
      w.EndObject();
    }
    w.EndArray();
    w.EndObject();
    return w.str();
  }

 private:
  // One datagram from `from`: decoded and offered; kNone when taken.
  DatagramFault Offer(std::span<const std::uint8_t> bytes, long n, const sockaddr_in& from,
                      double now) {
    stewart::drive::Setpoint sp;
    const DatagramFault f = n != static_cast<long>(stewart::drive::kSetpointSize)
                                ? DatagramFault::kSize
                                : stewart::drive::DecodeSetpoint(bytes.first(n), &sp);
    if (f != DatagramFault::kNone) {
      sim_.OnRefused(f);
      return f;
    }
    const std::uint64_t source =
        (static_cast<std::uint64_t>(ntohl(from.sin_addr.s_addr)) << 16) | ntohs(from.sin_port);
    const DatagramFault g = sim_.OnSetpoint(sp, source, now);
    if (g == DatagramFault::kNone) {
      if (!bridge_ || !stewart::SameEndpoint(*bridge_, from)) {
        spdlog::info("bridge at {}", stewart::ToString(from));
      }
      bridge_ = from;
    }
    return g;
  }

  void SendFeedback() {
    if (!bridge_) return;
    last_feedback_ = stewart::drive::EncodeFeedback(sim_.MakeFeedback());
    if (socket_.SendTo(last_feedback_, *bridge_)) ++feedback_sent_;
  }

  void AfterStep(double now) {
    Log(now);
    if (trace_ != nullptr) {
      const auto& s = sim_.plant_state();
      *trace_ << now - t0_ << ',' << static_cast<int>(sim_.state()) << ','
              << (sim_.brakes_engaged() ? 1 : 0);
      for (int i = 0; i < 6; ++i) *trace_ << ',' << sim_.legs().length[i];
      for (int i = 0; i < 6; ++i) *trace_ << ',' << sim_.legs().rate[i];
      for (int i = 0; i < 6; ++i) *trace_ << ',' << sim_.drive_force()[i];
      for (int i = 0; i < 6; ++i) *trace_ << ',' << s.pose[i];
      *trace_ << '\n';
    }
  }

  void Log(double now) {
    const auto state = sim_.state();
    if (state != logged_state_) {
      const bool fault = state == stewart::drive::DriveState::kFault;
      if (fault && !sim_.brake_events().empty()) {
        const auto& e = sim_.brake_events().back();
        spdlog::warn(
            "t = {:.3f} s: {} -> STO ({}{:.1f} ms after the last valid setpoint), legs at up "
            "to {:.3f} m/s, brakes on",
            now - t0_, stewart::drive::ToString(logged_state_),
            e.cause == stewart::drive::kStatusStoActive ? "watchdog: " : "drive fault: ",
            e.since_last_setpoint * 1e3, e.leg_speed);
      } else {
        spdlog::info("t = {:.3f} s: {} -> {}", now - t0_, stewart::drive::ToString(logged_state_),
                     stewart::drive::ToString(state));
      }
      logged_state_ = state;
    }
    const size_t n = sim_.brake_events().size();
    if (n > 0 && logged_stops_ < n && sim_.brake_events().back().stop_time >= 0.0) {
      const auto& e = sim_.brake_events().back();
      spdlog::info(
          "legs braked to rest {:.1f} ms after the STO ({:.1f} ms on the clock): travel "
          "{:.4f} m, peak deceleration {:.2f} m/s^2",
          e.stop_time * 1e3, e.stop_wall_time * 1e3, e.travel, e.peak_deceleration);
      logged_stops_ = n;
    }
  }

  void RunLockstep() {
    std::array<std::uint8_t, 512> buf{};
    double t = 0.0;
    while (!stop_->stop_requested()) {
      sockaddr_in from{};
      const long n = socket_.Receive(buf, 200, &from);
      if (n < 0) continue;
      const DatagramFault f = Offer(buf, std::min<long>(n, static_cast<long>(buf.size())), from, t);
      if (f == DatagramFault::kNone) {
        t += config_.dt;
        sim_.Step(t);
        SendFeedback();
        AfterStep(t);
      } else if (f == DatagramFault::kDuplicate && bridge_ &&
                 stewart::SameEndpoint(*bridge_, from)) {
        socket_.SendTo(last_feedback_, from);  // a resend: the same answer, no second step
      }
    }
  }

  void RunRealTime(double wall_duration) {
    // Paced as the plant's loop is (PeriodicTicker), without its last-microseconds spin: a
    // period whose work ended after its tick is an overrun; one that ended more than a period
    // late resynchronises to now (no burst of catch-up periods after a stall).
    stewart::PeriodicTicker ticker(stewart::SecondsToNs(config_.dt), 0);
    t0_ = MonotonicSeconds();
    const double end = wall_duration > 0.0 ? t0_ + wall_duration : 0.0;
    std::array<std::uint8_t, 512> buf{};
    while (!stop_->stop_requested()) {
      ticker.Wait();
      ticker.Next();
      overruns_ = ticker.overruns();
      double now = MonotonicSeconds();
      // What arrived, up to kMaxPerPeriod datagrams: a flood cannot hold the period (and the
      // watchdog) up.
      for (int i = 0; i < kMaxPerPeriod; ++i) {
        sockaddr_in from{};
        const long n = socket_.Receive(buf, 0, &from);
        if (n < 0) break;
        Offer(buf, std::min<long>(n, static_cast<long>(buf.size())), from, MonotonicSeconds());
      }
      now = MonotonicSeconds();
      sim_.Step(now);
      SendFeedback();
      AfterStep(now);
      if (end > 0.0 && now >= end) break;
    }
  }

  const stewart::StewartConfig& config_;
  stewart::StopSignal* stop_;
  DriveSimulator sim_;
  stewart::UdpSocket socket_;
  std::optional<sockaddr_in> bridge_;
  std::array<std::uint8_t, stewart::drive::kFeedbackSize> last_feedback_{};
  std::ofstream* trace_ = nullptr;
  double t0_ = 0.0;
  long long overruns_ = 0;
  std::uint64_t feedback_sent_ = 0;
  stewart::drive::DriveState logged_state_ = stewart::drive::DriveState::kDisabled;
  size_t logged_stops_ = 0;
};

}  // namespace

int main(int argc, char** argv) {
  stewart::ServiceMain service(
      "stewart-drive-sim",
      "six simulated drives with a watchdog and brakes, and the platform's physics, behind the "
      "cyclic UDP drive protocol");
  double duration = 0.0;
  std::string trace_path;
  service.cli()
      .add_option("--duration", duration, "real time: stop after this many wall seconds")
      ->check(CLI::NonNegativeNumber);
  service.cli().add_option(
      "--trace", trace_path,
      "write one CSV row per period: t, state, brakes, leg lengths, rates, forces, pose");
  std::string stats_json;  // the node's, once it has run
  service.WriteStatistics("write statistics and brake events (JSON) at exit",
                          [&](const stewart::StewartConfig&) { return stats_json; });
  return service.Run(argc, argv, [&](const stewart::StewartConfig& c) {
    std::optional<std::ofstream> trace;
    if (!trace_path.empty()) {
      trace.emplace(trace_path);
      if (!*trace) {
        spdlog::error("--trace {}: cannot write it", trace_path);
        return 1;
      }
      *trace << "t,state,brakes,L1,L2,L3,L4,L5,L6,Ld1,Ld2,Ld3,Ld4,Ld5,Ld6,F1,F2,F3,F4,F5,F6,"
                "x,y,z,roll,pitch,yaw\n";
      trace->precision(17);
    }
    if (c.service.loop == stewart::LoopMode::kRealTime) {
      spdlog::info("real-time loop: {}", stewart::PrepareRealTimeThread(stewart::LoopPriority(c)));
    }
    DriveSimNode node(c, service.stop());
    const int rc = node.Run(duration, trace ? &*trace : nullptr);
    stats_json = node.StatsJson();
    return rc;
  });
}
