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

#include <string>

#include "common/config/stewart_config.h"
#include "common/service/service.h"
#include "common/util/recorder_stats.h"  // RecorderRunStats, FormatRecorderStatsJson

namespace stewart {

// wait_for_controllers > 0 (stewart-launch starts the recorder after the controllers and the
// cueing): the recorder reports ready (--ready-fd) only once its readers have matched the
// cueing's reference batches and that many controllers' command and status batches, or after
// service.startup_timeout; so that a lockstep run's first samples are not published before the
// recorder hears them (with DDS Security each match waits for a handshake).
int RunRecorder(const StewartConfig& config, const std::string& path, StopSignal* stop,
                RecorderRunStats* stats, int wait_for_controllers = 0);

}  // namespace stewart
