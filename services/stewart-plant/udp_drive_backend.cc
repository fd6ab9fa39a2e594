#include "services/stewart-plant/udp_drive_backend.h"

#include <array>
#include <cmath>
#include <stdexcept>

#include <spdlog/spdlog.h>

#include "common/service/clock.h"
#include "common/util/durations.h"

namespace stewart {
namespace {

using drive::DatagramFault;
using drive::DriveState;

constexpr int kResendMs = 50;     // lockstep: a setpoint unanswered this long is sent again
constexpr int kSilentWaitMs = 5;  // lockstep, the drives silent: the wait for each answer
constexpr int kMaxDrain = 256;    // datagrams taken per call at most (a flood cannot stall a tick)
constexpr std::int64_t kEnablePeriods = 20;  // torque asked for this long without enabled: fault

std::uint16_t StatusUnion(const drive::Feedback& fb) {
  std::uint16_t s = 0;
  for (const auto w : fb.status) s |= w;
  return s;
}

}  // namespace

UdpDriveBackend::UdpDriveBackend(const StewartConfig& config, bool lockstep)
    : socket_(config.drives.bridge_address),
      drives_(ParseHostPort(config.drives.address)),
      lockstep_(lockstep),
      platform_id_(config.service.platform_id),
      period_ns_(static_cast<std::uint32_t>(SecondsToNs(config.dt))),
      dt_(config.dt),
      force_limit_(config.gains.leg_force_limit),
      feedback_timeout_(config.drives.feedback_timeout),
      lockstep_timeout_(config.service.lockstep_timeout),
      late_window_(
          static_cast<std::uint64_t>(std::ceil(config.drives.watchdog_timeout / config.dt)) + 1) {
  // A restarted bridge continues above its predecessor's sequence numbers: they start at the
  // wall clock in µs (the drives take only newer ones).
  sequence_ = static_cast<std::uint64_t>(WallClockNs() / 1000);
  // First contact: a disable (torque off, brakes on; a latched fault stays latched) until the
  // drives answer it.
  drive::Setpoint hello;
  hello.control = 0;
  hello.sequence = ++sequence_;
  hello.platform_id = platform_id_;
  hello.period_ns = period_ns_;
  const double until = Now() + config.service.startup_timeout;
  const auto bytes = drive::EncodeSetpoint(hello);
  for (int attempt = 0; Now() < until; ++attempt) {
    socket_.SendTo(bytes, drives_);
    ++(attempt == 0 ? setpoints_sent_ : resends_);  // the drives take it once
    if (Drain(100, hello.sequence)) break;
  }
  if (!have_feedback_) {
    throw std::runtime_error("no feedback from the drives at " + config.drives.address +
                             " within " + std::to_string(config.service.startup_timeout) +
                             " s (is stewart-drive-sim running there, and no other bridge driving "
                             "it? [drives] address)");
  }
  spdlog::info("drives at {}: {} (bridge on udp port {})", config.drives.address,
               drive::ToString(feedback_.state), socket_.local_port());
}

UdpDriveBackend::~UdpDriveBackend() = default;

double UdpDriveBackend::Now() const { return NsToSeconds(MonotonicNs()); }

void UdpDriveBackend::OnFeedback(const drive::Feedback& fb) {
  feedback_ = fb;
  have_feedback_ = true;
  feedback_time_ = Now();
  // (Logged on a change of state or status, the end-stop bit aside: it can chatter.)
  const std::uint16_t status = StatusUnion(fb) & ~drive::kStatusEndStop;
  if (fb.state != logged_state_ || status != logged_status_) {
    const spdlog::level::level_enum level =
        fb.state == DriveState::kFault ? spdlog::level::warn : spdlog::level::info;
    spdlog::log(level, "drives: {} -> {} (status 0x{:02x}{})", drive::ToString(logged_state_),
                drive::ToString(fb.state), status,
                (status & drive::kStatusStoActive) ? ", STO" : "");
    logged_state_ = fb.state;
    logged_status_ = status;
  }
}

bool UdpDriveBackend::Drain(int wait_ms, std::uint64_t answer_to) {
  std::array<std::uint8_t, drive::kFeedbackSize + 64> buf{};
  const double until = Now() + wait_ms * 1e-3;
  bool answered = false;
  for (int taken = 0; taken < kMaxDrain; ++taken) {
    int timeout = 0;
    if (wait_ms > 0 && !answered) {
      timeout = static_cast<int>(std::ceil((until - Now()) * 1e3));
      if (timeout <= 0) break;
    }
    sockaddr_in from{};
    const long n = socket_.Receive(buf, timeout, &from);
    if (n < 0) {
      if (wait_ms > 0 && !answered && Now() < until) continue;
      break;
    }
    if (!SameEndpoint(from, drives_)) continue;  // not the drives: not even counted
    drive::Feedback fb;
    const auto size = static_cast<std::size_t>(std::min<long>(n, static_cast<long>(buf.size())));
    DatagramFault f = n > static_cast<long>(buf.size())
                          ? DatagramFault::kSize
                          : drive::DecodeFeedback(std::span(buf.data(), size), &fb);
    if (f == DatagramFault::kNone) {
      if (fb.platform_id != platform_id_) {
        f = DatagramFault::kPlatform;
      } else if (fb.period_ns != period_ns_) {
        f = DatagramFault::kPeriod;
      } else if (fb.answered_sequence > sequence_) {
        f = DatagramFault::kMalformed;  // answers a setpoint never sent
      } else if (lockstep_ ? (answer_to != 0 && fb.answered_sequence != answer_to)
                           : fb.answered_sequence + late_window_ < sequence_) {
        f = DatagramFault::kLate;  // answers an older setpoint (or another session's)
      } else {
        if (have_feedback_ && fb.sequence < feedback_order_.newest() &&
            fb.answered_sequence > feedback_.answered_sequence) {
          // Lower sequence numbers answering newer setpoints: the drives restarted (a power
          // cycle). Their new count is taken from here on.
          spdlog::warn("drives: restarted (feedback sequence {} after {})", fb.sequence,
                       feedback_order_.newest());
          ++drive_restarts_;
          feedback_order_.Reset();
        }
        f = feedback_order_.Accept(fb.sequence);
      }
    }
    counters_.Count(f);
    if (f != DatagramFault::kNone) continue;
    OnFeedback(fb);
    const std::uint64_t a = fb.answered_sequence;
    if (!lockstep_ && a > confirmed_ && a <= sequence_ && sequence_ - a < kRing) {
      setpoint_to_applied_us_.Add((Now() - sent_at_[a % kRing]) * 1e6);
      confirmed_ = a;
    }
    if (answer_to == 0 || fb.answered_sequence >= answer_to) answered = true;
  }
  return answered;
}

void UdpDriveBackend::Exchange(drive::Setpoint sp) {
  sp.sequence = ++sequence_;
  sp.platform_id = platform_id_;
  sp.period_ns = period_ns_;
  sp.feedback_sequence = have_feedback_ ? feedback_.sequence : 0;
  const auto bytes = drive::EncodeSetpoint(sp);
  sent_at_[sp.sequence % kRing] = Now();
  ((sp.control & drive::kControlReleaseBrake) != 0 ? last_torque_seq_ : last_brake_seq_) =
      sp.sequence;
  if (!socket_.SendTo(bytes, drives_)) ++send_failures_;
  ++setpoints_sent_;
  if (!lockstep_) return;
  // Once silent, a short wait for each answer: a dead drive does not hold the plant up (it
  // faulted), and drives that answer again are heard.
  if (silent_) {
    silent_ = !Drain(kSilentWaitMs, sp.sequence);
    return;
  }
  const double until = Now() + lockstep_timeout_;
  while (!Drain(kResendMs, sp.sequence)) {
    if (Now() >= until) {
      if (!silent_) {
        spdlog::error("drives: no answer to setpoint {} within {} s", sp.sequence,
                      lockstep_timeout_);
      }
      silent_ = true;
      ++exchanges_lost_;
      return;
    }
    ++resends_;  // the drives answer a repeated sequence without stepping again
    if (!socket_.SendTo(bytes, drives_)) ++send_failures_;
  }
  silent_ = false;
}

LegMeasurement UdpDriveBackend::ReadLegs() {
  if (!lockstep_) Drain(0, 0);
  return {feedback_.position, feedback_.velocity};
}

void UdpDriveBackend::Apply(const Vector6d& leg_forces, bool brakes, double /*dt*/) {
  drive::Setpoint sp;
  sp.kind = drive::SetpointKind::kForce;
  const bool torque_wanted = !brakes;
  const bool acknowledge = acknowledge_;  // asserted again every period while it is wanted
  acknowledge_ = false;
  if (acknowledge && feedback_.state == DriveState::kFault) {
    // Fault reset is an edge: set and clear on alternate periods until the drives clear.
    sp.control = reset_edge_ ? 0 : drive::kControlFaultReset;
    if (!reset_edge_) ++fault_resets_sent_;
    reset_edge_ = !reset_edge_;
    brakes = true;
  } else {
    reset_edge_ = false;
    sp.control = drive::kControlSwitchOn;  // the brakes: ready, torque off
    if (!brakes && feedback_.state == DriveState::kDisabled) {
      // Disabled drives switch on first (a braked period). Lockstep: as an exchange of its own
      // before this period's (the platform at rest under the brakes), so that this period's
      // force is applied as the in-process backend applies it; real time: this period.
      if (lockstep_) {
        drive::Setpoint on;
        on.control = drive::kControlSwitchOn;
        Exchange(on);
      } else {
        brakes = true;
      }
    }
    if (!brakes) {
      sp.control |= drive::kControlEnableOperation | drive::kControlReleaseBrake;
      sp.value = ClampLegForces(leg_forces, force_limit_, nullptr);
    }
  }
  Exchange(sp);
  const bool enabled = feedback_.state == DriveState::kEnabled;
  torque_wait_ = torque_wanted && !enabled ? torque_wait_ + 1 : 0;
}

bool UdpDriveBackend::Healthy(std::string* problem) const {
  // The reason is formatted only when asked for (the plant asks on a change, not every tick).
  auto fail = [&](const auto& why) {
    if (problem != nullptr) *problem = why();
    return false;
  };
  if (silent_) return fail([] { return std::string("the drives did not answer a setpoint"); });
  const double age = Now() - feedback_time_;
  if (!lockstep_ && age > feedback_timeout_) {
    return fail([&] { return fmt::format("no drive feedback for {:.1f} ms", age * 1e3); });
  }
  for (int i = 0; i < 6; ++i) {
    const std::uint16_t s = feedback_.status[static_cast<std::size_t>(i)];
    if ((s & (drive::kStatusFault | drive::kStatusStoActive)) != 0 ||
        feedback_.state == DriveState::kFault) {
      return fail([&] {
        return fmt::format("drive {}: {} (status 0x{:02x})", i + 1,
                           (s & drive::kStatusStoActive) ? "STO" : "fault", s);
      });
    }
  }
  if (torque_wait_ > kEnablePeriods) {
    return fail([] { return std::string("the drives did not enable"); });
  }
  // Brakes commanded (and answered): every drive must say they are engaged.
  if (last_brake_seq_ > last_torque_seq_ && feedback_.answered_sequence >= last_brake_seq_) {
    for (int i = 0; i < 6; ++i) {
      if ((feedback_.status[static_cast<std::size_t>(i)] & drive::kStatusBrakeEngaged) == 0) {
        return fail(
            [&] { return fmt::format("drive {}: brakes commanded, reported released", i + 1); });
      }
    }
  }
  return true;
}

void UdpDriveBackend::Shutdown() {
  drive::Setpoint off;  // disabled: torque off, brakes on, the watchdog disarmed
  off.sequence = ++sequence_;
  off.platform_id = platform_id_;
  off.period_ns = period_ns_;
  off.feedback_sequence = have_feedback_ ? feedback_.sequence : 0;
  socket_.SendTo(drive::EncodeSetpoint(off), drives_);  // not waited for: the plant is leaving
  ++setpoints_sent_;
}

void UdpDriveBackend::WriteStats(JsonWriter* w) const {
  w->Key("backend").Value("udp");
  w->Key("drives").BeginObject();
  w->Key("address").Value(ToString(drives_));
  w->Key("setpoints_sent").Value(static_cast<long long>(setpoints_sent_));
  w->Key("send_failures").Value(static_cast<long long>(send_failures_));
  w->Key("resends").Value(static_cast<long long>(resends_));
  w->Key("exchanges_lost").Value(static_cast<long long>(exchanges_lost_));
  w->Key("fault_resets_sent").Value(static_cast<long long>(fault_resets_sent_));
  w->Key("drive_restarts").Value(static_cast<long long>(drive_restarts_));
  w->Key("feedback").BeginObject();
  for (int i = 0; i < static_cast<int>(DatagramFault::kCount); ++i) {
    w->Key(drive::ToString(static_cast<DatagramFault>(i)))
        .Value(static_cast<long long>(counters_.by_reason[static_cast<std::size_t>(i)]));
  }
  w->EndObject();
  w->Key("setpoint_to_applied_us");
  WriteLatencyJson(w, setpoint_to_applied_us_);
  w->Key("state").Value(drive::ToString(feedback_.state));
  w->Key("status").BeginArray();
  for (const auto s : feedback_.status) w->Value(static_cast<long long>(s));
  w->EndArray();
  w->EndObject();
}

}  // namespace stewart
