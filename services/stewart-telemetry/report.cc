#include "services/stewart-telemetry/report.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <sstream>

#include "common/config/stewart_config.h"
#include "common/sim/summary_json.h"
#include "common/util/durations.h"
#include "common/util/json_writer.h"
#include "services/stewart-telemetry/format.h"

namespace stewart::telemetry {
namespace {

const auto& kAxes = kPoseAxisNames;

double Seconds(std::uint64_t ns) { return NsToSeconds(ns); }

}  // namespace

ScenarioConfig RecordedScenario(const Recording& rec, std::string* note) {
  if (rec.config_toml.empty()) {
    *note = "the recording has no embedded config: defaults assumed";
    return MakeScenarioConfig(StewartConfig{});
  }
  try {
    return MakeScenarioConfig(ParseConfig(rec.config_toml, "recording:stewart_run.config_toml"));
  } catch (const ConfigError& e) {
    *note = std::string("the embedded config does not parse (") + e.what() + "): defaults assumed";
    return MakeScenarioConfig(StewartConfig{});
  }
}

constexpr const char* kRefusal[] = {"foreign writer", "future state", "late", "non-finite",
                                    "over the force limit"};

std::string GuidOf(const msg::SafetyEvent& e) {
  std::string guid;
  for (int i = 0; i < e.writer_guid_size(); ++i)
    guid += Format("%016llx", static_cast<unsigned long long>(e.writer_guid(i)));
  return guid;
}

// For each writer GUID the plants' safety events named: the refusals ("refused commands:
// foreign writer", ...) of its samples, on every platform.
std::map<std::string, std::set<std::string>> RefusalsByWriter(const Recording& rec) {
  std::map<std::string, std::set<std::string>> out;
  for (const auto& [id, p] : rec.platforms) {
    for (const auto& s : p.safety_events) {
      const auto& e = s.msg;
      if (e.kind() > msg::EVENT_REFERENCE_REFUSED) continue;
      const char* what = e.kind() == msg::EVENT_COMMAND_REFUSED ? "command " : "reference ";
      out[GuidOf(e)].insert(what + std::string(e.reason() < 5 ? kRefusal[e.reason()] : "?") +
                            Format(" (platform %u)", id));
    }
  }
  return out;
}

// Every writer of a stewart_ topic the recorder saw, with what was recorded from it and what
// the plant refused of it.
void WritersText(const Recording& rec, std::ostream& os) {
  if (rec.writers.empty()) return;
  const auto refused = RefusalsByWriter(rec);
  os << Format("\n%-36s %-32s %-32s %9s  %s\n", "writers seen: topic", "writer guid",
               "participant guid", "messages", "refused, then the participant's identity");
  for (const auto& w : rec.writers) {
    os << Format("%-36s %-32s %-32s %9llu ", w.topic.c_str(), w.writer_guid.c_str(),
                 w.participant_guid.c_str(), static_cast<unsigned long long>(w.messages));
    const auto it = refused.find(w.writer_guid);
    if (it != refused.end()) {
      for (const auto& r : it->second) os << " [" << r << "]";
    }
    if (!w.participant.empty()) os << " (" << w.participant << ")";
    os << "\n";
  }
}

// Which controller's commands drove the legs (PlatformState.controller_guid, the controller's
// participant GUID): steps per controller and the hand-overs between them.
void ControllersText(const PlatformAnalysis& p, std::ostream& os) {
  if (p.controller_steps.empty()) return;
  os << "  applied commands by controller (participant):";
  for (const auto& [g, n] : p.controller_steps) os << " [" << g << " " << n << " steps]";
  os << Format(", %lld hand-overs\n", p.controller_handovers);
}

// The plant's safety events (SafetyEvent, idl/stewart.idl): each kind of refusal with its
// final count and every writer it named.
void SafetyText(const Recording& rec, std::uint32_t platform_id, std::ostream& os) {
  const auto it = rec.platforms.find(platform_id);
  if (it == rec.platforms.end() || it->second.safety_events.empty()) return;
  static const char* kRequest[] = {"not idle",
                                   "no controller answering",
                                   "several controllers",
                                   "no cueing answering",
                                   "several cueings",
                                   "stopping",
                                   "brakes not holding"};
  static const char* kKind[] = {"refused commands", "refused references", "refused engage",
                                "refused reset"};
  struct Row {
    std::uint64_t count = 0;
    std::set<std::string> writers;
  };
  std::map<std::pair<int, unsigned>, Row> rows;
  std::set<std::string> bound;
  for (const auto& s : it->second.safety_events) {
    const auto& e = s.msg;
    const std::string guid = GuidOf(e);
    if (e.kind() == msg::EVENT_BOUND) {
      bound.insert(std::string(e.state_seq() == 0 ? "controller " : "cueing ") + guid);
      continue;
    }
    if (e.kind() > msg::EVENT_RESET_REFUSED) continue;
    Row& row = rows[{static_cast<int>(e.kind()), e.reason()}];
    row.count = std::max(row.count, e.count());
    if (e.kind() <= msg::EVENT_REFERENCE_REFUSED) row.writers.insert(guid);
  }
  os << "  safety:";
  for (const auto& b : bound) os << " [bound " << b << "]";
  os << "\n";
  for (const auto& [key, row] : rows) {
    const bool sample = key.first <= msg::EVENT_REFERENCE_REFUSED;
    const unsigned n = sample ? 5 : 7;
    const char* reason = key.second < n ? (sample ? kRefusal : kRequest)[key.second] : "unknown";
    os << Format("    %-18s %-24s %10llu", kKind[key.first], reason,
                 static_cast<unsigned long long>(row.count));
    for (const auto& w : row.writers) os << " " << w;
    os << "\n";
  }
}

// What the services published against what the files hold, when their statistics files were
// found beside the recording: the samples in no file, and of those the ones no later sample
// showed as a gap (the run's tail after the recorder's last sample, or its start).
void PublishedText(const Recording& rec, std::ostringstream& os) {
  if (rec.published.empty()) return;
  os << "\npublished, as the services' statistics files say (" << rec.published_sources.size()
     << " files beside the recording):\n";
  os << Format("%-26s %8s %10s %10s %10s\n", "topic", "platform", "published", "in no file",
               "at the ends");
  for (const auto& [key, published] : rec.published) {
    const auto it = rec.streams.find(key);
    const TopicStream none;
    const TopicStream& s = it == rec.streams.end() ? none : it->second;
    const long long missing = SamplesInNoFile(rec, key, s).value_or(0);
    os << Format("%-26s %8u %10llu %10lld %10lld%s\n", key.first.c_str(), key.second,
                 static_cast<unsigned long long>(published), missing, missing - s.seq.lost,
                 missing < 0 ? "  (more recorded than published: a service restarted?)" : "");
  }
}

std::string SummaryText(const Recording& rec, const std::vector<PlatformAnalysis>& platforms) {
  std::ostringstream os;
  const auto& f = rec.file;
  os << "file: " << (f.complete ? "complete" : "TRUNCATED (" + f.error + ")") << ", "
     << f.message_count << " messages in " << f.chunks.size() << " chunks";
  if (!f.library.empty()) os << ", written by " << f.library;
  os << "\n";
  if (rec.files.size() > 1) {
    // The set, with the time between one file's last message and the next one's first: a
    // rotation shows ~0; a recorder restart shows its silence (the samples of which are
    // counted as lost below, per topic).
    os << rec.files.size() << " files:\n";
    std::uint64_t previous_end = 0;
    for (const RecordingFile& file : rec.files) {
      os << "  " << file.path << ": "
         << (file.complete    ? "complete"
             : file.truncated ? "TRUNCATED"
                              : "not ended")
         << ", " << file.messages << " messages";
      if (previous_end != 0 && file.first_log_ns > previous_end) {
        os << Format(", %.3f s after the previous file", Seconds(file.first_log_ns - previous_end));
      }
      os << "\n";
      if (file.last_log_ns != 0) previous_end = file.last_log_ns;
    }
  }
  if (!rec.config_source.empty()) os << "config: " << rec.config_source << "\n";
  if (rec.undecodable + rec.unknown_topic > 0) {
    os << "undecodable messages: " << rec.undecodable << ", on unknown topics " << rec.unknown_topic
       << "\n";
  }
  std::uint64_t t0 = UINT64_MAX, t1 = 0;
  for (const auto& [k, s] : rec.streams) {
    t0 = std::min(t0, s.first_log_ns);
    t1 = std::max(t1, s.last_log_ns);
  }
  if (t1 >= t0 && t0 != UINT64_MAX) os << Format("time span: %.3f s\n", Seconds(t1 - t0));
  os << Format("\n%-26s %8s %9s %9s %7s %6s %6s %6s %9s\n", "topic", "platform", "samples",
               "rate Hz", "lost", "gaps", "dups", "restr", "max gap s");
  for (const auto& [key, s] : rec.streams) {
    const double span = Seconds(s.last_log_ns - s.first_log_ns);
    const double rate = span > 0 ? static_cast<double>(s.seq.samples - 1) / span : 0.0;
    os << Format("%-26s %8u %9lld %9.1f %7lld %6lld %6lld %6lld %9.4f\n", key.first.c_str(),
                 key.second, s.seq.samples, rate, s.seq.lost, s.seq.gaps, s.seq.duplicates,
                 s.seq.restarts, s.max_interval_s);
  }
  PublishedText(rec, os);
  WritersText(rec, os);
  for (const auto& p : platforms) {
    os << "\nplatform " << p.platform_id
       << Format(": %lld states (t = %.3f .. %.3f s), ", p.states, p.platform_time_start,
                 p.platform_time_end)
       << p.commands << " answered, " << p.states_without_command << " without a command\n";
    if (p.has_tracking) {
      const TrackingSummary& s = p.tracking.summary;
      os << Format("  tracking over t in [%.3f, %.3f] s (%lld states):\n", p.window_start,
                   std::min(p.window_end, p.platform_time_end),
                   static_cast<long long>(s.window_samples));
      os << Format("  %-6s %14s %14s\n", "axis", "rms error", "max error");
      for (int i = 0; i < 6; ++i) {
        os << Format("  %-6s %14.6e %14.6e %s\n", kAxes[i], s.rms_error[i], s.max_error[i],
                     i < 3 ? "m" : "rad");
      }
      os << Format("  commanded leg force peak %.1f N, saturated steps %lld\n", s.peak_leg_force,
                   static_cast<long long>(s.saturated_steps));
    } else {
      os << "  no controller answers recorded: no tracking figures\n";
    }
    os << Format("  applied leg force peak %.1f N (legs:", p.peak_applied_force);
    for (int i = 0; i < 6; ++i) os << Format(" %.0f", p.peak_leg_force[i]);
    os << Format("), leg length %.4f .. %.4f m\n", p.leg_length_min, p.leg_length_max);
    os << Format("  forward kinematics: max %d iterations, residual %.2e m, %lld failures\n",
                 p.tracking.fk_max_iterations, p.tracking.fk_max_residual, p.fk_failures);
    os << "  modes:";
    for (const auto& m : p.mode_changes) {
      os << Format(" [t=%.3f %s", m.platform_time, PlatformModeName(m.mode));
      if (m.fault_bits) os << Format(" faults 0x%x", m.fault_bits);
      os << "]";
    }
    os << Format("\n  fault bits at the end: 0x%x\n", p.final_fault_bits);
    ControllersText(p, os);
    SafetyText(rec, p.platform_id, os);
  }
  return os.str();
}

std::string SummaryJson(const Recording& rec, const std::vector<PlatformAnalysis>& platforms,
                        const ScenarioConfig& scenario) {
  JsonWriter w;
  w.BeginObject();
  w.Key("file").BeginObject();
  w.Key("ok").Value(rec.file.ok).Key("complete").Value(rec.file.complete);
  w.Key("truncated").Value(rec.file.truncated);
  if (!rec.file.error.empty()) w.Key("note").Value(rec.file.error);
  w.Key("messages").Value(static_cast<long long>(rec.file.message_count));
  w.Key("chunks").Value(static_cast<long long>(rec.file.chunks.size()));
  w.Key("library").Value(rec.file.library);
  w.Key("software_version").Value(rec.software_version);
  w.Key("config_source").Value(rec.config_source);
  w.Key("undecodable").Value(static_cast<long long>(rec.undecodable));
  w.EndObject();
  // The files of the set, in order, with the recorder's silence before each (s of log time).
  w.Key("files").BeginArray();
  std::uint64_t previous_end = 0;
  for (const RecordingFile& f : rec.files) {
    w.BeginObject().Key("path").Value(f.path).Key("complete").Value(f.complete);
    w.Key("truncated").Value(f.truncated).Key("messages").Value(static_cast<long long>(f.messages));
    w.Key("first_log_s").Value(NsToSeconds(f.first_log_ns));
    w.Key("last_log_s").Value(NsToSeconds(f.last_log_ns));
    const bool gap = previous_end != 0 && f.first_log_ns > previous_end;
    w.Key("gap_before_s").Value(gap ? Seconds(f.first_log_ns - previous_end) : 0.0);
    w.EndObject();
    if (f.last_log_ns != 0) previous_end = f.last_log_ns;
  }
  w.EndArray();
  w.Key("channels").BeginArray();
  for (const auto& [id, ch] : rec.file.channels) {
    w.BeginObject().Key("id").Value(static_cast<long long>(id)).Key("topic").Value(ch.topic);
    w.Key("message_encoding").Value(ch.message_encoding);
    const auto schema = rec.file.schemas.find(ch.schema_id);
    w.Key("schema_name").Value(schema == rec.file.schemas.end() ? "" : schema->second.name);
    w.Key("schema_encoding").Value(schema == rec.file.schemas.end() ? "" : schema->second.encoding);
    const auto n = rec.channel_messages.find(id);
    w.Key("messages")
        .Value(static_cast<long long>(n == rec.channel_messages.end() ? 0 : n->second));
    w.EndObject();
  }
  w.EndArray();
  w.Key("writers").BeginArray();
  const auto refused = RefusalsByWriter(rec);
  for (const auto& wr : rec.writers) {
    w.BeginObject().Key("topic").Value(wr.topic).Key("writer_guid").Value(wr.writer_guid);
    w.Key("participant_guid").Value(wr.participant_guid).Key("type_name").Value(wr.type_name);
    w.Key("participant").Value(wr.participant);
    w.Key("messages").Value(static_cast<long long>(wr.messages));
    w.Key("refused").BeginArray();
    const auto it = refused.find(wr.writer_guid);
    if (it != refused.end()) {
      for (const auto& r : it->second) w.Value(r);
    }
    w.EndArray().EndObject();
  }
  w.EndArray();
  w.Key("published_from").BeginArray();
  for (const auto& p : rec.published_sources) w.Value(p);
  w.EndArray();
  // Published, as the services' statistics files say, and in no file at all.
  w.Key("unrecorded_topics").BeginArray();
  for (const auto& [key, n] : rec.published) {
    if (rec.streams.count(key) > 0) continue;
    w.BeginObject().Key("topic").Value(key.first);
    w.Key("platform_id").Value(static_cast<long long>(key.second));
    w.Key("published").Value(static_cast<long long>(n)).EndObject();
  }
  w.EndArray();
  w.Key("topics").BeginArray();
  for (const auto& [key, s] : rec.streams) {
    const double span = Seconds(s.last_log_ns - s.first_log_ns);
    w.BeginObject().Key("topic").Value(key.first);
    w.Key("platform_id").Value(static_cast<long long>(key.second));
    w.Key("samples").Value(s.seq.samples).Key("lost").Value(s.seq.lost);
    w.Key("gaps").Value(s.seq.gaps).Key("duplicates").Value(s.seq.duplicates);
    w.Key("restarts").Value(s.seq.restarts);
    if (const auto missing = SamplesInNoFile(rec, key, s)) {
      w.Key("published").Value(static_cast<long long>(rec.published.at(key)));
      w.Key("in_no_file").Value(*missing);
      w.Key("in_no_file_at_the_ends").Value(*missing - s.seq.lost);
    }
    w.Key("first_log_time_ns").Value(static_cast<long long>(s.first_log_ns));
    w.Key("span_s").Value(span);
    w.Key("rate_hz").Value(span > 0 ? static_cast<double>(s.seq.samples - 1) / span : 0.0);
    w.Key("max_interval_s").Value(s.max_interval_s);
    w.EndObject();
  }
  w.EndArray();
  w.Key("platforms").BeginArray();
  for (const auto& p : platforms) {
    w.BeginObject().Key("platform_id").Value(static_cast<long long>(p.platform_id));
    w.Key("states").Value(p.states).Key("commands").Value(p.commands);
    w.Key("states_without_command").Value(p.states_without_command);
    w.Key("platform_time_start").Value(p.platform_time_start);
    w.Key("platform_time_end").Value(p.platform_time_end);
    w.Key("window_start").Value(p.window_start);
    if (std::isfinite(p.window_end)) w.Key("window_end").Value(p.window_end);
    w.Key("has_tracking").Value(p.has_tracking);
    // The tracking summary in stewart-sim's format (keys in docs/model.md).
    ScenarioConfig sc = scenario;
    sc.metrics_start = p.window_start;
    w.Key("summary").Raw(FormatSummaryJson(p.tracking, sc));
    w.Key("peak_applied_force").Value(p.peak_applied_force);
    w.Key("peak_leg_force").Array(p.peak_leg_force);
    w.Key("leg_length_min").Value(p.leg_length_min).Key("leg_length_max").Value(p.leg_length_max);
    w.Key("fk_failures").Value(p.fk_failures);
    w.Key("final_fault_bits").Value(static_cast<long long>(p.final_fault_bits));
    w.Key("mode_changes").BeginArray();
    for (const auto& m : p.mode_changes) {
      w.BeginObject().Key("platform_time").Value(m.platform_time);
      w.Key("mode").Value(PlatformModeName(m.mode));
      w.Key("fault_bits").Value(static_cast<long long>(m.fault_bits)).EndObject();
    }
    w.EndArray().EndObject();
  }
  w.EndArray();
  w.EndObject();
  return w.str() + "\n";
}

}  // namespace stewart::telemetry
