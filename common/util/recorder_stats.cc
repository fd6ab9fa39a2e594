#include "common/util/recorder_stats.h"

#include "common/util/json_writer.h"

namespace stewart {

bool ShouldRecord(std::uint64_t seq, std::int64_t recorded_up_to, SeqWindow* seen,
                  TopicRecordStats* stats) {
  if (recorded_up_to >= 0 && seq <= static_cast<std::uint64_t>(recorded_up_to)) {
    ++stats->already_recorded;
    return false;
  }
  if (seen != nullptr && !seen->Insert(seq)) {
    ++stats->second_copies;
    return false;
  }
  return true;
}

void TopicSequenceCounter::Add(std::uint16_t channel, std::uint32_t platform_id,
                               std::uint64_t seq) {
  SequenceTracker& t = trackers_[{channel, platform_id}];
  const SequenceCounts before = t.counts();
  t.Add(seq);
  const SequenceCounts& after = t.counts();
  ++stats_->samples;
  stats_->lost += after.lost - before.lost;
  stats_->duplicates += after.duplicates - before.duplicates;
  stats_->restarts += after.restarts - before.restarts;
}

std::string FormatRecorderStatsJson(const RecorderRunStats& stats) {
  JsonWriter w;
  w.BeginObject().Key("messages").Value(stats.messages);
  w.Key("bytes").Value(static_cast<long long>(stats.bytes));
  w.Key("files").Value(stats.files).Key("last_file").Value(stats.last_file);
  w.Key("unwritten").Value(stats.unwritten).Key("error").Value(stats.error);
  w.Key("writers_seen").Value(stats.writers_seen).Key("topics").BeginObject();
  for (const auto& [name, t] : stats.topics) {
    w.Key(name).BeginObject().Key("samples").Value(t.samples).Key("lost").Value(t.lost);
    w.Key("duplicates").Value(t.duplicates).Key("restarts").Value(t.restarts);
    w.Key("already_recorded").Value(t.already_recorded);
    w.Key("second_copies").Value(t.second_copies).EndObject();
  }
  w.EndObject().EndObject();
  return w.str();
}

}  // namespace stewart
