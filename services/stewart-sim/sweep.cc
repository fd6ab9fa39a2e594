#include "services/stewart-sim/sweep.h"

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <spdlog/spdlog.h>

#include "common/service/service.h"
#include "common/sim/sweep.h"

namespace stewart {
namespace {

struct Options {
  std::string config_path;
  std::vector<std::string> laws, grid, random;
  int samples = 1;
  std::uint64_t seed = 1;
  double duration = -1.0, metrics_start = -1.0;
  int threads = 0;
  std::string jsonl_path, csv_path, markdown_path, plot_dir;
  bool quiet = false, list = false;
};

Options& TheOptions() {
  static Options options;
  return options;
}

// A file to write, or stdout for "-".
class Output {
 public:
  explicit Output(const std::string& path) : path_(path) {
    if (path.empty()) return;
    if (path == "-") {
      f_ = stdout;
    } else {
      f_ = std::fopen(path.c_str(), "w");
      if (f_ == nullptr) throw std::runtime_error(path + ": cannot open for writing");
      owned_ = true;
    }
  }
  ~Output() {
    if (owned_) std::fclose(f_);
  }
  Output(const Output&) = delete;
  Output& operator=(const Output&) = delete;
  explicit operator bool() const { return f_ != nullptr; }
  void Line(const std::string& text) {
    if (f_ == nullptr) return;
    if (std::fputs(text.c_str(), f_) < 0 || std::fputc('\n', f_) < 0 || std::fflush(f_) != 0) {
      throw std::runtime_error(path_ + ": write failed");
    }
  }

 private:
  std::string path_;
  std::FILE* f_ = nullptr;
  bool owned_ = false;
};

std::string Micro(const Vector6d& v) {
  char buf[128];
  std::snprintf(buf, sizeof buf, "%.3g %.3g %.3g / %.3g %.3g %.3g", v[0] * 1e6, v[1] * 1e6,
                v[2] * 1e6, v[3] * 1e6, v[4] * 1e6, v[5] * 1e6);
  return buf;
}

std::string MarkdownRow(const SweepRow& row) {
  std::ostringstream values;
  for (std::size_t i = 0; i < row.sweep_case.values.size(); ++i) {
    values << (i ? ", " : "") << row.sweep_case.values[i].first << " = "
           << row.sweep_case.values[i].second;
  }
  const TrackingSummary& s = row.result.summary;
  std::ostringstream os;
  os << "| " << row.sweep_case.index << " | " << ToString(row.sweep_case.law) << " | "
     << (values.str().empty() ? "nominal" : values.str()) << " | ";
  if (!row.result.ok) {
    os << "failed: " << row.result.failure << " | | | | |";
    return os.str();
  }
  char buf[96];
  std::snprintf(buf, sizeof buf, " | %.0f | %.0f | %lld |", s.peak_leg_force,
                s.window_duration > 0.0 ? s.force_total_variation / s.window_duration : 0.0,
                static_cast<long long>(s.saturated_steps));
  os << Micro(s.rms_error) << " | " << Micro(s.max_error) << buf;
  return os.str();
}

// Error against each numeric swept parameter, one series per law, and the distribution of
// the heave RMS error over the cases; PNGs in dir, from the CSV (dir/sweep.csv) the run wrote.
void Plot(const std::string& dir, const std::string& csv, const SweepCase& first,
          const std::set<std::string>& laws) {
  const std::size_t n_values = first.values.size();
  const std::size_t first_metric = 2 + n_values + 2;  // case, law, values..., ok: 1-based next
  std::ostringstream gp;
  gp << "# Written by stewart-sim sweep; run with: gnuplot sweep.gp\n"
     << "set datafile separator ','\nset datafile columnheaders\n"
     << "set terminal pngcairo size 1200,800 font 'DejaVu Sans,11' noenhanced\n"
     << "set grid\nset key outside right top\nset logscale y\n"
     << "data = " << GnuplotQuote(csv) << "\n";
  auto series = [&](std::size_t x_col, std::size_t y_col) {
    std::string s;
    for (const std::string& law : laws) {
      s += (s.empty() ? "" : ", ") + std::string("data using ") + std::to_string(x_col) +
           ":(strcol(2) eq " + GnuplotQuote(law) + " && $" + std::to_string(3 + n_values) +
           " == 1 ? $" + std::to_string(y_col) + "*1e3 : NaN) with points pt 7 ps 0.8 title " +
           GnuplotQuote(law);
    }
    return s;
  };
  const char* axes[] = {"x", "y", "z"};
  for (std::size_t v = 0; v < n_values; ++v) {
    const std::string& name = first.values[v].first;
    for (int a = 0; a < 3; ++a) {
      gp << "set output " << GnuplotQuote(dir + "/sweep-" + name + "-rms-" + axes[a] + ".png")
         << "\n"
         << "set title "
         << GnuplotQuote(std::string("RMS tracking error ") + axes[a] + " vs " + name)
         << "\nset xlabel " << GnuplotQuote(name) << "\nset ylabel 'RMS error (mm)'\n"
         << "plot " << series(3 + v, first_metric + static_cast<std::size_t>(a)) << "\n";
    }
  }
  // Distribution over the cases: the heave RMS error in log-spaced bins, per law.
  gp << "unset logscale y\nset logscale x\nset output "
     << GnuplotQuote(dir + "/sweep-distribution.png")
     << "\nset title 'Distribution of the heave RMS error over the cases'\n"
     << "set xlabel 'RMS error z (mm)'\nset ylabel 'cases'\nset style fill solid 0.4\n"
     << "bin(v) = 10**(floor(log10(v)*10)/10.0)\nplot ";
  bool first_law = true;
  for (const std::string& law : laws) {
    gp << (first_law ? "" : ", ") << "data using (strcol(2) eq " << GnuplotQuote(law) << " && $"
       << 3 + n_values << " == 1 ? bin($" << first_metric + 2 << "*1e3) : NaN):(1) smooth "
       << "frequency with boxes title " << GnuplotQuote(law);
    first_law = false;
  }
  gp << "\nunset output\n";
  RunGnuplotScript(dir + "/sweep.gp", gp.str());
}

}  // namespace

SweepCommand AddSweepCommand(CLI::App* app) {
  Options& o = TheOptions();
  CLI::App* sub = app->add_subcommand(
      "sweep",
      "robustness study: run control laws over a grid and/or Monte Carlo draws of parameters, "
      "one case per thread (docs/control.md)");
  sub->add_option("--config", o.config_path, "TOML config file: the base of every case")
      ->check(CLI::ExistingFile);
  sub->add_option("--law", o.laws, "laws to run (comma-separated; default: the config's)")
      ->delimiter(',')
      ->check(
          CLI::IsMember({"paper", "integral", "super_twisting", "adaptive", "computed_torque"}));
  sub->add_option("--grid", o.grid, "NAME=v1,v2,... or NAME=lo:hi:n (repeat for a product)");
  sub->add_option("--random", o.random, "NAME=lo:hi, drawn uniformly --samples times");
  sub->add_option("--samples", o.samples, "Monte Carlo draws per grid point and law")
      ->check(CLI::Range(1, 10000000));
  sub->add_option("--seed", o.seed, "seed of the Monte Carlo draws");
  sub->add_option("--duration", o.duration, "simulated time per case (s)")
      ->check(CLI::PositiveNumber);
  sub->add_option("--metrics-start", o.metrics_start, "start of the metrics window (s)")
      ->check(CLI::NonNegativeNumber);
  sub->add_option("--threads", o.threads, "worker threads (default: every core)")
      ->check(CLI::Range(1, 1024));
  sub->add_option("--jsonl", o.jsonl_path, "one JSON object per case ('-' for stdout)");
  sub->add_option("--csv", o.csv_path, "one CSV row per case ('-' for stdout)");
  sub->add_option("--markdown", o.markdown_path, "a markdown table of the cases ('-' for stdout)");
  sub->add_option("--plot", o.plot_dir, "write gnuplot figures (PNG) into this directory");
  sub->add_flag("--quiet", o.quiet, "no progress line, warnings and errors only");
  sub->add_flag("--list", o.list, "list the parameters a sweep can vary, and exit");
  return SweepCommand{sub};
}

int SweepCommand::Run() const {
  const Options& o = TheOptions();
  if (o.quiet) spdlog::set_level(spdlog::level::warn);
  if (o.list) {
    for (const SweepParameter& p : SweepParameters()) {
      std::printf("%-20s %-12s %s%s\n", p.name, p.unit, p.meaning, p.integer ? " (integer)" : "");
    }
    return 0;
  }
  StewartConfig base = o.config_path.empty() ? DefaultConfig() : LoadConfigFile(o.config_path);
  if (o.duration > 0.0) base.duration = o.duration;
  if (o.metrics_start >= 0.0) base.metrics_start = o.metrics_start;
  SweepSpec spec;
  for (const std::string& law : o.laws) {
    ControlLaw parsed;
    ParseControlLaw(law.c_str(), &parsed);
    spec.laws.push_back(parsed);
  }
  for (const std::string& g : o.grid) spec.grid.push_back(ParseSweepGridAxis(g));
  for (const std::string& r : o.random) spec.random.push_back(ParseSweepRandomAxis(r));
  spec.samples = o.samples;
  spec.seed = o.seed;
  const std::vector<SweepCase> cases = MakeSweepCases(spec, base.gains.law);
  // Every case validated before any runs: a bad value stops the sweep with its case named.
  ValidateSweepCases(base, cases);
  const int threads = o.threads > 0
                          ? o.threads
                          : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));

  // The figures are drawn from a CSV written as the rows come (nothing kept in memory).
  const std::string plot_csv = o.plot_dir.empty() ? "" : o.plot_dir + "/sweep.csv";
  if (!o.plot_dir.empty()) std::filesystem::create_directories(o.plot_dir);
  Output jsonl(o.jsonl_path), csv(o.csv_path), markdown(o.markdown_path), plot_rows(plot_csv);
  if (csv) csv.Line(SweepCsvHeader(cases.front()));
  if (plot_rows) plot_rows.Line(SweepCsvHeader(cases.front()));
  std::set<std::string> laws;
  for (const SweepCase& c : cases) laws.insert(ToString(c.law));
  if (markdown) {
    markdown.Line(
        "| case | law | values | RMS error x y z (µm) / roll pitch yaw (µrad) | max error "
        "(same) | peak force (N) | force variation (N/s) | saturated steps |");
    markdown.Line("|---|---|---|---|---|---|---|---|");
  }
  const bool progress = !o.quiet && isatty(STDERR_FILENO) != 0;
  spdlog::info("sweep: {} cases of {:.1f} s on {} threads", cases.size(), base.duration, threads);
  std::int64_t failed = 0;
  const auto start = std::chrono::steady_clock::now();
  RunSweep(base, cases, threads, [&](const SweepRow& row) {
    if (!row.result.ok) ++failed;
    jsonl.Line(FormatSweepRowJson(row));
    const std::string csv_row = FormatSweepRowCsv(row);
    csv.Line(csv_row);
    plot_rows.Line(csv_row);
    markdown.Line(MarkdownRow(row));
    if (progress) {
      const double elapsed =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      const double done = static_cast<double>(row.sweep_case.index + 1);
      const double rate = done / std::max(elapsed, 1e-9);
      std::fprintf(stderr, "\rsweep: %lld/%zu cases (%.0f %%), %.1f cases/s, %.0f s left   ",
                   static_cast<long long>(done), cases.size(),
                   100.0 * done / static_cast<double>(cases.size()), rate,
                   (static_cast<double>(cases.size()) - done) / rate);
    }
  });
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (progress) std::fputc('\n', stderr);
  const double simulated = static_cast<double>(cases.size()) * base.duration;
  spdlog::info("sweep: {} cases in {:.2f} s on {} threads: {:.1f} cases/s, {:.0f}x real time",
               cases.size(), elapsed, threads, static_cast<double>(cases.size()) / elapsed,
               simulated / elapsed);
  if (!o.plot_dir.empty()) Plot(o.plot_dir, plot_csv, cases.front(), laws);
  if (failed > 0) {
    // As stewart-sim's own exit for a run that stopped early: the rows say which and why.
    spdlog::error("sweep: {} of {} cases stopped early (see their rows)", failed, cases.size());
    return 3;
  }
  return 0;
}

}  // namespace stewart
