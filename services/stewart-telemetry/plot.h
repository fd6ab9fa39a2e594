#pragma once

// PNG figures of a recorded run, drawn by gnuplot (Debian's gnuplot-nox) from the joined
// table: reference and actual x, y, z; tracking errors; leg lengths; leg forces; sliding
// variables; every figure with the mode changes and faults marked, titled, axes in SI units.

#include <string>
#include <vector>

#include "common/telemetry/analysis.h"

namespace stewart::telemetry {

// From the joined table already written to DIR/<prefix>.csv (JoinedCsvWriter, the whole run:
// plot streams the recording into it), its rows from t_first to t_last (s). window_start (s of
// platform time): a second tracking-error figure from there on. Writes DIR/<prefix>.gp and the
// PNGs, and runs gnuplot. Returns the PNG paths; throws std::runtime_error when gnuplot is
// missing or fails.
std::vector<std::string> PlotJoinedCsv(const std::vector<ModeChange>& modes, const std::string& dir,
                                       const std::string& prefix, const std::string& title,
                                       double window_start, double t_first, double t_last);

}  // namespace stewart::telemetry
