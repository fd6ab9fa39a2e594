// BoundedQueue between threads: every value arrives once and in order however the two sides
// are scheduled, a producer never gets more than the capacity ahead, Close drains, Cancel
// releases a producer waiting on a full queue and a consumer waiting on an empty one.

#include <algorithm>
#include <atomic>
#include <chrono>
#include <optional>
#include <random>
#include <thread>

#include <gtest/gtest.h>

#include "common/util/bounded_queue.h"

namespace stewart {
namespace {

TEST(BoundedQueueTest, EveryValueOnceInOrderNeverMoreThanTheCapacityAhead) {
  for (const std::size_t capacity : {1u, 7u, 1000u}) {
    BoundedQueue<long> q(capacity);
    constexpr long kValues = 20000;
    std::atomic<long> pushed{0}, popped{0};
    std::atomic<long> most_ahead{0};
    std::thread producer([&] {
      std::mt19937 rng(static_cast<unsigned>(capacity));
      for (long v = 0; v < kValues; ++v) {
        if (rng() % 500 == 0) std::this_thread::yield();  // jitter
        ASSERT_TRUE(q.Push(v));
        const long ahead = ++pushed - popped.load();
        long seen = most_ahead.load();
        while (ahead > seen && !most_ahead.compare_exchange_weak(seen, ahead)) {
        }
      }
      q.Close();
    });
    long expect = 0;
    std::mt19937 rng(99);
    while (const std::optional<long> v = q.Pop()) {
      ++popped;
      ASSERT_EQ(*v, expect++);
      if (rng() % 300 == 0) std::this_thread::yield();
    }
    producer.join();
    EXPECT_EQ(expect, kValues);
    // (pushed is counted after the push, popped after the pop: one each way in flight)
    EXPECT_LE(most_ahead.load(), static_cast<long>(capacity) + 1);
    EXPECT_FALSE(q.Push(1));  // closed
  }
}

TEST(BoundedQueueTest, CloseDrainsAndCancelReleasesBothSides) {
  BoundedQueue<int> q(2);
  ASSERT_TRUE(q.Push(1));
  ASSERT_TRUE(q.Push(2));
  q.Close();
  EXPECT_EQ(q.Pop(), 1);
  EXPECT_EQ(q.Pop(), 2);
  EXPECT_EQ(q.Pop(), std::nullopt);

  BoundedQueue<int> full(1);
  ASSERT_TRUE(full.Push(1));
  std::atomic<bool> returned{false}, accepted{true};
  std::thread producer([&] {
    accepted = full.Push(2);  // waits: the queue is full
    returned = true;
  });
  BoundedQueue<int> empty(1);
  std::atomic<bool> got_nothing{false};
  std::thread consumer([&] { got_nothing = !empty.Pop().has_value(); });
  full.Cancel();
  empty.Cancel();
  producer.join();
  consumer.join();
  EXPECT_TRUE(returned);
  EXPECT_FALSE(accepted);
  EXPECT_TRUE(got_nothing);
  EXPECT_EQ(full.Pop(), std::nullopt);  // what was queued is dropped
}

}  // namespace
}  // namespace stewart
