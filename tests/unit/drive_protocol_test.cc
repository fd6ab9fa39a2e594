#include "common/drive/drive_protocol.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <initializer_list>
#include <iterator>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace stewart::drive {
namespace {

using Bytes = std::vector<std::uint8_t>;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The test's own readers and CRC, independent of the codec: what the header's table says.
std::uint64_t LeAt(const Bytes& b, std::size_t offset, std::size_t width) {
  std::uint64_t v = 0;
  for (std::size_t i = 0; i < width; ++i) v |= std::uint64_t{b.at(offset + i)} << (8 * i);
  return v;
}
void PutLe(Bytes& b, std::size_t offset, std::size_t width, std::uint64_t v) {
  for (std::size_t i = 0; i < width; ++i)
    b.at(offset + i) = static_cast<std::uint8_t>(v >> (8 * i));
}
double F64At(const Bytes& b, std::size_t offset) {
  return std::bit_cast<double>(LeAt(b, offset, 8));
}

// CRC-32 (IEEE 802.3), bit by bit, as the definition reads.
std::uint32_t ReferenceCrc32(const std::uint8_t* data, std::size_t size) {
  std::uint32_t crc = 0xffffffffu;
  for (std::size_t i = 0; i < size; ++i) {
    crc ^= data[i];
    for (int bit = 0; bit < 8; ++bit) crc = (crc >> 1) ^ ((crc & 1u) ? 0xedb88320u : 0u);
  }
  return ~crc;
}
// Rewrites the trailing CRC so that a modified datagram gets past the CRC check.
void Reseal(Bytes& b) { PutLe(b, b.size() - 4, 4, ReferenceCrc32(b.data(), b.size() - 4)); }

template <std::size_t N>
Bytes ToBytes(const std::array<std::uint8_t, N>& a) {
  return Bytes(a.begin(), a.end());
}

bool SameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }
::testing::AssertionResult SameBits(const Vector6d& a, const Vector6d& b, const char* what) {
  for (int i = 0; i < 6; ++i) {
    if (!SameBits(a[i], b[i])) {
      return ::testing::AssertionFailure() << what << "[" << i << "]: " << a[i] << " vs " << b[i];
    }
  }
  return ::testing::AssertionSuccess();
}

::testing::AssertionResult Same(const Setpoint& a, const Setpoint& b) {
  if (a.kind != b.kind || a.platform_id != b.platform_id || a.period_ns != b.period_ns ||
      a.sequence != b.sequence || a.feedback_sequence != b.feedback_sequence ||
      a.control != b.control) {
    return ::testing::AssertionFailure() << "setpoint header fields differ";
  }
  return SameBits(a.value, b.value, "value");
}

::testing::AssertionResult Same(const Feedback& a, const Feedback& b) {
  if (a.platform_id != b.platform_id || a.period_ns != b.period_ns || a.sequence != b.sequence ||
      a.answered_sequence != b.answered_sequence || a.status != b.status || a.state != b.state) {
    return ::testing::AssertionFailure() << "feedback header fields differ";
  }
  if (auto r = SameBits(a.position, b.position, "position"); !r) return r;
  if (auto r = SameBits(a.velocity, b.velocity, "velocity"); !r) return r;
  return SameBits(a.force, b.force, "force");
}

Setpoint SampleSetpoint() {
  Setpoint s;
  s.kind = SetpointKind::kPosition;
  s.platform_id = 0xa1b2c3d4u;
  s.period_ns = 0x0f0e0d0cu;
  s.sequence = 0x0102030405060708ull;
  s.feedback_sequence = 0x8877665544332211ull;
  s.control = kControlKnownBits;
  s.value << -0.0, std::numeric_limits<double>::denorm_min(), 1.5e308,
      std::numeric_limits<double>::lowest(), 1e-300, 0.123456789;
  return s;
}

Feedback SampleFeedback() {
  Feedback f;
  f.platform_id = 0xdeadbeefu;
  f.period_ns = 1'000'000;
  f.sequence = 0xfedcba9876543210ull;
  f.answered_sequence = 0x0badf00d12345678ull;
  f.status = {0xff, kStatusReady, kStatusEndStop, kStatusFault | kStatusStoActive, 0x5a, 0};
  f.state = DriveState::kFault;
  f.position << 0.61, -0.0, 1e308, -2.2250738585072014e-308, 4.9e-324, 0.75;
  f.velocity << -1.5, 2.5, -3.5e-9, std::numeric_limits<double>::max(), -4.9e-324, 0.0;
  f.force << 4000.0, -4000.0, 1e-320, -1e300, 12.25, -0.0;
  return f;
}

// Sentinels that no decode of the samples would produce: a failed decode must leave them.
Setpoint SentinelSetpoint() {
  Setpoint s;
  s.kind = SetpointKind::kForce;
  s.platform_id = 77;
  s.sequence = 99;
  s.value.setConstant(-7.0);
  return s;
}
Feedback SentinelFeedback() {
  Feedback f;
  f.platform_id = 77;
  f.sequence = 99;
  f.status.fill(0x11);
  f.position.setConstant(-7.0);
  return f;
}

DatagramFault DecodeS(const Bytes& b, Setpoint* out) { return DecodeSetpoint(b, out); }
DatagramFault DecodeF(const Bytes& b, Feedback* out) { return DecodeFeedback(b, out); }

// Decoding `b` fails with `fault` and leaves the output untouched.
void ExpectSetpointFault(const Bytes& b, DatagramFault fault, const std::string& what) {
  Setpoint out = SentinelSetpoint();
  EXPECT_EQ(DecodeS(b, &out), fault) << what;
  EXPECT_TRUE(Same(out, SentinelSetpoint())) << what;
}
void ExpectFeedbackFault(const Bytes& b, DatagramFault fault, const std::string& what) {
  Feedback out = SentinelFeedback();
  EXPECT_EQ(DecodeF(b, &out), fault) << what;
  EXPECT_TRUE(Same(out, SentinelFeedback())) << what;
}

// --- Round trips -------------------------------------------------------------------------

TEST(DriveProtocolTest, SetpointRoundTripsEveryField) {
  const Setpoint s = SampleSetpoint();
  const auto bytes = EncodeSetpoint(s);
  Setpoint out = SentinelSetpoint();
  ASSERT_EQ(DecodeSetpoint(bytes, &out), DatagramFault::kNone);
  EXPECT_TRUE(Same(out, s));
  EXPECT_TRUE(std::signbit(out.value[0]));  // -0.0 stays negative zero
}

TEST(DriveProtocolTest, SetpointRoundTripsBothKindsAndEveryControlWord) {
  for (SetpointKind kind : {SetpointKind::kForce, SetpointKind::kPosition}) {
    // Every combination of the four known bits.
    for (std::uint16_t subset = 0; subset < 16; ++subset) {
      Setpoint s = SampleSetpoint();
      s.kind = kind;
      s.control = 0;
      const std::uint16_t bits[] = {kControlSwitchOn, kControlEnableOperation, kControlReleaseBrake,
                                    kControlFaultReset};
      for (int i = 0; i < 4; ++i) {
        if (subset & (1u << i)) s.control = static_cast<std::uint16_t>(s.control | bits[i]);
      }
      Setpoint out;
      ASSERT_EQ(DecodeSetpoint(EncodeSetpoint(s), &out), DatagramFault::kNone) << subset;
      EXPECT_TRUE(Same(out, s)) << subset;
    }
  }
}

TEST(DriveProtocolTest, SetpointWithNothingAnsweredYetDecodes) {
  Setpoint s = SampleSetpoint();
  s.feedback_sequence = 0;  // "0: none", not malformed
  s.sequence = 1;
  Setpoint out;
  ASSERT_EQ(DecodeSetpoint(EncodeSetpoint(s), &out), DatagramFault::kNone);
  EXPECT_TRUE(Same(out, s));
}

TEST(DriveProtocolTest, FeedbackRoundTripsEveryField) {
  const Feedback f = SampleFeedback();
  Feedback out = SentinelFeedback();
  ASSERT_EQ(DecodeFeedback(EncodeFeedback(f), &out), DatagramFault::kNone);
  EXPECT_TRUE(Same(out, f));
}

TEST(DriveProtocolTest, FeedbackRoundTripsEveryStatusBitOfEveryDriveAndEveryState) {
  for (int drive = 0; drive < 6; ++drive) {
    for (int bit = 0; bit < 8; ++bit) {
      Feedback f = SampleFeedback();
      f.status.fill(0);
      f.status[static_cast<std::size_t>(drive)] = static_cast<std::uint16_t>(1u << bit);
      Feedback out;
      ASSERT_EQ(DecodeFeedback(EncodeFeedback(f), &out), DatagramFault::kNone);
      EXPECT_TRUE(Same(out, f)) << drive << " " << bit;
    }
  }
  for (DriveState state :
       {DriveState::kDisabled, DriveState::kReady, DriveState::kEnabled, DriveState::kFault}) {
    Feedback f = SampleFeedback();
    f.state = state;
    f.answered_sequence = 0;  // "0: none yet"
    Feedback out;
    ASSERT_EQ(DecodeFeedback(EncodeFeedback(f), &out), DatagramFault::kNone);
    EXPECT_TRUE(Same(out, f)) << ToString(state);
  }
}

// --- Byte layout against the header's table ------------------------------------------------

TEST(DriveProtocolTest, ReferenceCrcIsTheStandardCrc32) {
  const std::string check = "123456789";
  EXPECT_EQ(ReferenceCrc32(reinterpret_cast<const std::uint8_t*>(check.data()), check.size()),
            0xcbf43926u);
}

TEST(DriveProtocolTest, SetpointLayoutMatchesTheTable) {
  const Setpoint s = SampleSetpoint();
  const Bytes b = ToBytes(EncodeSetpoint(s));
  ASSERT_EQ(b.size(), 92u);
  EXPECT_EQ(std::string(b.begin(), b.begin() + 4), "SDSP");
  EXPECT_EQ(b[4], 1);
  EXPECT_EQ(b[5], 0);
  EXPECT_EQ(b[6], 2);  // position
  EXPECT_EQ(b[7], 0);
  EXPECT_EQ(LeAt(b, 8, 4), s.platform_id);
  EXPECT_EQ(LeAt(b, 12, 4), s.period_ns);
  const Bytes sequence_le = {0x08, 0x07, 0x06, 0x05, 0x04, 0x03, 0x02, 0x01};
  EXPECT_EQ(Bytes(b.begin() + 16, b.begin() + 24), sequence_le);
  EXPECT_EQ(LeAt(b, 24, 8), s.feedback_sequence);
  EXPECT_EQ(b[32], 0x87);
  EXPECT_EQ(b[33], 0x00);
  for (std::size_t i = 34; i < 40; ++i) EXPECT_EQ(b[i], 0) << i;
  for (std::size_t i = 0; i < 6; ++i) {
    EXPECT_TRUE(SameBits(F64At(b, 40 + 8 * i), s.value[static_cast<int>(i)])) << i;
  }
  EXPECT_EQ(LeAt(b, 88, 4), ReferenceCrc32(b.data(), 88));
  Setpoint force = s;
  force.kind = SetpointKind::kForce;
  EXPECT_EQ(EncodeSetpoint(force)[6], 1);
}

TEST(DriveProtocolTest, FeedbackLayoutMatchesTheTable) {
  const Feedback f = SampleFeedback();
  const Bytes b = ToBytes(EncodeFeedback(f));
  ASSERT_EQ(b.size(), 196u);
  EXPECT_EQ(std::string(b.begin(), b.begin() + 4), "SDFB");
  EXPECT_EQ(LeAt(b, 4, 2), 1u);
  EXPECT_EQ(b[6], 3);
  EXPECT_EQ(b[7], 0);
  EXPECT_EQ(LeAt(b, 8, 4), f.platform_id);
  EXPECT_EQ(LeAt(b, 12, 4), f.period_ns);
  EXPECT_EQ(b[16], 0x10);
  EXPECT_EQ(b[23], 0xfe);
  EXPECT_EQ(LeAt(b, 16, 8), f.sequence);
  EXPECT_EQ(LeAt(b, 24, 8), f.answered_sequence);
  for (std::size_t i = 0; i < 6; ++i) EXPECT_EQ(LeAt(b, 32 + 2 * i, 2), f.status[i]) << i;
  EXPECT_EQ(LeAt(b, 44, 2), 3u);  // kFault
  EXPECT_EQ(LeAt(b, 46, 2), 0u);
  for (std::size_t i = 0; i < 6; ++i) {
    const int k = static_cast<int>(i);
    EXPECT_TRUE(SameBits(F64At(b, 48 + 8 * i), f.position[k])) << i;
    EXPECT_TRUE(SameBits(F64At(b, 96 + 8 * i), f.velocity[k])) << i;
    EXPECT_TRUE(SameBits(F64At(b, 144 + 8 * i), f.force[k])) << i;
  }
  EXPECT_EQ(LeAt(b, 192, 4), ReferenceCrc32(b.data(), 192));
}

TEST(DriveProtocolTest, DoublesAreLittleEndianIeee754) {
  Setpoint s = SampleSetpoint();
  s.value[0] = 1.0;  // 0x3ff0000000000000
  const auto b = EncodeSetpoint(s);
  const std::uint8_t one_le[8] = {0, 0, 0, 0, 0, 0, 0xf0, 0x3f};
  EXPECT_EQ(std::memcmp(&b[40], one_le, 8), 0);
}

// --- Faults ------------------------------------------------------------------------------

TEST(DriveProtocolTest, WrongSizeIsRefused) {
  const Bytes s = ToBytes(EncodeSetpoint(SampleSetpoint()));
  const Bytes f = ToBytes(EncodeFeedback(SampleFeedback()));
  ExpectSetpointFault({}, DatagramFault::kSize, "empty");
  ExpectSetpointFault(Bytes(s.begin(), s.end() - 1), DatagramFault::kSize, "one short");
  Bytes longer = s;
  longer.push_back(0);
  ExpectSetpointFault(longer, DatagramFault::kSize, "one long");
  ExpectSetpointFault(f, DatagramFault::kSize, "a feedback");  // size is checked first
  ExpectFeedbackFault({}, DatagramFault::kSize, "empty");
  ExpectFeedbackFault(Bytes(f.begin(), f.end() - 1), DatagramFault::kSize, "one short");
  longer = f;
  longer.push_back(0);
  ExpectFeedbackFault(longer, DatagramFault::kSize, "one long");
  ExpectFeedbackFault(s, DatagramFault::kSize, "a setpoint");
}

TEST(DriveProtocolTest, WrongMagicIsRefused) {
  const Bytes s = ToBytes(EncodeSetpoint(SampleSetpoint()));
  const Bytes f = ToBytes(EncodeFeedback(SampleFeedback()));
  // The other direction's datagram at this direction's size (its head, or padded).
  ExpectSetpointFault(Bytes(f.begin(), f.begin() + 92), DatagramFault::kMagic, "feedback head");
  Bytes padded = s;
  padded.resize(196, 0);
  ExpectFeedbackFault(padded, DatagramFault::kMagic, "padded setpoint");
  // The other direction's magic, resealed; the magic byte-swapped.
  Bytes b = s;
  PutLe(b, 0, 4, kFeedbackMagic);
  Reseal(b);
  ExpectSetpointFault(b, DatagramFault::kMagic, "SDFB magic");
  b = f;
  PutLe(b, 0, 4, kSetpointMagic);
  Reseal(b);
  ExpectFeedbackFault(b, DatagramFault::kMagic, "SDSP magic");
  b = s;
  PutLe(b, 0, 4, 0x53445350);  // "PSDS": written big-endian
  Reseal(b);
  ExpectSetpointFault(b, DatagramFault::kMagic, "big-endian magic");
  ExpectSetpointFault(Bytes(92, 0), DatagramFault::kMagic, "zeros");
  ExpectFeedbackFault(Bytes(196, 0), DatagramFault::kMagic, "zeros");
}

TEST(DriveProtocolTest, OtherVersionsAreRefused) {
  for (const std::uint16_t version : std::initializer_list<std::uint16_t>{0, 2, 0x0100, 0xffff}) {
    for (bool reseal : {false, true}) {  // the version is checked before the CRC
      Bytes b = ToBytes(EncodeSetpoint(SampleSetpoint()));
      PutLe(b, 4, 2, version);
      if (reseal) Reseal(b);
      ExpectSetpointFault(b, DatagramFault::kVersion, "setpoint v" + std::to_string(version));
      b = ToBytes(EncodeFeedback(SampleFeedback()));
      PutLe(b, 4, 2, version);
      if (reseal) Reseal(b);
      ExpectFeedbackFault(b, DatagramFault::kVersion, "feedback v" + std::to_string(version));
    }
  }
}

TEST(DriveProtocolTest, UnknownKindsAreRefused) {
  for (const std::uint8_t kind : std::initializer_list<std::uint8_t>{0, 3, 4, 0x81, 0xff}) {
    Bytes b = ToBytes(EncodeSetpoint(SampleSetpoint()));
    b[6] = kind;
    Reseal(b);
    ExpectSetpointFault(b, DatagramFault::kKind, "setpoint kind " + std::to_string(kind));
  }
  for (const std::uint8_t kind : std::initializer_list<std::uint8_t>{0, 1, 2, 4, 0x83, 0xff}) {
    Bytes b = ToBytes(EncodeFeedback(SampleFeedback()));
    b[6] = kind;
    Reseal(b);
    ExpectFeedbackFault(b, DatagramFault::kKind, "feedback kind " + std::to_string(kind));
  }
}

TEST(DriveProtocolTest, FirstFaultInEnumOrderIsReported) {
  Bytes b = ToBytes(EncodeSetpoint(SampleSetpoint()));
  PutLe(b, 0, 4, 0);  // magic
  b.pop_back();       // and size
  ExpectSetpointFault(b, DatagramFault::kSize, "size before magic");
  b = ToBytes(EncodeSetpoint(SampleSetpoint()));
  PutLe(b, 0, 4, 0);
  PutLe(b, 4, 2, 9);
  ExpectSetpointFault(b, DatagramFault::kMagic, "magic before version");
  b = ToBytes(EncodeSetpoint(SampleSetpoint()));
  PutLe(b, 4, 2, 9);
  b[6] = 9;
  ExpectSetpointFault(b, DatagramFault::kVersion, "version before kind");
  b = ToBytes(EncodeSetpoint(SampleSetpoint()));
  b[6] = 9;  // and the CRC no longer matches
  ExpectSetpointFault(b, DatagramFault::kKind, "kind before CRC");
  b = ToBytes(EncodeSetpoint(SampleSetpoint()));
  PutLe(b, 40, 8, std::bit_cast<std::uint64_t>(kNaN));  // not resealed
  ExpectSetpointFault(b, DatagramFault::kCrc, "CRC before malformed");
  Bytes f = ToBytes(EncodeFeedback(SampleFeedback()));
  PutLe(f, 48, 8, std::bit_cast<std::uint64_t>(kInf));
  ExpectFeedbackFault(f, DatagramFault::kCrc, "CRC before malformed");
}

// Every single flipped bit is refused, by the check its byte belongs to: never decoded, never
// a different valid datagram.
TEST(DriveProtocolTest, EverySingleBitFlipIsRefused) {
  const auto expected = [](std::size_t byte) {
    if (byte < 4) return DatagramFault::kMagic;
    if (byte < 6) return DatagramFault::kVersion;
    if (byte == 6) return DatagramFault::kKind;  // 1 and 2 are two bits apart, as are 3 and 1/2
    return DatagramFault::kCrc;
  };
  for (SetpointKind kind : {SetpointKind::kForce, SetpointKind::kPosition}) {
    Setpoint s = SampleSetpoint();
    s.kind = kind;
    const Bytes good = ToBytes(EncodeSetpoint(s));
    for (std::size_t bit = 0; bit < 8 * good.size(); ++bit) {
      Bytes b = good;
      b[bit / 8] = static_cast<std::uint8_t>(b[bit / 8] ^ (1u << (bit % 8)));
      ExpectSetpointFault(b, expected(bit / 8), "setpoint bit " + std::to_string(bit));
    }
  }
  const Bytes good = ToBytes(EncodeFeedback(SampleFeedback()));
  for (std::size_t bit = 0; bit < 8 * good.size(); ++bit) {
    Bytes b = good;
    b[bit / 8] = static_cast<std::uint8_t>(b[bit / 8] ^ (1u << (bit % 8)));
    ExpectFeedbackFault(b, expected(bit / 8), "feedback bit " + std::to_string(bit));
  }
}

TEST(DriveProtocolTest, NonFiniteValuesAreMalformed) {
  const double signalling = std::numeric_limits<double>::signaling_NaN();
  const double bad[] = {kNaN, -kNaN, kInf, -kInf, signalling};
  for (double v : bad) {
    for (std::size_t i = 0; i < 6; ++i) {
      Bytes b = ToBytes(EncodeSetpoint(SampleSetpoint()));
      PutLe(b, 40 + 8 * i, 8, std::bit_cast<std::uint64_t>(v));
      Reseal(b);
      ExpectSetpointFault(b, DatagramFault::kMalformed, "value " + std::to_string(i));
    }
    for (std::size_t field = 0; field < 3; ++field) {
      for (std::size_t i = 0; i < 6; ++i) {
        Bytes b = ToBytes(EncodeFeedback(SampleFeedback()));
        PutLe(b, 48 + 48 * field + 8 * i, 8, std::bit_cast<std::uint64_t>(v));
        Reseal(b);
        ExpectFeedbackFault(b, DatagramFault::kMalformed,
                            "field " + std::to_string(field) + " " + std::to_string(i));
      }
    }
  }
  // Encoding does not filter: a non-finite setpoint encodes and is refused by the receiver.
  Setpoint s = SampleSetpoint();
  s.value[3] = kNaN;
  ExpectSetpointFault(ToBytes(EncodeSetpoint(s)), DatagramFault::kMalformed, "encoded NaN");
}

TEST(DriveProtocolTest, UnknownControlBitsAreMalformed) {
  for (int bit = 0; bit < 16; ++bit) {
    const auto mask = static_cast<std::uint16_t>(1u << bit);
    Setpoint s = SampleSetpoint();
    s.control = mask;
    const Bytes b = ToBytes(EncodeSetpoint(s));
    if (mask & kControlKnownBits) {
      Setpoint out;
      EXPECT_EQ(DecodeS(b, &out), DatagramFault::kNone) << bit;
    } else {
      ExpectSetpointFault(b, DatagramFault::kMalformed, "control bit " + std::to_string(bit));
    }
  }
  Setpoint s = SampleSetpoint();
  s.control = 0xffff;
  ExpectSetpointFault(ToBytes(EncodeSetpoint(s)), DatagramFault::kMalformed, "all bits");
}

TEST(DriveProtocolTest, UnknownStatusBitsAndDriveStatesAreMalformed) {
  for (std::size_t drive = 0; drive < 6; ++drive) {
    for (int bit = 8; bit < 16; ++bit) {
      Feedback f = SampleFeedback();
      f.status[drive] = static_cast<std::uint16_t>(1u << bit);
      ExpectFeedbackFault(ToBytes(EncodeFeedback(f)), DatagramFault::kMalformed,
                          "drive " + std::to_string(drive) + " bit " + std::to_string(bit));
    }
  }
  for (const std::uint16_t state : std::initializer_list<std::uint16_t>{4, 5, 0x100, 0xffff}) {
    Bytes b = ToBytes(EncodeFeedback(SampleFeedback()));
    PutLe(b, 44, 2, state);
    Reseal(b);
    ExpectFeedbackFault(b, DatagramFault::kMalformed, "state " + std::to_string(state));
  }
}

TEST(DriveProtocolTest, SequenceZeroIsMalformed) {
  Setpoint s = SampleSetpoint();
  s.sequence = 0;
  ExpectSetpointFault(ToBytes(EncodeSetpoint(s)), DatagramFault::kMalformed, "setpoint");
  Feedback f = SampleFeedback();
  f.sequence = 0;
  ExpectFeedbackFault(ToBytes(EncodeFeedback(f)), DatagramFault::kMalformed, "feedback");
}

TEST(DriveProtocolTest, ReservedBytesSetAreMalformed) {
  for (std::size_t byte : {7, 34, 35, 36, 37, 38, 39}) {
    for (const std::uint8_t v : std::initializer_list<std::uint8_t>{0x01, 0x80}) {
      Bytes b = ToBytes(EncodeSetpoint(SampleSetpoint()));
      b[byte] = v;
      Reseal(b);
      ExpectSetpointFault(b, DatagramFault::kMalformed, "setpoint byte " + std::to_string(byte));
    }
  }
  for (std::size_t byte : {7, 46, 47}) {
    for (const std::uint8_t v : std::initializer_list<std::uint8_t>{0x01, 0x80}) {
      Bytes b = ToBytes(EncodeFeedback(SampleFeedback()));
      b[byte] = v;
      Reseal(b);
      ExpectFeedbackFault(b, DatagramFault::kMalformed, "feedback byte " + std::to_string(byte));
    }
  }
}

TEST(DriveProtocolTest, DecodeDoesNotJudgePlatformOrPeriod) {
  // The receiver checks those against its own configuration; any value decodes.
  for (std::uint32_t v : {0u, 1u, 0xffffffffu}) {
    Setpoint s = SampleSetpoint();
    s.platform_id = v;
    s.period_ns = v;
    Setpoint so;
    EXPECT_EQ(DecodeSetpoint(EncodeSetpoint(s), &so), DatagramFault::kNone);
    Feedback f = SampleFeedback();
    f.platform_id = v;
    f.period_ns = v;
    Feedback fo;
    EXPECT_EQ(DecodeFeedback(EncodeFeedback(f), &fo), DatagramFault::kNone);
  }
}

// --- Sequence filter, counters, names --------------------------------------------------------

TEST(SequenceFilterTest, TakesTheFirstThenOnlyNewer) {
  SequenceFilter filter;
  EXPECT_EQ(filter.newest(), 0u);
  EXPECT_EQ(filter.Accept(1000), DatagramFault::kNone);  // the first may be any sequence
  EXPECT_EQ(filter.newest(), 1000u);
  EXPECT_EQ(filter.Accept(1001), DatagramFault::kNone);
  EXPECT_EQ(filter.Accept(1001), DatagramFault::kDuplicate);
  EXPECT_EQ(filter.newest(), 1001u);
  EXPECT_EQ(filter.Accept(1000), DatagramFault::kOutOfOrder);
  EXPECT_EQ(filter.Accept(1), DatagramFault::kOutOfOrder);
  EXPECT_EQ(filter.newest(), 1001u);                     // refused ones change nothing
  EXPECT_EQ(filter.Accept(1005), DatagramFault::kNone);  // gaps: lost datagrams
  EXPECT_EQ(filter.Accept(1003), DatagramFault::kOutOfOrder);
  EXPECT_EQ(filter.Accept(1006), DatagramFault::kNone);
  EXPECT_EQ(filter.Accept(std::numeric_limits<std::uint64_t>::max()), DatagramFault::kNone);
  EXPECT_EQ(filter.Accept(std::numeric_limits<std::uint64_t>::max()), DatagramFault::kDuplicate);
  EXPECT_EQ(filter.newest(), std::numeric_limits<std::uint64_t>::max());
}

TEST(SequenceFilterTest, ResetTakesAnySequenceAgain) {
  SequenceFilter filter;
  ASSERT_EQ(filter.Accept(50), DatagramFault::kNone);
  filter.Reset();  // e.g. the peer restarted
  EXPECT_EQ(filter.newest(), 0u);
  EXPECT_EQ(filter.Accept(3), DatagramFault::kNone);
  EXPECT_EQ(filter.newest(), 3u);
  EXPECT_EQ(filter.Accept(3), DatagramFault::kDuplicate);
}

TEST(SequenceFilterTest, SequenceZeroIsNeverTaken) {
  SequenceFilter filter;
  EXPECT_NE(filter.Accept(0), DatagramFault::kNone);
  EXPECT_EQ(filter.newest(), 0u);
  EXPECT_EQ(filter.Accept(1), DatagramFault::kNone);
  EXPECT_NE(filter.Accept(0), DatagramFault::kNone);
}

TEST(SequenceFilterTest, MatchesAReferenceOnRandomStreams) {
  std::mt19937_64 rng(7);
  SequenceFilter filter;
  std::uint64_t newest = 0;
  for (int i = 0; i < 10000; ++i) {
    const std::uint64_t seq = 1 + rng() % 200;
    const DatagramFault expected = newest == 0 || seq > newest ? DatagramFault::kNone
                                   : seq == newest             ? DatagramFault::kDuplicate
                                                               : DatagramFault::kOutOfOrder;
    ASSERT_EQ(filter.Accept(seq), expected) << i;
    if (expected == DatagramFault::kNone) newest = seq;
    ASSERT_EQ(filter.newest(), newest);
    if (rng() % 100 == 0) {
      filter.Reset();
      newest = 0;
    }
  }
}

TEST(DatagramCountersTest, CountsByReason) {
  DatagramCounters c;
  EXPECT_EQ(c.taken(), 0u);
  EXPECT_EQ(c.refused(), 0u);
  for (int i = 0; i < 5; ++i) c.Count(DatagramFault::kNone);
  c.Count(DatagramFault::kSize);
  c.Count(DatagramFault::kCrc);
  c.Count(DatagramFault::kCrc);
  c.Count(DatagramFault::kSource);  // the last reason counts too
  EXPECT_EQ(c.taken(), 5u);
  EXPECT_EQ(c.refused(), 4u);
  EXPECT_EQ(c.by_reason[static_cast<int>(DatagramFault::kCrc)], 2u);
  EXPECT_EQ(c.by_reason[static_cast<int>(DatagramFault::kSource)], 1u);
  for (int r = 1; r < static_cast<int>(DatagramFault::kCount); ++r) {
    c.Count(static_cast<DatagramFault>(r));
  }
  EXPECT_EQ(c.taken(), 5u);
  EXPECT_EQ(c.refused(), 4u + static_cast<unsigned>(DatagramFault::kCount) - 1u);
}

TEST(DriveProtocolTest, NamesAreShortAndDistinct) {
  const char* expected[] = {"taken",        "size",      "magic",    "version", "kind",
                            "crc",          "malformed", "platform", "period",  "duplicate",
                            "out_of_order", "late",      "source"};
  ASSERT_EQ(std::size(expected), static_cast<std::size_t>(DatagramFault::kCount));
  for (std::size_t i = 0; i < std::size(expected); ++i) {
    EXPECT_STREQ(ToString(static_cast<DatagramFault>(i)), expected[i]);
  }
  EXPECT_STREQ(ToString(DatagramFault::kCount), "unknown");
  EXPECT_STREQ(ToString(DriveState::kDisabled), "disabled");
  EXPECT_STREQ(ToString(DriveState::kReady), "ready");
  EXPECT_STREQ(ToString(DriveState::kEnabled), "enabled");
  EXPECT_STREQ(ToString(DriveState::kFault), "fault");
  EXPECT_STREQ(ToString(static_cast<DriveState>(4)), "unknown");
}

// --- Properties ------------------------------------------------------------------------------

// A finite double of every sort: ordinary, random bit patterns (denormals, huge), signed zeros.
double RandomFinite(std::mt19937_64& rng) {
  switch (rng() % 4) {
    case 0:
      return std::uniform_real_distribution<double>(-5000.0, 5000.0)(rng);
    case 1:
      return rng() % 2 ? 0.0 : -0.0;
    case 2:
      return std::bit_cast<double>(rng() & 0x800fffffffffffffull);  // zero or denormal
    default:
      for (;;) {
        const double v = std::bit_cast<double>(rng());
        if (std::isfinite(v)) return v;
      }
  }
}
Vector6d RandomVector(std::mt19937_64& rng) {
  Vector6d v;
  for (int i = 0; i < 6; ++i) v[i] = RandomFinite(rng);
  return v;
}
std::uint64_t RandomSequence(std::mt19937_64& rng) {
  return rng() % 2 ? 1 + rng() % 1000 : std::max<std::uint64_t>(rng(), 1);
}

// The table's validity rules, written from the header independently of the codec.
bool ValidSetpointBytes(const Bytes& b) {
  if (b.size() != 92 || LeAt(b, 0, 4) != kSetpointMagic || LeAt(b, 4, 2) != 1) return false;
  if ((b[6] != 1 && b[6] != 2) || b[7] != 0 || LeAt(b, 88, 4) != ReferenceCrc32(b.data(), 88)) {
    return false;
  }
  if (LeAt(b, 16, 8) == 0 || (LeAt(b, 32, 2) & ~std::uint64_t{0x87}) != 0) return false;
  if (LeAt(b, 34, 2) != 0 || LeAt(b, 36, 4) != 0) return false;
  for (std::size_t i = 0; i < 6; ++i) {
    if (!std::isfinite(F64At(b, 40 + 8 * i))) return false;
  }
  return true;
}
bool ValidFeedbackBytes(const Bytes& b) {
  if (b.size() != 196 || LeAt(b, 0, 4) != kFeedbackMagic || LeAt(b, 4, 2) != 1) return false;
  if (b[6] != 3 || b[7] != 0 || LeAt(b, 192, 4) != ReferenceCrc32(b.data(), 192)) return false;
  if (LeAt(b, 16, 8) == 0 || LeAt(b, 44, 2) > 3 || LeAt(b, 46, 2) != 0) return false;
  for (std::size_t i = 0; i < 6; ++i) {
    if (LeAt(b, 32 + 2 * i, 2) > 0xff) return false;
  }
  for (std::size_t i = 0; i < 18; ++i) {
    if (!std::isfinite(F64At(b, 48 + 8 * i))) return false;
  }
  return true;
}

TEST(DriveProtocolPropertyTest, RandomValidDatagramsRoundTripExactly) {
  std::mt19937_64 rng(20240611);
  for (int i = 0; i < 10000; ++i) {
    Setpoint s;
    s.kind = rng() % 2 ? SetpointKind::kForce : SetpointKind::kPosition;
    s.platform_id = static_cast<std::uint32_t>(rng());
    s.period_ns = static_cast<std::uint32_t>(rng());
    s.sequence = RandomSequence(rng);
    s.feedback_sequence = rng() % 8 ? rng() : 0;
    s.control = static_cast<std::uint16_t>(rng() & kControlKnownBits);
    s.value = RandomVector(rng);
    const Bytes sb = ToBytes(EncodeSetpoint(s));
    ASSERT_TRUE(ValidSetpointBytes(sb)) << i;
    Setpoint so;
    ASSERT_EQ(DecodeS(sb, &so), DatagramFault::kNone) << i;
    ASSERT_TRUE(Same(so, s)) << i;
    ASSERT_EQ(ToBytes(EncodeSetpoint(so)), sb) << i;

    Feedback f;
    f.platform_id = static_cast<std::uint32_t>(rng());
    f.period_ns = static_cast<std::uint32_t>(rng());
    f.sequence = RandomSequence(rng);
    f.answered_sequence = rng() % 8 ? rng() : 0;
    for (auto& st : f.status) st = static_cast<std::uint16_t>(rng() & 0xff);
    f.state = static_cast<DriveState>(rng() % 4);
    f.position = RandomVector(rng);
    f.velocity = RandomVector(rng);
    f.force = RandomVector(rng);
    const Bytes fb = ToBytes(EncodeFeedback(f));
    ASSERT_TRUE(ValidFeedbackBytes(fb)) << i;
    Feedback fo;
    ASSERT_EQ(DecodeF(fb, &fo), DatagramFault::kNone) << i;
    ASSERT_TRUE(Same(fo, f)) << i;
    ASSERT_EQ(ToBytes(EncodeFeedback(fo)), fb) << i;
  }
}

// Random byte strings (some with a plausible head) decode only if valid, and then re-encode to
// themselves.
TEST(DriveProtocolPropertyTest, RandomBytesDecodeOnlyIfValid) {
  std::mt19937_64 rng(99);
  int decoded = 0;
  for (int i = 0; i < 10000; ++i) {
    Bytes b(rng() % 301);
    for (auto& x : b) x = static_cast<std::uint8_t>(rng());
    if (rng() % 2 && b.size() >= 8) {
      PutLe(b, 0, 4, rng() % 2 ? kSetpointMagic : kFeedbackMagic);
      PutLe(b, 4, 2, 1);
      b[6] = static_cast<std::uint8_t>(1 + rng() % 3);
    }
    Setpoint so = SentinelSetpoint();
    const DatagramFault sf = DecodeS(b, &so);
    ASSERT_EQ(sf == DatagramFault::kNone, ValidSetpointBytes(b)) << i;
    if (sf == DatagramFault::kNone) {
      ASSERT_EQ(ToBytes(EncodeSetpoint(so)), b);
    }
    Feedback fo = SentinelFeedback();
    const DatagramFault ff = DecodeF(b, &fo);
    ASSERT_EQ(ff == DatagramFault::kNone, ValidFeedbackBytes(b)) << i;
    if (ff == DatagramFault::kNone) {
      ASSERT_EQ(ToBytes(EncodeFeedback(fo)), b);
    }
    decoded += sf == DatagramFault::kNone || ff == DatagramFault::kNone;
  }
  EXPECT_EQ(decoded, 0);  // a random CRC matches 1 in 2^32
}

// Valid datagrams with random bytes overwritten and the CRC resealed: the codec and the
// table's rules agree on every one, which reaches the malformed checks many times.
TEST(DriveProtocolPropertyTest, ResealedMutationsAgreeWithTheTable) {
  std::mt19937_64 rng(4242);
  int setpoints_taken = 0, feedbacks_taken = 0;
  for (int i = 0; i < 10000; ++i) {
    const bool setpoint = rng() % 2;
    Bytes b = setpoint ? ToBytes(EncodeSetpoint(SampleSetpoint()))
                       : ToBytes(EncodeFeedback(SampleFeedback()));
    const int edits = 1 + static_cast<int>(rng() % 3);
    for (int e = 0; e < edits; ++e) {
      const std::size_t at = 6 + rng() % (b.size() - 10);  // kind .. last byte before the CRC
      b[at] = static_cast<std::uint8_t>(rng() % 2 ? rng() : 0);
    }
    Reseal(b);
    if (setpoint) {
      Setpoint so = SentinelSetpoint();
      const bool valid = ValidSetpointBytes(b);
      ASSERT_EQ(DecodeS(b, &so) == DatagramFault::kNone, valid) << i;
      if (valid) {
        ASSERT_EQ(ToBytes(EncodeSetpoint(so)), b);
      } else {
        ASSERT_TRUE(Same(so, SentinelSetpoint()));
      }
      setpoints_taken += valid;
    } else {
      Feedback fo = SentinelFeedback();
      const bool valid = ValidFeedbackBytes(b);
      ASSERT_EQ(DecodeF(b, &fo) == DatagramFault::kNone, valid) << i;
      if (valid) {
        ASSERT_EQ(ToBytes(EncodeFeedback(fo)), b);
      } else {
        ASSERT_TRUE(Same(fo, SentinelFeedback()));
      }
      feedbacks_taken += valid;
    }
  }
  // Both outcomes occur often enough for the agreement to mean something.
  EXPECT_GT(setpoints_taken, 500);
  EXPECT_GT(feedbacks_taken, 500);
}

}  // namespace
}  // namespace stewart::drive
