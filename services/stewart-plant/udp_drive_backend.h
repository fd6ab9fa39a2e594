#pragma once

// The actuator backend over the cyclic drive protocol (common/drive/drive_protocol.h,
// docs/drives.md): each period one force setpoint to the drives, their feedback (encoders,
// status words) back.
//
// Control word: the brakes -> switch on only (drives ready, torque off, brakes on); a force ->
// switch on + enable operation + release brake, from disabled drives after a switch-on alone (a
// drive takes one step of the sequence per datagram). While the supervisor asks for it (a RESET
// of a drive fault) fault-reset edges until the drives leave their fault state. Shutdown sends
// a disable (the watchdog disarmed: a clean exit leaves no STO behind). Feedback answering a
// setpoint never sent is malformed; lower feedback sequences answering newer setpoints are a
// restart of the drives (their count taken afresh).
//
// Lockstep: Apply waits for the feedback that answers the setpoint (resending it every 50 ms;
// the drives answer a resend without stepping again) up to lockstep_timeout. Real time: Apply
// only sends; ReadLegs takes the newest feedback that arrived. Healthy() is false when the
// feedback is older than feedback_timeout, when a drive reports a fault or STO, or when the
// drives do not enable within 20 periods of a torque request, or when the brakes were commanded
// and a drive reports them released.

#include <array>
#include <cstdint>
#include <string>

#include "common/config/stewart_config.h"
#include "common/drive/drive_protocol.h"
#include "common/service/udp_socket.h"
#include "common/util/latency_histogram.h"
#include "services/stewart-plant/actuator_backend.h"

namespace stewart {

class UdpDriveBackend final : public ActuatorBackend {
 public:
  // Binds drives.bridge_address and waits up to startup_timeout for the drives' first
  // feedback; throws std::runtime_error when they do not answer.
  UdpDriveBackend(const StewartConfig& config, bool lockstep);
  ~UdpDriveBackend() override;

  LegMeasurement ReadLegs() override;
  void Apply(const Vector6d& leg_forces, bool brakes, double dt) override;
  double LegForceLimit() const override { return force_limit_; }
  bool Healthy(std::string* problem) const override;
  // For the next Apply only: the supervisor asks again every period it wants it.
  void AcknowledgeFaults() override { acknowledge_ = true; }
  void Shutdown() override;
  void WriteStats(JsonWriter* w) const override;

 private:
  // Sends the setpoint `sp` (a new sequence number); lockstep: and waits for its answer.
  void Exchange(drive::Setpoint sp);
  // Takes every datagram waiting (or, with wait_ms > 0, waits for the answer to `answer_to`).
  // True when the answer to `answer_to` (0: any new feedback) arrived.
  bool Drain(int wait_ms, std::uint64_t answer_to);
  void OnFeedback(const drive::Feedback& fb);
  double Now() const;

  UdpSocket socket_;
  sockaddr_in drives_{};
  bool lockstep_;
  std::uint32_t platform_id_;
  std::uint32_t period_ns_;
  double dt_;
  double force_limit_;
  double feedback_timeout_;
  double lockstep_timeout_;
  std::uint64_t late_window_;  // real time: feedback answering a setpoint this far back is late

  drive::Feedback feedback_;  // the newest taken
  bool have_feedback_ = false;
  double feedback_time_ = 0.0;  // s, monotonic, when it arrived
  drive::SequenceFilter feedback_order_;
  drive::DatagramCounters counters_;
  std::uint64_t sequence_ = 0;    // the newest setpoint sent
  std::int64_t torque_wait_ = 0;  // periods torque was asked for without the drives enabled
  bool acknowledge_ = false;
  bool reset_edge_ = false;
  bool silent_ = false;  // lockstep: an exchange got no answer
  std::uint64_t setpoints_sent_ = 0, send_failures_ = 0, resends_ = 0, exchanges_lost_ = 0;
  std::uint64_t fault_resets_sent_ = 0, drive_restarts_ = 0;
  std::uint64_t last_torque_seq_ = 0, last_brake_seq_ = 0;  // the newest sent of each kind
  // Real time: setpoint sent -> the first feedback saying the drives took it (their next
  // period applies it, then they answer): send times by sequence % kRing.
  static constexpr std::size_t kRing = 64;
  std::array<double, kRing> sent_at_{};
  std::uint64_t confirmed_ = 0;  // the newest sequence whose latency was taken
  LatencyHistogram setpoint_to_applied_us_;
  drive::DriveState logged_state_ = drive::DriveState::kDisabled;
  std::uint16_t logged_status_ = 0;
};

}  // namespace stewart
