// SeqWindow (common/util/seq_window.h): each sequence number is taken once over the window,
// whatever order and how many times it comes; far behind the newest it is refused.

#include "common/util/seq_window.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <set>
#include <vector>

namespace stewart {
namespace {

TEST(SeqWindowTest, EachSeqOnceInAnyOrderAndNothingFarBehind) {
  SeqWindow w;
  EXPECT_TRUE(w.empty());
  EXPECT_TRUE(w.Insert(100));
  EXPECT_FALSE(w.Insert(100));
  EXPECT_TRUE(w.Insert(90));  // older, not seen: a history coming after the live stream
  EXPECT_FALSE(w.Insert(90));
  EXPECT_TRUE(w.Insert(101));
  EXPECT_EQ(w.newest(), 101u);
  EXPECT_TRUE(w.Insert(101 + SeqWindow::kSpan - 1));  // the window moves: 100 and 101 behind
  EXPECT_FALSE(w.Insert(100));                        // beyond the window: refused
  EXPECT_TRUE(w.Insert(102));                         // inside it still, never seen
  EXPECT_TRUE(w.Insert(1'000'000'000));               // a jump past the window clears it
  EXPECT_FALSE(w.Insert(1'000'000'000));
  EXPECT_TRUE(w.Insert(1'000'000'000 - 1));
  EXPECT_FALSE(w.Insert(102));
}

TEST(SeqWindowTest, ZeroIsASeqLikeAnyOther) {
  SeqWindow w;
  EXPECT_TRUE(w.Insert(0));
  EXPECT_FALSE(w.Insert(0));
  EXPECT_TRUE(w.Insert(1));
}

// Property: a live stream delivered twice over two readers with random interleaving, plus a
// history (the last 10 000) replayed at a random point, plus random repeats: exactly the
// distinct seqs are taken, each once.
TEST(SeqWindowTest, TwoReadersAndAReplayGiveEachSeqExactlyOnce) {
  std::mt19937_64 rng(17);
  for (int trial = 0; trial < 20; ++trial) {
    const std::uint64_t start = rng() % 1'000'000;
    const int n = 20000;
    std::vector<std::uint64_t> arrivals;
    std::size_t a = 0, b = 0;  // two readers, each in order
    const std::size_t replay_at = rng() % n;
    while (a < n || b < n) {
      if (a < n && (b >= n || rng() % 2 == 0)) {
        arrivals.push_back(start + a++);
      } else {
        arrivals.push_back(start + b++);
      }
      if (a == replay_at) {
        for (std::size_t k = a > 10000 ? a - 10000 : 0; k < a; ++k) arrivals.push_back(start + k);
      }
      if (rng() % 50 == 0) arrivals.push_back(arrivals[rng() % arrivals.size()]);
    }
    SeqWindow w;
    std::multiset<std::uint64_t> taken;
    for (const std::uint64_t s : arrivals) {
      if (w.Insert(s)) taken.insert(s);
    }
    ASSERT_EQ(taken.size(), static_cast<std::size_t>(n)) << "trial " << trial;
    ASSERT_EQ(std::set<std::uint64_t>(taken.begin(), taken.end()).size(), taken.size());
    EXPECT_EQ(*taken.begin(), start);
    EXPECT_EQ(*taken.rbegin(), start + n - 1);
  }
}

}  // namespace
}  // namespace stewart
