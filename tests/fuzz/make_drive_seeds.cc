// Writes seeds for the drive protocol's fuzz corpus: valid setpoints (force and position, the
// control words of the enable sequence) and feedbacks (every drive state), and a few broken
// ones (truncated, one byte long, a flipped bit; under a valid CRC: another version, a NaN,
// a reserved byte, an unknown control bit, status bit or drive state, sequence 0).
// Usage: make_drive_seeds DIR
#include <bit>
#include <cstdint>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "common/drive/drive_protocol.h"
#include "common/mcap/crc32.h"

namespace {
using namespace stewart::drive;
using Bytes = std::vector<std::uint8_t>;

std::string dir;
void Write(const std::string& name, const Bytes& b) {
  std::ofstream(dir + "/" + name, std::ios::binary)
      .write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}
template <std::size_t N>
Bytes ToBytes(const std::array<std::uint8_t, N>& a) {
  return Bytes(a.begin(), a.end());
}
void Reseal(Bytes& b) {
  const std::uint32_t crc = stewart::mcap::Crc32(b.data(), b.size() - 4);
  for (std::size_t i = 0; i < 4; ++i)
    b[b.size() - 4 + i] = static_cast<std::uint8_t>(crc >> (8 * i));
}
}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) return 2;
  dir = argv[1];
  const std::uint16_t controls[] = {
      0, kControlSwitchOn, kControlSwitchOn | kControlEnableOperation,
      kControlSwitchOn | kControlEnableOperation | kControlReleaseBrake, kControlFaultReset};
  std::uint64_t sequence = 1;
  for (SetpointKind kind : {SetpointKind::kForce, SetpointKind::kPosition}) {
    for (std::uint16_t control : controls) {
      Setpoint s;
      s.kind = kind;
      s.platform_id = 7;
      s.period_ns = 1'000'000;
      s.sequence = sequence;
      s.feedback_sequence = sequence - 1;
      s.control = control;
      for (int i = 0; i < 6; ++i)
        s.value[i] = kind == SetpointKind::kForce ? 800.0 * i - 2000.0 : 0.6 + 0.01 * i;
      Write("setpoint_" + std::to_string(sequence), ToBytes(EncodeSetpoint(s)));
      ++sequence;
    }
  }
  for (std::uint16_t state = 0; state < 4; ++state) {
    Feedback f;
    f.platform_id = 7;
    f.period_ns = 1'000'000;
    f.sequence = 100 + state;
    f.answered_sequence = state == 0 ? 0 : sequence - 1;
    const std::uint16_t status[] = {kStatusBrakeEngaged, kStatusReady | kStatusBrakeEngaged,
                                    kStatusReady | kStatusEnabled,
                                    kStatusFault | kStatusStoActive | kStatusBrakeEngaged};
    f.status.fill(status[state]);
    f.status[5] = static_cast<std::uint16_t>(f.status[5] | kStatusEndStop | kStatusOverTemperature);
    f.state = static_cast<DriveState>(state);
    for (int i = 0; i < 6; ++i) {
      f.position[i] = 0.6 + 0.001 * i;
      f.velocity[i] = -0.01 * i;
      f.force[i] = 1500.0 + i;
    }
    Write("feedback_" + std::to_string(state), ToBytes(EncodeFeedback(f)));
  }
  // Broken ones.
  Setpoint s;
  s.sequence = 1;
  const Bytes setpoint = ToBytes(EncodeSetpoint(s));
  Feedback f;
  f.sequence = 1;
  const Bytes feedback = ToBytes(EncodeFeedback(f));
  Write("broken_setpoint_short", Bytes(setpoint.begin(), setpoint.end() - 1));
  Bytes b = feedback;
  b.push_back(0);
  Write("broken_feedback_long", b);
  b = setpoint;
  b[50] ^= 0x10;
  Write("broken_setpoint_bitflip", b);
  b = setpoint;
  const auto nan = std::bit_cast<std::uint64_t>(std::numeric_limits<double>::quiet_NaN());
  for (std::size_t i = 0; i < 8; ++i) b[40 + i] = static_cast<std::uint8_t>(nan >> (8 * i));
  Reseal(b);
  Write("broken_setpoint_nan", b);
  b = feedback;
  b[46] = 1;
  Reseal(b);
  Write("broken_feedback_reserved", b);
  b = feedback;
  b[4] = 2;
  Reseal(b);
  Write("broken_feedback_version", b);
  b = setpoint;
  b[33] = 0x01;  // control bit 8: unknown
  Reseal(b);
  Write("broken_setpoint_control", b);
  b = setpoint;
  b[16] = 0;  // sequence 0
  Reseal(b);
  Write("broken_setpoint_sequence", b);
  b = feedback;
  b[43] = 0x01;  // status bit 8 of drive 5: unknown
  Reseal(b);
  Write("broken_feedback_status", b);
  b = feedback;
  b[44] = 4;  // drive state 4: unknown
  Reseal(b);
  Write("broken_feedback_state", b);
  return 0;
}
