#pragma once

// How often the plant publishes the safety supervisor's refusals (SafetyEvent): at most one
// per `interval` for each (kind, reason, writer), the first of each logged, so that a flood
// from a foreign or misbehaving writer costs a bounded number of events and log lines. The
// most recent 64 such keys are kept (a new one pushes out the oldest). Pure: the node passes
// its monotonic time.

#include <cstdint>
#include <vector>

#include "common/plant/safety_supervisor.h"

namespace stewart {

class EventThrottle {
 public:
  struct Verdict {
    bool publish = false;
    bool first = false;  // the first of its key: log it
  };

  explicit EventThrottle(std::int64_t interval_ns) : interval_ns_(interval_ns) {}

  Verdict Admit(const SupervisorEvent& e, std::int64_t now_ns) {
    Key* key = Find(e);
    if (key == nullptr) {
      if (keys_.size() >= kKeys) keys_.erase(keys_.begin());
      keys_.push_back(Key{e.kind, e.reason, e.writer, now_ns});
      return {true, true};
    }
    if (now_ns - key->last_ns < interval_ns_) return {false, false};
    key->last_ns = now_ns;
    return {true, false};
  }

 private:
  static constexpr std::size_t kKeys = 64;
  struct Key {
    SupervisorEvent::Kind kind;
    std::uint8_t reason;
    WriterId writer;
    std::int64_t last_ns;
  };
  Key* Find(const SupervisorEvent& e) {
    for (Key& k : keys_) {
      if (k.kind == e.kind && k.reason == e.reason && k.writer == e.writer) return &k;
    }
    return nullptr;
  }

  std::int64_t interval_ns_;
  std::vector<Key> keys_;
};

}  // namespace stewart
