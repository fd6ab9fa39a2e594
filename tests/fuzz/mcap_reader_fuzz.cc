// libFuzzer target: the MCAP reader on arbitrary bytes. It must never crash, hang or read
// out of bounds (the fuzz script builds it with AddressSanitizer and UBSan), and what it
// reports must be consistent: the messages delivered are the ones counted, every message is
// on a channel the reader knows, and a file said to be complete is also said to be ok.
// Built and run by deploy/fuzz.sh mcap; mcap_corpus_test replays the kept corpus in ctest.

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "common/mcap/mcap_reader.h"

namespace {
void Require(bool condition) {
  if (!condition) std::abort();
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace stewart::mcap;
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  std::uint64_t delivered = 0;
  const ReadResult r = ReadMcap(bytes, [&](const Channel& ch, const Message& m) {
    ++delivered;
    Require(m.channel_id == ch.id);
  });
  Require(delivered == r.message_count);
  Require(!r.complete || r.ok);
  Require(r.last_good_offset <= size);
  // A time window never delivers more.
  ReadOptions window;
  window.start_time = 1;
  window.end_time = 1000;
  std::uint64_t windowed = 0;
  ReadMcap(
      bytes,
      [&](const Channel&, const Message& m) {
        ++windowed;
        Require(m.log_time >= 1 && m.log_time <= 1000);
      },
      window);
  Require(windowed <= delivered || !r.ok);
  return 0;
}
