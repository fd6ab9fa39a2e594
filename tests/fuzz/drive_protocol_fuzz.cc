// libFuzzer target: the drive protocol's decoders on arbitrary bytes. They must never crash or
// read out of bounds (the fuzz script builds it with AddressSanitizer and UBSan), and what they
// take must be exactly what was sent: a datagram that decodes re-encodes to the same bytes, is
// finite and carries a sequence the SequenceFilter orders consistently. A failed decode leaves
// its output untouched. Built and run by deploy/fuzz.sh drive; drive_protocol_corpus_test
// replays the kept corpus in ctest.

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <span>

#include "common/drive/drive_protocol.h"

namespace {
void Require(bool condition) {
  if (!condition) std::abort();
}

// The filter takes a sequence iff it is newer than the newest taken, and only then moves.
void CheckFilter(stewart::drive::SequenceFilter& filter, std::uint64_t sequence) {
  using stewart::drive::DatagramFault;
  const std::uint64_t before = filter.newest();
  const DatagramFault r = filter.Accept(sequence);
  if (before == 0 || sequence > before) {
    Require(r == DatagramFault::kNone && filter.newest() == sequence);
    Require(filter.Accept(sequence) == DatagramFault::kDuplicate);  // a resend never passes
  } else {
    Require(r == (sequence == before ? DatagramFault::kDuplicate : DatagramFault::kOutOfOrder));
    Require(filter.newest() == before);
  }
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace stewart::drive;
  const std::span<const std::uint8_t> bytes(data, size);
  SequenceFilter setpoints, feedbacks;
  DatagramCounters counters;

  Setpoint s;
  s.sequence = 12345;
  const DatagramFault sf = DecodeSetpoint(bytes, &s);
  counters.Count(sf);
  if (sf == DatagramFault::kNone) {
    const auto again = EncodeSetpoint(s);
    Require(size == again.size() && std::memcmp(again.data(), data, size) == 0);
    Require(s.sequence != 0 && s.value.allFinite() && (s.control & ~kControlKnownBits) == 0);
    CheckFilter(setpoints, s.sequence);
  } else {
    Require(s.sequence == 12345);
  }

  Feedback f;
  f.sequence = 12345;
  const DatagramFault ff = DecodeFeedback(bytes, &f);
  counters.Count(ff);
  Require(sf != DatagramFault::kNone || ff != DatagramFault::kNone);  // never both
  if (ff == DatagramFault::kNone) {
    const auto again = EncodeFeedback(f);
    Require(size == again.size() && std::memcmp(again.data(), data, size) == 0);
    Require(f.sequence != 0 && f.position.allFinite() && f.velocity.allFinite() &&
            f.force.allFinite());
    Require(static_cast<std::uint16_t>(f.state) <= 3);
    CheckFilter(feedbacks, f.sequence);
  } else {
    Require(f.sequence == 12345);
  }
  Require(counters.taken() + counters.refused() == 2);

  // The input's 8-byte words as one sequence stream: the filter's invariants on any order.
  SequenceFilter stream;
  for (std::size_t i = 0; i + 8 <= size && i < 512; i += 8) {
    std::uint64_t seq = 0;
    for (std::size_t k = 0; k < 8; ++k) seq |= std::uint64_t{data[i + k]} << (8 * k);
    if (seq == 0) continue;  // decode never passes sequence 0 on
    CheckFilter(stream, seq);
    if (data[i] == 0xff) {
      stream.Reset();
      Require(stream.newest() == 0);
    }
  }
  return 0;
}
