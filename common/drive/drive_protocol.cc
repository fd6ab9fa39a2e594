#include "common/drive/drive_protocol.h"

#include <bit>
#include <cmath>

#include "common/mcap/crc32.h"

namespace stewart::drive {
namespace {

// Little-endian, byte by byte: the same bytes on any host.
template <typename T>
void Put(std::uint8_t* p, T v) {
  for (std::size_t i = 0; i < sizeof(T); ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
void PutF64(std::uint8_t* p, double v) { Put(p, std::bit_cast<std::uint64_t>(v)); }
void PutVector(std::uint8_t* p, const Vector6d& v) {
  for (int i = 0; i < 6; ++i) PutF64(p + 8 * i, v[i]);
}

template <typename T>
T Get(const std::uint8_t* p) {
  std::uint64_t v = 0;
  for (std::size_t i = 0; i < sizeof(T); ++i) v |= std::uint64_t{p[i]} << (8 * i);
  return static_cast<T>(v);
}
// False if any of the six is not finite; *v is filled either way.
bool GetVector(const std::uint8_t* p, Vector6d* v) {
  bool finite = true;
  for (int i = 0; i < 6; ++i) {
    (*v)[i] = std::bit_cast<double>(Get<std::uint64_t>(p + 8 * i));
    finite = finite && std::isfinite((*v)[i]);
  }
  return finite;
}

template <std::size_t N>
void PutCrc(std::array<std::uint8_t, N>& b) {
  Put(&b[N - 4], mcap::Crc32(b.data(), N - 4));
}

// Size, magic, version, kind in [min_kind, max_kind], CRC: the checks both directions share.
DatagramFault CheckFrame(std::span<const std::uint8_t> b, std::size_t size, std::uint32_t magic,
                         std::uint8_t min_kind, std::uint8_t max_kind) {
  if (b.size() != size) return DatagramFault::kSize;
  const std::uint8_t* p = b.data();
  if (Get<std::uint32_t>(p) != magic) return DatagramFault::kMagic;
  if (Get<std::uint16_t>(p + 4) != kProtocolVersion) return DatagramFault::kVersion;
  if (p[6] < min_kind || p[6] > max_kind) return DatagramFault::kKind;
  if (Get<std::uint32_t>(p + size - 4) != mcap::Crc32(p, size - 4)) return DatagramFault::kCrc;
  return DatagramFault::kNone;
}

}  // namespace

const char* ToString(DriveState state) {
  switch (state) {
    case DriveState::kDisabled:
      return "disabled";
    case DriveState::kReady:
      return "ready";
    case DriveState::kEnabled:
      return "enabled";
    case DriveState::kFault:
      return "fault";
  }
  return "unknown";
}

const char* ToString(DatagramFault fault) {
  static constexpr const char* kNames[] = {
      "taken",    "size",   "magic",     "version",      "kind", "crc",   "malformed",
      "platform", "period", "duplicate", "out_of_order", "late", "source"};
  static_assert(std::size(kNames) == static_cast<std::size_t>(DatagramFault::kCount));
  const auto i = static_cast<std::size_t>(fault);
  return i < std::size(kNames) ? kNames[i] : "unknown";
}

std::array<std::uint8_t, kSetpointSize> EncodeSetpoint(const Setpoint& s) {
  std::array<std::uint8_t, kSetpointSize> b{};
  Put(&b[0], kSetpointMagic);
  Put(&b[4], kProtocolVersion);
  b[6] = static_cast<std::uint8_t>(s.kind);
  Put(&b[8], s.platform_id);
  Put(&b[12], s.period_ns);
  Put(&b[16], s.sequence);
  Put(&b[24], s.feedback_sequence);
  Put(&b[32], s.control);
  PutVector(&b[40], s.value);
  PutCrc(b);
  return b;
}

std::array<std::uint8_t, kFeedbackSize> EncodeFeedback(const Feedback& f) {
  std::array<std::uint8_t, kFeedbackSize> b{};
  Put(&b[0], kFeedbackMagic);
  Put(&b[4], kProtocolVersion);
  b[6] = kFeedbackKind;
  Put(&b[8], f.platform_id);
  Put(&b[12], f.period_ns);
  Put(&b[16], f.sequence);
  Put(&b[24], f.answered_sequence);
  for (std::size_t i = 0; i < 6; ++i) Put(&b[32 + 2 * i], f.status[i]);
  Put(&b[44], static_cast<std::uint16_t>(f.state));
  PutVector(&b[48], f.position);
  PutVector(&b[96], f.velocity);
  PutVector(&b[144], f.force);
  PutCrc(b);
  return b;
}

DatagramFault DecodeSetpoint(std::span<const std::uint8_t> bytes, Setpoint* out) {
  const DatagramFault frame = CheckFrame(bytes, kSetpointSize, kSetpointMagic,
                                         static_cast<std::uint8_t>(SetpointKind::kForce),
                                         static_cast<std::uint8_t>(SetpointKind::kPosition));
  if (frame != DatagramFault::kNone) return frame;
  const std::uint8_t* p = bytes.data();
  Setpoint s;
  s.kind = static_cast<SetpointKind>(p[6]);
  s.platform_id = Get<std::uint32_t>(p + 8);
  s.period_ns = Get<std::uint32_t>(p + 12);
  s.sequence = Get<std::uint64_t>(p + 16);
  s.feedback_sequence = Get<std::uint64_t>(p + 24);
  s.control = Get<std::uint16_t>(p + 32);
  const bool finite = GetVector(p + 40, &s.value);
  const bool reserved_clear =
      p[7] == 0 && Get<std::uint16_t>(p + 34) == 0 && Get<std::uint32_t>(p + 36) == 0;
  if (!finite || !reserved_clear || s.sequence == 0 || (s.control & ~kControlKnownBits) != 0) {
    return DatagramFault::kMalformed;
  }
  *out = s;
  return DatagramFault::kNone;
}

DatagramFault DecodeFeedback(std::span<const std::uint8_t> bytes, Feedback* out) {
  const DatagramFault frame =
      CheckFrame(bytes, kFeedbackSize, kFeedbackMagic, kFeedbackKind, kFeedbackKind);
  if (frame != DatagramFault::kNone) return frame;
  const std::uint8_t* p = bytes.data();
  Feedback f;
  f.platform_id = Get<std::uint32_t>(p + 8);
  f.period_ns = Get<std::uint32_t>(p + 12);
  f.sequence = Get<std::uint64_t>(p + 16);
  f.answered_sequence = Get<std::uint64_t>(p + 24);
  bool status_known = true;
  for (std::size_t i = 0; i < 6; ++i) {
    f.status[i] = Get<std::uint16_t>(p + 32 + 2 * i);
    status_known = status_known && f.status[i] <= 0xff;  // bits 0..7 are StatusBits
  }
  const std::uint16_t state = Get<std::uint16_t>(p + 44);
  f.state = static_cast<DriveState>(state);
  bool finite = GetVector(p + 48, &f.position);
  finite = GetVector(p + 96, &f.velocity) && finite;
  finite = GetVector(p + 144, &f.force) && finite;
  const bool reserved_clear = p[7] == 0 && Get<std::uint16_t>(p + 46) == 0;
  if (!finite || !reserved_clear || !status_known || f.sequence == 0 ||
      state > static_cast<std::uint16_t>(DriveState::kFault)) {
    return DatagramFault::kMalformed;
  }
  *out = f;
  return DatagramFault::kNone;
}

DatagramFault SequenceFilter::Accept(std::uint64_t sequence) {
  // 0 is never a sequence (they start at 1): older than anything taken.
  if (sequence == 0 || sequence < newest_) return DatagramFault::kOutOfOrder;
  if (sequence == newest_) return DatagramFault::kDuplicate;
  newest_ = sequence;
  return DatagramFault::kNone;
}

std::uint64_t DatagramCounters::refused() const {
  std::uint64_t n = 0;
  for (std::size_t i = 1; i < by_reason.size(); ++i) n += by_reason[i];
  return n;
}

}  // namespace stewart::drive
