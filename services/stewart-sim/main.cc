// stewart-sim: the paper's experiment (Litim & Omari 2014, section IV) in one process;
// `stewart-sim sweep` runs many such cases as a robustness study (sweep.h).
// Reads the shared TOML config, applies command-line overrides, runs the closed loop of
// common/sim, and writes a CSV time series and a JSON summary.

#include <cstdio>
#include <memory>
#include <string>

#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include "common/config/stewart_config.h"
#include "common/sim/closed_loop.h"
#include "common/sim/summary_json.h"
#include "services/stewart-sim/sweep.h"

namespace {

using stewart::Vector6d;

struct FileCloser {
  void operator()(std::FILE* f) const { std::fclose(f); }
};
using FilePtr = std::unique_ptr<std::FILE, FileCloser>;

FilePtr OpenOutput(const std::string& path) {
  FilePtr f(std::fopen(path.c_str(), "w"));
  if (!f) throw std::runtime_error(path + ": cannot open for writing");
  return f;
}

void WriteCsvHeader(std::FILE* f) {
  std::fputs("t", f);
  const char* axes[] = {"x", "y", "z", "roll", "pitch", "yaw"};
  for (const char* group : {"ref", "pose", "e", "s"}) {
    for (const char* a : axes) std::fprintf(f, ",%s_%s", group, a);
  }
  for (const char* group : {"leg_length", "leg_force"}) {
    for (int i = 0; i < 6; ++i) std::fprintf(f, ",%s_%d", group, i);
  }
  std::fputc('\n', f);
}

void WriteCsvRow(std::FILE* f, const stewart::SimSample& s) {
  std::fprintf(f, "%.6f", s.t);
  for (const Vector6d* v : {&s.reference.pose, &s.sensed.pose, &s.control.error, &s.control.sliding,
                            &s.sensed.legs.length, &s.applied_forces}) {
    for (int i = 0; i < 6; ++i) std::fprintf(f, ",%.10g", (*v)[i]);
  }
  std::fputc('\n', f);
}

int Run(int argc, char** argv) {
  CLI::App app{
      "stewart-sim: the paper's sliding-mode tracking experiment on a simulated 6-3 "
      "Gough-Stewart platform, in one process"};
  app.set_version_flag("--version", std::string("stewart-sim ") + STEWART_VERSION);
  std::string config_path, csv_path, json_path, switching, law;
  double duration = -1.0, metrics_start = -1.0, omega = -1.0, mass_scale = -1.0,
         inertia_scale = -1.0;
  bool quiet = false;
  app.add_option("--config", config_path, "TOML config file (defaults: paper Table I)")
      ->check(CLI::ExistingFile);
  app.add_option("--duration", duration, "simulated time (s)")->check(CLI::PositiveNumber);
  app.add_option("--metrics-start", metrics_start, "start of the tracking-metrics window (s)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--omega", omega, "reference angular frequency (rad/s)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--mass-scale", mass_scale, "plant's true mass over the controller's model")
      ->check(CLI::PositiveNumber);
  app.add_option("--inertia-scale", inertia_scale,
                 "plant's true inertia over the controller's model")
      ->check(CLI::PositiveNumber);
  app.add_option("--switching", switching, "switching function")
      ->check(CLI::IsMember({"sign", "sat", "smooth"}));
  app.add_option("--law", law, "control law (docs/control.md)")
      ->check(
          CLI::IsMember({"paper", "integral", "super_twisting", "adaptive", "computed_torque"}));
  app.add_option("--csv", csv_path, "write the time series to this CSV file");
  app.add_option("--json", json_path, "write the JSON summary to this file ('-' for stdout)");
  app.add_flag("--quiet", quiet, "log warnings and errors only");
  const stewart::SweepCommand sweep = stewart::AddSweepCommand(&app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  if (*sweep.app) {
    for (const CLI::Option* opt : app.get_options()) {
      if (opt->count() > 0) {
        spdlog::error("{} is an option of the single run; give a sweep's options after 'sweep'",
                      opt->get_name());
        return 2;
      }
    }
    return sweep.Run();
  }
  if (quiet) spdlog::set_level(spdlog::level::warn);

  stewart::StewartConfig config =
      config_path.empty() ? stewart::DefaultConfig() : stewart::LoadConfigFile(config_path);
  if (duration > 0.0) config.duration = duration;
  if (metrics_start >= 0.0) config.metrics_start = metrics_start;
  if (omega >= 0.0) config.trajectory.omega = omega;
  if (mass_scale > 0.0) config.scaling.mass_scale = mass_scale;
  if (inertia_scale > 0.0) config.scaling.inertia_scale = inertia_scale;
  if (!switching.empty()) {
    stewart::ParseSwitchingFunction(switching.c_str(), &config.gains.switching);
  }
  if (!law.empty()) stewart::ParseControlLaw(law.c_str(), &config.gains.law);
  stewart::ValidateConfig(config, "command line");
  const stewart::ScenarioConfig scenario = stewart::MakeScenarioConfig(config);

  FilePtr csv;
  if (!csv_path.empty()) {
    csv = OpenOutput(csv_path);
    WriteCsvHeader(csv.get());
  }
  spdlog::info(
      "running {:.1f} s at dt = {} s, omega = {} rad/s, switching = {}, plant mass x{}, "
      "inertia x{}",
      scenario.duration, scenario.dt, scenario.trajectory.omega,
      stewart::ToString(scenario.controller.gains.switching), config.scaling.mass_scale,
      config.scaling.inertia_scale);
  const stewart::ScenarioResult result =
      stewart::RunScenario(scenario, [&](const stewart::SimSample& s) {
        if (csv) WriteCsvRow(csv.get(), s);
      });
  if (csv && std::fflush(csv.get()) != 0) throw std::runtime_error(csv_path + ": write failed");

  const std::string json = stewart::FormatSummaryJson(result, scenario);
  if (json_path == "-") {
    std::printf("%s\n", json.c_str());
  } else if (!json_path.empty()) {
    FilePtr f = OpenOutput(json_path);
    std::fprintf(f.get(), "%s\n", json.c_str());
  }

  const stewart::TrackingSummary& s = result.summary;
  const Vector6d bound =
      scenario.controller.gains.phi.cwiseQuotient(scenario.controller.gains.lambda);
  std::printf("stewart-sim summary (t >= %.1f s, %lld steps)\n", scenario.metrics_start,
              static_cast<long long>(s.steps));
  std::printf("  axis    rms error      max error      bound phi/lambda\n");
  const char* names[] = {"x", "y", "z", "roll", "pitch", "yaw"};
  for (int i = 0; i < 6; ++i) {
    std::printf("  %-6s  %.6e   %.6e   %.3e %s\n", names[i], s.rms_error[i], s.max_error[i],
                bound[i], i < 3 ? "m" : "rad");
  }
  std::printf("  peak leg force %.1f N (limit %.1f N), saturated steps %lld\n", s.peak_leg_force,
              scenario.controller.gains.leg_force_limit, static_cast<long long>(s.saturated_steps));
  std::printf("  leg length %.4f .. %.4f m, force total variation %.1f N over %.1f s\n",
              s.leg_length_min, s.leg_length_max, s.force_total_variation, s.window_duration);
  std::printf("  forward kinematics: max %d iterations, max residual %.3e m\n",
              result.fk_max_iterations, result.fk_max_residual);
  if (!result.ok) {
    spdlog::error("run stopped early: {}", result.failure);
    return 3;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return Run(argc, argv);
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 2;
  }
}
