#pragma once

// stewart-telemetry compare in bounded memory: each recording is read on a thread of its own,
// its joined rows of the platform compared (common/telemetry/analysis.h CompareRowStreams) as
// they come through a bounded queue, and both runs analysed in the same pass.

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "common/telemetry/analysis.h"
#include "common/telemetry/recording.h"

namespace stewart::telemetry {

struct StreamedComparison {
  bool loaded = false;  // both read (the loader said why not)
  // The platform compared: the one asked for, else that of A's first state (none: A has none).
  std::optional<std::uint32_t> platform_id;
  RunComparison comparison;
  std::optional<PlatformAnalysis> a, b;    // of that platform, when the run has its samples
  std::vector<std::uint32_t> platforms_a;  // those with samples in A
};

// Reads one recording (a file, a set or a directory), its loop samples into the sink; false
// when it cannot (having said why).
using RecordingLoader =
    std::function<bool(const std::vector<std::string>& paths, Recording* rec, SampleSink* sink)>;

// platform < 0: A's first state's. Both analyses use A's tracking window (metrics_start of A's
// config, from window_start_of). rec_a / rec_b get what the loads leave (modes, metadata, ...).
StreamedComparison CompareRecordings(
    const std::string& a, const std::string& b, long long platform,
    const std::function<double(const std::string&)>& window_start_of, const RecordingLoader& load,
    Recording* rec_a, Recording* rec_b);

}  // namespace stewart::telemetry
