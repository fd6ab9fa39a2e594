#pragma once

// stewart-sim sweep: a robustness study of control laws over parameters (common/sim/sweep.h),
// one case per thread, streaming a JSON line and/or a CSV row per case, a markdown table,
// gnuplot figures, and a progress line on a terminal.

#include <CLI/CLI.hpp>

namespace stewart {

// Adds the `sweep` subcommand to app; the returned callable runs it after parsing.
struct SweepCommand {
  CLI::App* app = nullptr;
  int Run() const;
};
SweepCommand AddSweepCommand(CLI::App* app);

}  // namespace stewart
