#pragma once

// The plant's controlled stop (IEC 60204-1 stop category 1), as the node runs it once per
// period: the first stop request (a signal, the end of a real-time run) parks the platform on
// the local law (the node asks the safety supervisor); once parked and braked the stop is done;
// a second request, or the park not done within `allowed` seconds, sets the brakes at once.
// Pure: the node passes its monotonic time, the requests so far and whether it is parked.

namespace stewart {

class StopSequence {
 public:
  enum class State { kRunning, kParking, kDone };

  // allowed: s from the first request to parked and braked before the brakes are set anyway.
  explicit StopSequence(double allowed) : allowed_(allowed) {}

  // True once, when the stop begins (requests > 0 or the run's end): the node then asks the
  // supervisor to park.
  bool Begin(double now, int requests, bool end_of_run) {
    if (state_ != State::kRunning || (requests == 0 && !end_of_run)) return false;
    state_ = State::kParking;
    started_ = now;
    return true;
  }

  // While parking: done when parked; true (set the brakes now) on a second request or when the
  // park has taken longer than allowed.
  bool BrakeNow(double now, int requests, bool parked) {
    if (state_ != State::kParking) return false;
    if (parked) {
      park_time_ = now - started_;
      state_ = State::kDone;
      return false;
    }
    if (requests > 1 || now - started_ > allowed_) {
      state_ = State::kDone;
      immediate_ = true;
      return true;
    }
    return false;
  }

  State state() const { return state_; }
  // s from the stop's beginning to parked and braked; −1 before, or when the brakes were set.
  double park_time() const { return park_time_; }
  bool immediate() const { return immediate_; }

 private:
  double allowed_;
  State state_ = State::kRunning;
  double started_ = 0.0;
  double park_time_ = -1.0;
  bool immediate_ = false;
};

}  // namespace stewart
