#pragma once

// A robustness study of any control law over any set of parameters (stewart-sim sweep):
// a grid (the Cartesian product of each parameter's values) times the laws, times
// `samples` Monte Carlo draws of the random parameters (uniform in [lo, hi], from one seed,
// drawn before anything runs, so the cases do not depend on the thread count). Each case is
// the base config with its values applied, run by RunScenario on its own copy: one case per
// thread, no shared mutable state; the rows come back in case order.
//
// Pure: no files, no clocks (the threads only compute).

#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "common/config/stewart_config.h"
#include "common/sim/closed_loop.h"

namespace stewart {

// A sweepable parameter: its name (as --grid/--random take it), unit, what it sets.
struct SweepParameter {
  const char* name;
  const char* unit;
  const char* meaning;
  bool integer;
  void (*apply)(StewartConfig* config, double value);
  double integer_max = 0.0;  // integer parameters: values in [0, integer_max]
};

// Every parameter a sweep can vary.
const std::vector<SweepParameter>& SweepParameters();
// nullptr when no parameter has that name.
const SweepParameter* FindSweepParameter(std::string_view name);

struct SweepGridAxis {
  std::string name;
  std::vector<double> values;
};

struct SweepRandomAxis {
  std::string name;
  double lo = 0.0;
  double hi = 0.0;
};

// "name=v1,v2,..." or "name=lo:hi:n" (n ≥ 2 evenly spaced values, both ends included).
// Throws std::invalid_argument naming the text and the problem.
SweepGridAxis ParseSweepGridAxis(std::string_view text);
// "name=lo:hi" (lo ≤ hi). Throws std::invalid_argument.
SweepRandomAxis ParseSweepRandomAxis(std::string_view text);

struct SweepSpec {
  std::vector<ControlLaw> laws;  // empty: the base config's law
  std::vector<SweepGridAxis> grid;
  std::vector<SweepRandomAxis> random;
  int samples = 1;  // Monte Carlo draws per grid point and law (with random axes)
  std::uint64_t seed = 1;
};

struct SweepCase {
  std::int64_t index = 0;
  ControlLaw law = ControlLaw::kPaper;
  std::vector<std::pair<std::string, double>> values;  // grid values, then random draws
};

// The cases in order: law outermost, then the grid (first axis slowest), then the samples.
// Throws std::invalid_argument for an unknown parameter, a repeated one, an integer
// parameter given a fraction or a value outside [0, integer_max], samples < 1 (or > 1 without
// random axes), or more than 10⁷ cases.
std::vector<SweepCase> MakeSweepCases(const SweepSpec& spec, ControlLaw base_law);

// The base config with the case's law and values; ValidateConfig'd (throws ConfigError
// naming the case).
StewartConfig ApplySweepCase(const StewartConfig& base, const SweepCase& sweep_case);

struct SweepRow {
  SweepCase sweep_case;
  ScenarioConfig config;  // the case's scenario
  ScenarioResult result;  // a case whose run threw has ok = false and the message as failure
};

// ApplySweepCase on every case, so a bad value stops a sweep before anything runs.
void ValidateSweepCases(const StewartConfig& base, const std::vector<SweepCase>& cases);

// Runs every case on `threads` worker threads (>= 1), each building its case's scenario from
// `base` (ApplySweepCase, MakeScenarioConfig) and running it; on_row is called from the
// calling thread, in case order, as rows complete. If on_row throws, the workers stop taking
// cases and are joined before the exception propagates.
void RunSweep(const StewartConfig& base, const std::vector<SweepCase>& cases, int threads,
              const std::function<void(const SweepRow&)>& on_row);

// One JSON object per row (a line of JSON Lines): the case, the law, its values, and the
// JSON summary's metrics (rms_error, max_error per axis, peak_leg_force,
// force_total_variation_per_s, saturated_steps, ...).
std::string FormatSweepRowJson(const SweepRow& row);
// CSV: a header naming the swept parameters, then one line per row.
std::string SweepCsvHeader(const SweepCase& first);
std::string FormatSweepRowCsv(const SweepRow& row);

}  // namespace stewart
