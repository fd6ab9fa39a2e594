#include "common/util/writer_binding.h"

#include <random>
#include <set>

#include <gtest/gtest.h>

namespace stewart {
namespace {

using Verdict = WriterBinding::Verdict;

TEST(WriterBindingTest, BindsTheFirstWriterAndRefusesOthersWhileItIsMatched) {
  WriterBinding b;
  const auto matched = [](std::uint64_t) { return true; };
  EXPECT_EQ(b.AdmitOrRebind(7, matched), Verdict::kAdmitted);
  EXPECT_EQ(b.bound(), 7u);
  EXPECT_EQ(b.AdmitOrRebind(9, matched), Verdict::kRefused);
  EXPECT_EQ(b.AdmitOrRebind(7, matched), Verdict::kAdmitted);
  EXPECT_EQ(b.refused(), 1u);
  EXPECT_EQ(b.rebinds(), 0u);
}

TEST(WriterBindingTest, RebindsOnlyWhenTheBoundWriterHasLeft) {
  WriterBinding b;
  std::set<std::uint64_t> on_domain{7, 9};
  const auto matched = [&](std::uint64_t w) { return on_domain.count(w) > 0; };
  ASSERT_EQ(b.AdmitOrRebind(7, matched), Verdict::kAdmitted);
  on_domain.erase(7);
  EXPECT_EQ(b.AdmitOrRebind(9, matched), Verdict::kRebound);
  EXPECT_EQ(b.bound(), 9u);
  EXPECT_EQ(b.refused(), 0u);  // a rebind is not a refusal
  EXPECT_EQ(b.rebinds(), 1u);
  EXPECT_EQ(b.AdmitOrRebind(7, matched), Verdict::kRefused);  // a stale sample of the old one
}

// Random interleavings of writers joining and leaving: every admitted sample is the bound
// writer's, the bound writer changes only when it has left, and refusals + admissions count
// every sample.
TEST(WriterBindingTest, RandomInterleavingsNeverAdmitTwoLiveWriters) {
  std::mt19937 rng(5);
  for (int trial = 0; trial < 200; ++trial) {
    WriterBinding b;
    std::set<std::uint64_t> on_domain;
    const auto matched = [&](std::uint64_t w) { return on_domain.count(w) > 0; };
    std::uint64_t admitted = 0, refused = 0;
    for (int step = 0; step < 500; ++step) {
      const std::uint64_t w = 1 + rng() % 4;
      if (rng() % 10 == 0) {
        on_domain.erase(w);
        continue;
      }
      on_domain.insert(w);
      const std::uint64_t before = b.bound();
      const bool before_live = before != 0 && matched(before);
      const Verdict v = b.AdmitOrRebind(w, matched);
      if (v == Verdict::kRefused) {
        ++refused;
        EXPECT_TRUE(before_live);
        EXPECT_EQ(b.bound(), before);
      } else {
        ++admitted;
        EXPECT_EQ(b.bound(), w);
        if (before != 0 && before != w) {
          EXPECT_FALSE(before_live);
        }
      }
    }
    EXPECT_EQ(b.refused(), refused);
    EXPECT_GT(admitted, 0u);
  }
}

}  // namespace
}  // namespace stewart
