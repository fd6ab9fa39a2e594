#pragma once

// stewart-launch's report of a run, from the statistics files (--summary) its services wrote
// in the run's directory: DIR/summary.json holds each one's object under its name
// ({"controller": ..., "plant": ..., "cueing": ..., "recorder": ..., "drive-sim": ...}, the
// files there), and stdout gets the tracking error per axis, the plant's steps, faults and
// missed deadlines, and the samples (lost) per recorded topic.

#include <string>

#include "common/config/stewart_config.h"

namespace stewart::launch {

// Writes out_dir/summary.json and prints the summary. False when a statistics file the
// summary needs is missing or does not parse: the plant's or the recorder's, or the
// controller's unless keep_going (--keep-going: a killed controller is the test).
bool WriteRunSummary(const StewartConfig& config, const std::string& out_dir, bool keep_going);

}  // namespace stewart::launch
