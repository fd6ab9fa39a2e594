#pragma once

// What the recorder counts (stewart-recorder --summary: its statistics file) and the
// bookkeeping behind the per-topic counts: which samples it writes (not those the set's
// earlier files hold, not a second copy of one taken already) and, of those written, the
// gaps, duplicates and restarts in each writer's sequence numbers. Pure: no DDS, no files.

#include <cstdint>
#include <map>
#include <string>
#include <utility>

#include "common/util/seq_window.h"
#include "common/util/sequence_tracker.h"

namespace stewart {

struct TopicRecordStats {
  long long samples = 0;
  long long lost = 0;              // gaps in the publishers' sequence numbers
  long long duplicates = 0;        // a sequence number seen before (lockstep re-publishes)
  long long restarts = 0;          // the sequence went back by 64 or more (a publisher restarted)
  long long already_recorded = 0;  // in the set's earlier files: not recorded again (restart)
  long long second_copies = 0;     // taken once already in this run (two readers, a re-discovery)
};

struct RecorderRunStats {
  std::map<std::string, TopicRecordStats> topics;
  long long messages = 0;
  long long writers_seen = 0;  // writers of stewart_ topics discovered (dds_writer records)
  unsigned long long bytes = 0;
  int files = 0;            // files of the set written by this run (rotation)
  long long unwritten = 0;  // messages taken that are in no file (the disk failed)
  std::string last_file;
  std::string error;  // why the recording stopped early ("" : it did not)
};

// Whether to write sample `seq` of a writer: not when the set's earlier files hold it
// (seq <= recorded_up_to, counted as already_recorded; recorded_up_to < 0: they hold nothing
// of it), nor when this run took it already (`seen` says so, counted as second_copies;
// nullptr: a volatile writer, whose every sample is kept). A sample written is marked seen.
bool ShouldRecord(std::uint64_t seq, std::int64_t recorded_up_to, SeqWindow* seen,
                  TopicRecordStats* stats);

// The sequence accounting of one topic's written samples, per writer (its channel) and
// platform id (each writer numbers its own samples: hot-standby controllers, two hosts), into
// the topic's samples, lost, duplicates and restarts.
class TopicSequenceCounter {
 public:
  explicit TopicSequenceCounter(TopicRecordStats* stats) : stats_(stats) {}
  void Add(std::uint16_t channel, std::uint32_t platform_id, std::uint64_t seq);

 private:
  TopicRecordStats* stats_;
  std::map<std::pair<std::uint16_t, std::uint32_t>, SequenceTracker> trackers_;
};

// The statistics file: the totals and, per topic, the counts (JSON, one line).
std::string FormatRecorderStatsJson(const RecorderRunStats& stats);

}  // namespace stewart
