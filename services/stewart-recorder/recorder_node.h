#pragma once

// The telemetry recorder node: every topic of the domain, every platform id, to MCAP files of
// protobuf messages (a set: common/mcap/file_set.h).
//
// Topics in: all eight service topics, reliable with keep-all history (the recorder must see
// every sample): the reference, state, command and status as their telemetry batches
// (<topic>_telemetry, common/dds/telemetry.h, transient-local: a restarted recorder is sent
// what it missed), the others directly. Out: nothing (the file).
//
// Each sample becomes one MCAP Message on the channel named after its DDS topic; log_time is
// when the recorder took it (wall clock, ns), publish_time when it was published (the DDS
// source timestamp; for samples from a batch their stamp_ns). Samples lost on the way are
// counted from the gaps in each (topic, platform_id) sequence. The file is
// flushed every flush_interval, so a killed recorder leaves everything up to the last flush.
// The files rotate at recorder.max_file_bytes / max_file_seconds (common/mcap/file_set.h); a
// restarted recorder continues the set's numbering. A failed disk ends the recording: exit 4.

#include <map>
#include <string>

#include "common/config/stewart_config.h"
#include "common/service/service.h"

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

// wait_for_controllers > 0 (stewart-launch starts the recorder after the controllers and the
// cueing): the recorder reports ready (--ready-fd) only once its readers have matched the
// cueing's reference batches and that many controllers' command and status batches, or after
// service.startup_timeout; so that a lockstep run's first samples are not published before the
// recorder hears them (with DDS Security each match waits for a handshake).
int RunRecorder(const StewartConfig& config, const std::string& path, StopSignal* stop,
                RecorderRunStats* stats, int wait_for_controllers = 0);

// The statistics file (stewart-recorder --summary): the totals and, per topic, the counts.
std::string FormatRecorderStatsJson(const RecorderRunStats& stats);

}  // namespace stewart
