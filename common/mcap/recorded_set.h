#pragma once

// What the files of a recording set (file_set.h) already hold, for a recorder that continues
// the set: a restarted recorder is sent the writers' history (transient-local telemetry, the
// platform mode's last sample), part of which its predecessor recorded, and skips that part.
// Per channel (its topic and metadata, which name the writer) the highest Message sequence
// recorded (the recorder's sequence is the sample's seq, below 2^32).

#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace stewart::mcap {

struct RecordedSet {
  using ChannelKey = std::pair<std::string, std::map<std::string, std::string>>;
  struct File {
    std::string path;
    std::uint64_t messages = 0;
    bool ok = true;     // read to its end without a fault (it may be truncated)
    std::string error;  // the fault
  };

  std::map<ChannelKey, std::int64_t> highest;  // (topic, metadata) -> highest sequence
  std::vector<File> files;                     // the files read, newest first

  // The highest sequence recorded on `topic` by a channel whose metadata holds every entry of
  // `metadata` (others it may have too); -1 when there is none. When several channels match,
  // the last in key order.
  std::int64_t HighestSequence(const std::string& topic,
                               const std::map<std::string, std::string>& metadata) const;
};

// Reads `base`'s set from its newest file back until the files read cover `catch_up_ns` of
// log time before the newest message (a writer missing from the last file may be in the one
// before), or all of them. An unreadable or damaged file adds what it holds up to the fault.
RecordedSet ScanRecordedSet(const std::string& base, std::uint64_t catch_up_ns);

}  // namespace stewart::mcap
