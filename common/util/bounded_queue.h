#pragma once

// A queue of at most `capacity` values between threads: a producer that gets ahead waits
// (so a reader of a long recording holds a bounded amount however slow its consumer), the
// consumer waits for the next value until the producer closes the queue. Cancel releases both
// sides at once (a consumer that stopped early, a producer that failed).

#include <condition_variable>
#include <cstddef>
#include <deque>
#include <mutex>
#include <optional>
#include <utility>

namespace stewart {

template <typename T>
class BoundedQueue {
 public:
  explicit BoundedQueue(std::size_t capacity) : capacity_(capacity > 0 ? capacity : 1) {}

  // Waits while the queue is full; false (the value dropped) once closed or cancelled.
  bool Push(T value) {
    std::unique_lock lock(mutex_);
    not_full_.wait(lock, [this] { return values_.size() < capacity_ || closed_ || cancelled_; });
    if (closed_ || cancelled_) return false;
    values_.push_back(std::move(value));
    not_empty_.notify_one();
    return true;
  }

  // The next value; waits while the queue is empty and open. Nothing once closed and drained,
  // or cancelled.
  std::optional<T> Pop() {
    std::unique_lock lock(mutex_);
    not_empty_.wait(lock, [this] { return !values_.empty() || closed_ || cancelled_; });
    if (cancelled_ || values_.empty()) return std::nullopt;
    T value = std::move(values_.front());
    values_.pop_front();
    not_full_.notify_one();
    return value;
  }

  // No more values: Pop gives what is left, then nothing.
  void Close() {
    const std::lock_guard lock(mutex_);
    closed_ = true;
    not_empty_.notify_all();
    not_full_.notify_all();
  }

  void Cancel() {
    const std::lock_guard lock(mutex_);
    cancelled_ = true;
    values_.clear();
    not_empty_.notify_all();
    not_full_.notify_all();
  }

  std::size_t capacity() const { return capacity_; }

 private:
  const std::size_t capacity_;
  std::mutex mutex_;
  std::condition_variable not_full_, not_empty_;
  std::deque<T> values_;
  bool closed_ = false, cancelled_ = false;
};

}  // namespace stewart
