#include "services/stewart-telemetry/fidelity_report.h"

#include <cstdio>
#include <sstream>
#include <string>

#include "common/util/json_writer.h"

namespace stewart::telemetry {

std::string FidelityText(const FidelityRun& run) {
  if (!run.ok) return run.error + "\n";
  std::ostringstream os;
  char line[256];
  std::snprintf(line, sizeof line, "%.1f s compared (%lld samples)\n", run.duration,
                run.report.samples);
  os << line;
  std::snprintf(line, sizeof line, "%-10s %10s %10s %10s %8s %8s %8s %7s\n", "cue", "aircraft",
                "felt", "rms err", "corr", "delay s", "best", "false");
  os << line;
  const char* fn[3] = {"f_x m/s2", "f_y m/s2", "f_z m/s2"};
  const char* wn[3] = {"p rad/s", "q rad/s", "r rad/s"};
  for (int k = 0; k < 6; ++k) {
    const FidelityAxis& a = k < 3 ? run.report.specific_force[static_cast<size_t>(k)]
                                  : run.report.angular_velocity[static_cast<size_t>(k - 3)];
    std::snprintf(line, sizeof line, "%-10s %10.4f %10.4f %10.4f %8.3f %8.3f %8.3f %7lld\n",
                  k < 3 ? fn[k] : wn[k - 3], a.demanded_rms, a.felt_rms, a.rms_error, a.correlation,
                  a.delay, a.best_correlation, a.false_cues);
    os << line;
  }
  os << "(specific force as the deviation from 1 g; aircraft/felt: RMS; false: occurrences of\n"
        " opposite signs beyond the thresholds)\n";
  return os.str();
}

std::string FidelityJson(const FidelityRun& run) {
  JsonWriter w;
  w.BeginObject().Key("ok").Value(run.ok);
  if (!run.ok) {
    w.Key("error").Value(run.error).EndObject();
    return w.str() + "\n";
  }
  w.Key("duration").Value(run.duration).Key("samples").Value(run.report.samples);
  const char* names[6] = {"f_x", "f_y", "f_z", "p", "q", "r"};
  w.Key("axes").BeginObject();
  for (int k = 0; k < 6; ++k) {
    const FidelityAxis& a = k < 3 ? run.report.specific_force[static_cast<size_t>(k)]
                                  : run.report.angular_velocity[static_cast<size_t>(k - 3)];
    w.Key(names[k]).BeginObject();
    w.Key("aircraft_rms").Value(a.demanded_rms).Key("felt_rms").Value(a.felt_rms);
    w.Key("rms_error").Value(a.rms_error).Key("correlation").Value(a.correlation);
    w.Key("delay").Value(a.delay).Key("best_correlation").Value(a.best_correlation);
    w.Key("false_cues").Value(a.false_cues).Key("false_cue_samples").Value(a.false_cue_samples);
    w.EndObject();
  }
  w.EndObject().EndObject();
  return w.str() + "\n";
}

}  // namespace stewart::telemetry
