#pragma once

// Which sequence numbers of one writer were already taken, over the last kSpan of them: a
// writer's samples that can arrive twice (two readers of its topic, a transient-local history
// sent again after a re-discovery or to a restarted reader) are kept once. A sample more than
// kSpan below the newest taken is taken for one already seen: only a replayed history is that
// far behind a live stream.
//
// Pure and allocation-free (8 KiB of bits per writer).

#include <bitset>
#include <cstdint>

namespace stewart {

class SeqWindow {
 public:
  static constexpr std::uint64_t kSpan = 65536;

  // True when `seq` is new (and now marked), false when it was taken before or is older than
  // the window.
  bool Insert(std::uint64_t seq) {
    if (!any_) {
      any_ = true;
      newest_ = seq;
      bits_.set(seq % kSpan);
      return true;
    }
    if (seq > newest_) {
      // Clear the slots the window moves over (all of them after a jump past its span).
      if (seq - newest_ >= kSpan) {
        bits_.reset();
      } else {
        for (std::uint64_t s = newest_ + 1; s <= seq; ++s) bits_.reset(s % kSpan);
      }
      newest_ = seq;
      bits_.set(seq % kSpan);
      return true;
    }
    if (newest_ - seq >= kSpan) return false;  // behind the window: a replay
    if (bits_.test(seq % kSpan)) return false;
    bits_.set(seq % kSpan);
    return true;
  }

  bool empty() const { return !any_; }
  std::uint64_t newest() const { return newest_; }

 private:
  std::bitset<kSpan> bits_;
  std::uint64_t newest_ = 0;
  bool any_ = false;
};

}  // namespace stewart
