#include "services/stewart-telemetry/compare_report.h"

#include <sstream>

#include "common/sim/summary_json.h"
#include "common/util/json_writer.h"
#include "services/stewart-telemetry/format.h"

namespace stewart::telemetry {
namespace {

const auto& kAxes = kPoseAxisNames;

}  // namespace

std::string ComparisonText(const RunComparison& c, const PlatformAnalysis& a,
                           const PlatformAnalysis& b) {
  std::ostringstream os;
  os << Format("states matched by platform time: %lld (only in A: %lld, only in B: %lld)\n",
               c.matched, c.only_a, c.only_b);
  os << Format("%-6s %14s %14s %14s %14s %14s\n", "axis", "A rms error", "B rms error", "B-A rms",
               "|B-A| max", "pose |B-A| max");
  for (int i = 0; i < 6; ++i) {
    os << Format("%-6s %14.6e %14.6e %14.6e %14.6e %14.6e\n", kAxes[i],
                 a.tracking.summary.rms_error[i], b.tracking.summary.rms_error[i],
                 c.error_diff_rms[i], c.error_diff_max[i], c.pose_diff_max[i]);
  }
  os << Format("commanded leg force: B-A rms %.6g N, max %.6g N; peak A %.1f N, B %.1f N\n",
               c.command_diff_rms, c.command_diff_max, a.tracking.summary.peak_leg_force,
               b.tracking.summary.peak_leg_force);
  os << (c.identical ? "the runs are identical\n" : "the runs differ\n");
  return os.str();
}

std::string ComparisonJson(const RunComparison& c, const PlatformAnalysis& a,
                           const PlatformAnalysis& b, const ScenarioConfig& scenario) {
  JsonWriter w;
  w.BeginObject();
  w.Key("matched").Value(c.matched).Key("only_a").Value(c.only_a).Key("only_b").Value(c.only_b);
  w.Key("error_diff_rms").Array(c.error_diff_rms);
  w.Key("error_diff_max").Array(c.error_diff_max);
  w.Key("pose_diff_max").Array(c.pose_diff_max);
  w.Key("command_diff_rms").Value(c.command_diff_rms);
  w.Key("command_diff_max").Value(c.command_diff_max);
  w.Key("identical").Value(c.identical);
  for (const auto* p : {&a, &b}) {
    ScenarioConfig sc = scenario;
    sc.metrics_start = p->window_start;
    w.Key(p == &a ? "a" : "b").Raw(FormatSummaryJson(p->tracking, sc));
  }
  w.EndObject();
  return w.str() + "\n";
}

}  // namespace stewart::telemetry
