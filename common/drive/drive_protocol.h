#pragma once

// The cyclic drive protocol between the plant (the actuator bridge) and the drives of the six
// legs: one UDP datagram per period each way, little-endian, fixed size, versioned, CRC-32
// protected (docs/drives.md has the byte tables and the timing). Pure: bytes in, bytes out; no
// sockets, no clock.
//
//   Setpoint (bridge -> drives), 92 bytes:
//     0  u32 magic "SDSP"        4  u16 version (1)         6  u8 kind (1 force, 2 position)
//     7  u8  0                   8  u32 platform_id        12  u32 period_ns (the bridge's)
//    16  u64 sequence (1, 2, ...: +1 per new setpoint; a resend repeats it)
//    24  u64 feedback_sequence (the newest feedback the setpoint was computed from; 0: none)
//    32  u16 control word (ControlBits)  34 u16 0  36 u32 0
//    40  f64[6] setpoint (N per leg, or m of leg length)     88  u32 CRC-32 of bytes 0..87
//   Feedback (drives -> bridge), 196 bytes:
//     0  u32 magic "SDFB"        4  u16 version (1)         6  u8 kind (3)   7 u8 0
//     8  u32 platform_id        12  u32 period_ns (the drives')
//    16  u64 sequence (1, 2, ...: +1 per drive period, lockstep: per setpoint answered)
//    24  u64 answered_sequence (the setpoint applied last; 0: none yet)
//    32  u16[6] status word per drive (StatusBits)  44 u16 drive state (DriveState)  46 u16 0
//    48  f64[6] leg position (m)   96 f64[6] leg velocity (m/s)  144 f64[6] force applied (N)
//   192  u32 CRC-32 of bytes 0..191
//
// A receiver decodes with DecodeSetpoint / DecodeFeedback (size, magic, version, kind, CRC,
// finite values: each failure a DatagramFault) and then orders what decoded with
// SequenceFilter (duplicate, out of order). Nothing that fails either is ever applied; every
// failure is counted by reason in DatagramCounters.

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "common/math/types.h"

namespace stewart::drive {

inline constexpr std::uint16_t kProtocolVersion = 1;
inline constexpr std::uint32_t kSetpointMagic = 0x50534453;  // "SDSP" as little-endian bytes
inline constexpr std::uint32_t kFeedbackMagic = 0x42464453;  // "SDFB"
inline constexpr std::size_t kSetpointSize = 92;
inline constexpr std::size_t kFeedbackSize = 196;

enum class SetpointKind : std::uint8_t { kForce = 1, kPosition = 2 };
inline constexpr std::uint8_t kFeedbackKind = 3;

// Control word bits (bridge -> drives), in the spirit of CiA 402: an explicit sequence
// switch_on, then enable_operation, then release_brake moves the drives from disabled to
// torque on; fault_reset (a rising edge) clears a latched fault or STO.
enum ControlBits : std::uint16_t {
  kControlSwitchOn = 1u << 0,
  kControlEnableOperation = 1u << 1,
  kControlReleaseBrake = 1u << 2,
  kControlFaultReset = 1u << 7,
};
inline constexpr std::uint16_t kControlKnownBits =
    kControlSwitchOn | kControlEnableOperation | kControlReleaseBrake | kControlFaultReset;

// Status word bits (per drive, drives -> bridge).
enum StatusBits : std::uint16_t {
  kStatusReady = 1u << 0,           // switched on, torque off
  kStatusEnabled = 1u << 1,         // operation enabled: torque on
  kStatusFault = 1u << 2,           // a latched fault (this drive's, or the safety chain's)
  kStatusStoActive = 1u << 3,       // Safe Torque Off: no torque possible until a fault reset
  kStatusBrakeEngaged = 1u << 4,    // the holding brake acts on the leg
  kStatusFollowingError = 1u << 5,  // position mode: |setpoint - position| beyond the limit
  kStatusOverTemperature = 1u << 6,
  kStatusEndStop = 1u << 7,  // the leg is beyond its stroke (on the mechanical stop)
};

// The drives' common state machine (all six share the safety chain).
enum class DriveState : std::uint16_t {
  kDisabled = 0,  // torque off, brakes on; a fault reset brought it here, or power-up
  kReady = 1,     // switched on, torque off, brakes on
  kEnabled = 2,   // torque on (brakes released when the control word asks)
  kFault = 3,     // STO: torque off, brakes on, latched until kControlFaultReset
};
const char* ToString(DriveState state);

struct Setpoint {
  SetpointKind kind = SetpointKind::kForce;
  std::uint32_t platform_id = 0;
  std::uint32_t period_ns = 0;
  std::uint64_t sequence = 0;
  std::uint64_t feedback_sequence = 0;
  std::uint16_t control = 0;
  Vector6d value = Vector6d::Zero();  // N (force) or m (position)
};

struct Feedback {
  std::uint32_t platform_id = 0;
  std::uint32_t period_ns = 0;
  std::uint64_t sequence = 0;
  std::uint64_t answered_sequence = 0;
  std::array<std::uint16_t, 6> status{};
  DriveState state = DriveState::kDisabled;
  Vector6d position = Vector6d::Zero();  // m
  Vector6d velocity = Vector6d::Zero();  // m/s
  Vector6d force = Vector6d::Zero();     // N, what the drives applied over their last period
};

// Why a datagram was not applied. Published in statistics by name (ToString).
enum class DatagramFault : std::uint8_t {
  kNone = 0,
  kSize = 1,         // not exactly kSetpointSize / kFeedbackSize bytes
  kMagic = 2,        // not this protocol (or the other direction's datagram)
  kVersion = 3,      // another protocol version
  kKind = 4,         // an unknown setpoint kind, or a feedback whose kind is not 3
  kCrc = 5,          // the CRC does not match
  kMalformed = 6,    // a non-finite value, unknown control or status bits, sequence 0, reserved
                     // bytes set, unknown drive state; bridge: answers a setpoint never sent
  kPlatform = 7,     // another platform's datagram
  kPeriod = 8,       // period_ns differs from the receiver's period
  kDuplicate = 9,    // the sequence already taken
  kOutOfOrder = 10,  // a sequence older than one already taken
  kLate = 11,        // torque computed from data too old (or unknown), or answering an old setpoint
  kSource = 12,      // not from the bridge the drives serve (another sender while it is live)
  kCount = 13,
};
const char* ToString(DatagramFault fault);

// Encoding never fails (the buffers have the fixed size) and checks nothing: a sender encodes
// only what it would accept itself (finite values, known bits, sequence >= 1).
std::array<std::uint8_t, kSetpointSize> EncodeSetpoint(const Setpoint& setpoint);
std::array<std::uint8_t, kFeedbackSize> EncodeFeedback(const Feedback& feedback);

// kNone and *out filled, or the first fault found (in the order of the enum: size, magic,
// version, kind, CRC, malformed) and *out untouched.
DatagramFault DecodeSetpoint(std::span<const std::uint8_t> bytes, Setpoint* out);
DatagramFault DecodeFeedback(std::span<const std::uint8_t> bytes, Feedback* out);

// Orders the sequences of one stream: the first datagram taken, then only newer ones.
class SequenceFilter {
 public:
  // kNone (and the sequence becomes the newest), kDuplicate or kOutOfOrder.
  DatagramFault Accept(std::uint64_t sequence);
  std::uint64_t newest() const { return newest_; }
  void Reset() { newest_ = 0; }

 private:
  std::uint64_t newest_ = 0;  // 0: nothing taken yet (sequences start at 1)
};

struct DatagramCounters {
  std::array<std::uint64_t, static_cast<int>(DatagramFault::kCount)> by_reason{};  // [0]: taken
  void Count(DatagramFault f) { ++by_reason[static_cast<int>(f)]; }
  std::uint64_t taken() const { return by_reason[0]; }
  std::uint64_t refused() const;  // every reason but kNone
};

}  // namespace stewart::drive
