// stewart-telemetry: reads the recorder's MCAP files and answers what a simulator engineer
// asks after a run.
//
//   summary FILE...  topics, rates, losses, tracking error, forces, modes, faults (--json)
//   export FILE...   CSV per topic, or one joined table per platform on its clock (--joined)
//   plot FILE...     PNG figures of the run (gnuplot)
//   compare A B      tracking-error and force differences between two runs of one input
//   replay FILE...   publishes the recorded host inputs onto a DDS domain again
//   fidelity FILE... cueing fidelity: what the pilot felt against the aircraft's motion
//
// FILE... is one recording: a file, several files or a directory of a rotated or restarted
// recorder's set (run.mcap, run-0001.mcap, ...; common/mcap/file_set.h), read as one run in the
// set's order. A and B are each a file or a directory.
//
// Exit codes: 0 done (a truncated file is read up to its last complete record and said to
// be truncated), 1 the file is not MCAP, is corrupt or the work failed, 2 bad arguments.

#include <sys/stat.h>

#include <algorithm>
#include <cstdio>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include "common/config/stewart_config.h"
#include "common/mcap/file_set.h"
#include "common/telemetry/analysis.h"
#include "common/telemetry/recording.h"
#include "services/stewart-telemetry/compare.h"
#include "services/stewart-telemetry/compare_report.h"
#include "services/stewart-telemetry/csv_export.h"
#include "services/stewart-telemetry/fidelity_report.h"
#include "services/stewart-telemetry/plot.h"
#include "services/stewart-telemetry/replay.h"
#include "services/stewart-telemetry/report.h"

namespace stewart::telemetry {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Loads a recording (a file, a set of files or a directory); false (with a message) when a file
// is not MCAP or is corrupt.
// With a sink, the loop's samples go there instead of into rec (bounded memory).
bool Load(const std::vector<std::string>& paths, Recording* rec, SampleSink* sink = nullptr) {
  const std::vector<std::string> files = stewart::mcap::ExpandFileSet(paths);
  *rec = sink != nullptr ? LoadRecording(files, sink) : LoadRecording(files);
  const std::string name = files.size() == 1 ? files[0] + ": " : "";
  if (!rec->file.ok) {
    std::fprintf(stderr, "stewart-telemetry: %s%s\n", name.c_str(), rec->file.error.c_str());
    return false;
  }
  for (const RecordingFile& f : rec->files) {
    if (!f.truncated) continue;
    std::fprintf(stderr,
                 "stewart-telemetry: %s is truncated (%s): read up to its last complete "
                 "record, %llu messages\n",
                 f.path.c_str(), f.error.c_str(), static_cast<unsigned long long>(f.messages));
  }
  return true;
}

// The tracking window's start of a recorded config text (the stewart_run metadata, "" when the
// recording has none: the defaults'), for the analysis sinks, which learn it before any sample.
double RecordedMetricsStart(const std::string& config_toml) {
  Recording config_only;
  config_only.config_toml = config_toml;
  std::string unused;
  return RecordedScenario(config_only, &unused).metrics_start;
}

bool MakeDir(const std::string& dir) {
  if (mkdir(dir.c_str(), 0755) == 0 || errno == EEXIST) return true;
  std::fprintf(stderr, "stewart-telemetry: cannot create %s\n", dir.c_str());
  return false;
}

}  // namespace
}  // namespace stewart::telemetry

int main(int argc, char** argv) {
  using namespace stewart::telemetry;
  CLI::App app{
      "stewart-telemetry: reads stewart-recorder MCAP files (summary, export, plot, "
      "compare, replay)"};
  app.name("stewart-telemetry");
  app.set_version_flag("--version", std::string("stewart-telemetry ") + STEWART_VERSION);
  app.require_subcommand(1);
  long long platform = -1;
  double window_start = -1.0, window_end = kInf;
  bool json = false;

  std::string file;
  std::vector<std::string> files;
  const char* kFiles = "MCAP recording: a file, the files of a set, or their directory";
  auto* summary = app.add_subcommand("summary", "what a recording holds and how the run went");
  summary->add_option("file", files, kFiles)->required();
  summary->add_flag("--json", json, "machine-readable output");
  summary->add_option("--platform", platform, "only this platform id");
  summary->add_option("--window-start", window_start,
                      "tracking window start, s of platform time (default: the recorded "
                      "config's scenario.metrics_start)");
  summary->add_option("--window-end", window_end, "tracking window end, s of platform time");

  std::string out_dir;
  std::vector<std::string> topics;
  double start_s = -kInf, end_s = kInf;
  bool joined = false;
  auto* exp = app.add_subcommand("export", "CSV files of a recording");
  exp->add_option("file", files, kFiles)->required();
  exp->add_option("--out,-o", out_dir, "directory for the CSV files")->required();
  exp->add_option("--topic", topics, "only these topics (repeatable)");
  exp->add_option("--start", start_s,
                  "window start: s since the first message (per topic) or of platform time "
                  "(--joined)");
  exp->add_option("--end", end_s, "window end, same clock as --start");
  exp->add_flag("--joined", joined,
                "one table per platform on its clock: state, reference, error, sliding, "
                "command, applied force, leg lengths, mode");

  std::string title;
  auto* plot = app.add_subcommand("plot", "PNG figures of a run (gnuplot)");
  plot->add_option("file", files, kFiles)->required();
  plot->add_option("--out,-o", out_dir, "directory for the figures")->required();
  plot->add_option("--platform", platform, "only this platform id");
  plot->add_option("--title", title, "figure title prefix (default: the file name)");

  std::string file_b;
  bool expect_identical = false;
  auto* compare = app.add_subcommand("compare", "differences between two runs of one input");
  compare->add_option("a", file, "MCAP recording A (the baseline): a file or a directory")
      ->required();
  compare->add_option("b", file_b, "MCAP recording B: a file or a directory")->required();
  compare->add_option("--platform", platform, "platform id (default: that of A's first state)");
  compare->add_flag("--json", json, "machine-readable output");
  compare->add_flag("--expect-identical", expect_identical,
                    "exit 1 unless the runs are identical state by state");

  auto* fidelity = app.add_subcommand(
      "fidelity", "cueing fidelity: felt vs aircraft specific force and angular velocity");
  fidelity->add_option("file", files, kFiles)->required();
  fidelity->add_option("--platform", platform, "platform id (default: the first)");
  fidelity->add_flag("--json", json, "machine-readable output");

  ReplayOptions replay_options;
  auto* replay = app.add_subcommand("replay", "publish the recorded host inputs again");
  replay->add_option("file", files, kFiles)->required();
  AddReplayOptions(replay, &replay_options);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : 2;
  }
  spdlog::set_pattern("[%H:%M:%S.%e] [%^%l%$] %v");

  try {
    Recording rec;
    if (!files.empty()) file = files.front();  // names figures and messages
    if (*summary) {
      // In one pass, in bounded memory: the loop's samples are analysed as they are read.
      AnalysisSink sink(
          [&](const std::string& toml) {
            return std::make_pair(window_start >= 0 ? window_start : RecordedMetricsStart(toml),
                                  window_end);
          },
          platform);
      if (!Load(files, &rec, &sink)) return 1;
      ReadPublishedCounts(stewart::mcap::ExpandFileSet(files), &rec);
      std::string note;
      const auto scenario = RecordedScenario(rec, &note);
      if (!note.empty()) std::fprintf(stderr, "stewart-telemetry: %s\n", note.c_str());
      // Platforms with no state, status or command (a host's demands alone) too, as they were.
      std::vector<PlatformAnalysis> platforms = sink.Finish();
      for (const auto& [id, data] : rec.platforms) {
        if (platform >= 0 && id != static_cast<std::uint32_t>(platform)) continue;
        const bool have = std::any_of(platforms.begin(), platforms.end(),
                                      [&](const auto& p) { return p.platform_id == id; });
        if (!have) {
          platforms.push_back(AnalysePlatform(
              id, data, window_start >= 0 ? window_start : scenario.metrics_start, window_end));
        }
      }
      std::sort(platforms.begin(), platforms.end(),
                [](const auto& x, const auto& y) { return x.platform_id < y.platform_id; });
      const std::string text =
          json ? SummaryJson(rec, platforms, scenario) : SummaryText(rec, platforms);
      std::fwrite(text.data(), 1, text.size(), stdout);
      return 0;
    }
    if (*exp) {
      if (!MakeDir(out_dir)) return 1;
      if (joined) {
        // In one pass, in bounded memory: rows are written as the join gives them out.
        JoinedTables tables(out_dir, start_s, end_s);
        JoinSink sink([&](std::uint32_t id, const JoinedRow& r) { tables.Of(id).Add(r); });
        if (!Load(files, &rec, &sink)) return 1;
        sink.Finish();
        for (const auto& [id, data] : rec.platforms) tables.Of(id);  // those with no state too
        for (const auto& [id, w] : tables.tables()) {
          w->Close();
          std::printf("%s/%s.csv\n", out_dir.c_str(), JoinedTables::Name(id).c_str());
        }
        return 0;
      }
      for (const auto& name :
           ExportTopics(stewart::mcap::ExpandFileSet(files), out_dir, topics, start_s, end_s)) {
        std::printf("%s\n", name.c_str());
      }
      return 0;
    }
    if (*plot) {
      if (!MakeDir(out_dir)) return 1;
      // In one pass, in bounded memory: the analysis (the mode changes to mark) and the joined
      // table, written to DIR/platform_<id>.csv for gnuplot, as the samples stream by.
      AnalysisSink analysis(
          [&](const std::string& toml) { return std::make_pair(RecordedMetricsStart(toml), kInf); },
          platform);
      JoinedTables tables(out_dir, -kInf, kInf);
      JoinSink join([&](std::uint32_t id, const JoinedRow& r) {
        if (platform < 0 || id == static_cast<std::uint32_t>(platform)) tables.Of(id).Add(r);
      });
      TeeSink both(&analysis, &join);
      if (!Load(files, &rec, &both)) return 1;
      join.Finish();
      for (const auto& [id, w] : tables.tables()) w->Close();
      std::string note;
      const auto scenario = RecordedScenario(rec, &note);
      bool any = false;
      for (const PlatformAnalysis& a : analysis.Finish()) {
        const auto table = tables.tables().find(a.platform_id);
        if (table == tables.tables().end()) continue;  // no platform states
        const std::string t =
            (title.empty() ? file.substr(file.find_last_of('/') + 1) : title) +
            (rec.platforms.size() > 1 ? " (platform " + std::to_string(a.platform_id) + ")" : "");
        for (const auto& png : PlotJoinedCsv(
                 a.mode_changes, out_dir, JoinedTables::Name(a.platform_id), t,
                 scenario.metrics_start, table->second->t_min(), table->second->t_max())) {
          std::printf("%s\n", png.c_str());
        }
        any = true;
      }
      if (!any) {
        std::fprintf(stderr, "stewart-telemetry: %s: no platform states to plot\n", file.c_str());
        return 1;
      }
      return 0;
    }
    if (*compare) {
      // In one pass over each, in bounded memory (each read on its own thread).
      Recording rec_b;
      const StreamedComparison sc = CompareRecordings(
          file, file_b, platform, RecordedMetricsStart,
          [](const std::vector<std::string>& paths, Recording* r, SampleSink* sink) {
            return Load(paths, r, sink);
          },
          &rec, &rec_b);
      if (!sc.loaded) return 1;
      if (!sc.platform_id) {
        std::fprintf(stderr, "stewart-telemetry: %s: no platform states\n", file.c_str());
        return 1;
      }
      if (!sc.a || !sc.b) {
        std::fprintf(stderr, "stewart-telemetry: platform %u is not in both recordings\n",
                     *sc.platform_id);
        return 1;
      }
      if (platform < 0 && sc.platforms_a.size() > 1) {
        std::string ids;
        for (const std::uint32_t p : sc.platforms_a) ids += " " + std::to_string(p);
        std::fprintf(stderr,
                     "stewart-telemetry: %s holds platforms%s; compared platform %u, that of its "
                     "first state (--platform chooses)\n",
                     file.c_str(), ids.c_str(), *sc.platform_id);
      }
      std::string note;
      const auto scenario = RecordedScenario(rec, &note);
      const std::string text = json ? ComparisonJson(sc.comparison, *sc.a, *sc.b, scenario)
                                    : ComparisonText(sc.comparison, *sc.a, *sc.b);
      std::fwrite(text.data(), 1, text.size(), stdout);
      return expect_identical && !sc.comparison.identical ? 1 : 0;
    }
    if (*fidelity) {
      // In one pass, in bounded memory, with the recorded config's period and pilot position.
      FidelitySink sink(
          [](const std::string& toml) {
            stewart::StewartConfig config;
            if (!toml.empty()) {
              config = stewart::ParseConfig(toml, "recording:stewart_run.config_toml");
            }
            FidelitySetup setup;
            setup.dt = config.dt;
            setup.pilot_P = config.pilot_position_P;
            setup.params.gravity = config.washout.gravity;
            return setup;
          },
          platform);
      if (!Load(files, &rec, &sink)) return 1;
      if (rec.platforms.empty()) {
        std::fprintf(stderr, "stewart-telemetry: %s: no platforms\n", file.c_str());
        return 1;
      }
      const std::uint32_t id =
          platform >= 0 ? static_cast<std::uint32_t>(platform) : rec.platforms.begin()->first;
      if (!rec.platforms.count(id)) {
        std::fprintf(stderr, "stewart-telemetry: no platform %u\n", id);
        return 1;
      }
      std::map<std::uint32_t, FidelityRun> runs = sink.Finish();
      FidelityRun run;
      run.error = "the recording needs platform states and vehicle motion";
      if (runs.count(id)) run = runs.at(id);
      const std::string text = json ? FidelityJson(run) : FidelityText(run);
      std::fwrite(text.data(), 1, text.size(), run.ok ? stdout : stderr);
      return run.ok ? 0 : 1;
    }
    if (*replay) {
      if (!Load(files, &rec)) return 1;
      return RunReplay(rec, replay_options);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "stewart-telemetry: %s\n", e.what());
    return 1;
  }
  return 2;
}
