#include "services/stewart-telemetry/report.h"

#include <algorithm>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <set>
#include <sstream>
#include <stdexcept>

#include <fmt/printf.h>
#include <google/protobuf/descriptor.h>
#include <google/protobuf/dynamic_message.h>
#include <google/protobuf/message.h>

#include "common/config/stewart_config.h"
#include "common/sim/summary_json.h"
#include "common/util/durations.h"
#include "common/util/json_writer.h"

namespace stewart::telemetry {
namespace {

const auto& kAxes = kPoseAxisNames;

// printf-style, of any length (fmt's printf: type-safe; a conversion that does not fit its
// argument throws fmt::format_error instead of printing garbage).
template <typename... Args>
std::string Format(const char* format, const Args&... args) {
  return fmt::sprintf(format, args...);
}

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

namespace {

// CSV column names of one message type, arrays expanded using the first message's sizes.
std::vector<std::string> Columns(const google::protobuf::Message& m) {
  std::vector<std::string> cols{"log_time_s"};
  const auto* d = m.GetDescriptor();
  const auto* r = m.GetReflection();
  for (int i = 0; i < d->field_count(); ++i) {
    const auto* f = d->field(i);
    if (!f->is_repeated()) {
      cols.push_back(f->name());
      continue;
    }
    const int n = r->FieldSize(m, f);
    const bool legs = f->name().find("leg") != std::string::npos;
    for (int k = 0; k < n; ++k) {
      if (!legs && n == 6) {
        cols.push_back(f->name() + "_" + kAxes[k]);
      } else if (!legs && n == 3) {
        cols.push_back(f->name() + "_" + "xyz"[k]);
      } else {
        cols.push_back(f->name() + "_" + std::to_string(k + 1));
      }
    }
  }
  return cols;
}

void AppendValue(std::string* line, const google::protobuf::Message& m,
                 const google::protobuf::FieldDescriptor* f, int index) {
  using FD = google::protobuf::FieldDescriptor;
  const auto* r = m.GetReflection();
  const bool rep = f->is_repeated();
  char buf[40];
  switch (f->cpp_type()) {
    case FD::CPPTYPE_DOUBLE:
      std::snprintf(buf, sizeof buf, "%.17g",
                    rep ? r->GetRepeatedDouble(m, f, index) : r->GetDouble(m, f));
      break;
    case FD::CPPTYPE_FLOAT:
      std::snprintf(
          buf, sizeof buf, "%.9g",
          static_cast<double>(rep ? r->GetRepeatedFloat(m, f, index) : r->GetFloat(m, f)));
      break;
    case FD::CPPTYPE_UINT64:
      std::snprintf(buf, sizeof buf, "%" PRIu64,
                    rep ? r->GetRepeatedUInt64(m, f, index) : r->GetUInt64(m, f));
      break;
    case FD::CPPTYPE_INT64:
      std::snprintf(buf, sizeof buf, "%" PRId64,
                    rep ? r->GetRepeatedInt64(m, f, index) : r->GetInt64(m, f));
      break;
    case FD::CPPTYPE_UINT32:
      std::snprintf(buf, sizeof buf, "%" PRIu32,
                    rep ? r->GetRepeatedUInt32(m, f, index) : r->GetUInt32(m, f));
      break;
    case FD::CPPTYPE_INT32:
      std::snprintf(buf, sizeof buf, "%" PRId32,
                    rep ? r->GetRepeatedInt32(m, f, index) : r->GetInt32(m, f));
      break;
    case FD::CPPTYPE_BOOL:
      std::snprintf(buf, sizeof buf, "%d",
                    (rep ? r->GetRepeatedBool(m, f, index) : r->GetBool(m, f)) ? 1 : 0);
      break;
    case FD::CPPTYPE_ENUM:  // a name of any length
      line->append((rep ? r->GetRepeatedEnum(m, f, index) : r->GetEnum(m, f))->name());
      return;
    default:
      buf[0] = '\0';
      break;
  }
  line->append(buf);
}

}  // namespace

std::vector<std::string> ExportTopics(const std::vector<std::string>& paths, const std::string& dir,
                                      const std::vector<std::string>& topics, double start_s,
                                      double end_s) {
  struct Out {
    std::unique_ptr<std::ofstream> file;
    std::size_t columns = 0;
  };
  std::map<std::pair<std::string, std::uint32_t>, Out> outs;
  std::vector<std::string> written;
  const auto* pool = google::protobuf::DescriptorPool::generated_pool();
  auto* factory = google::protobuf::MessageFactory::generated_factory();
  std::map<std::string, std::unique_ptr<google::protobuf::Message>> prototypes;  // by type
  std::uint64_t first = 0;
  bool have_first = false;
  for (const std::string& path : paths) {
    const mcap::ReadResult r =
        mcap::ReadMcapFile(path, [&](const mcap::Channel& ch, const mcap::Message& m) {
          if (!have_first) {
            first = m.log_time;
            have_first = true;
          }
          const double t = NsToSeconds(m.log_time - first);
          if (t < start_s || t > end_s) return;
          if (!topics.empty() && std::find(topics.begin(), topics.end(), ch.topic) == topics.end())
            return;
          auto it = ch.metadata.find("proto_type");
          const std::string type = it == ch.metadata.end() ? "" : it->second;
          auto& proto = prototypes[type];
          if (!proto) {
            const auto* d = pool->FindMessageTypeByName(type);
            if (d == nullptr) return;  // not one of ours: skipped
            proto.reset(factory->GetPrototype(d)->New());
          }
          if (!proto->ParseFromString(m.data)) return;
          const auto* d = proto->GetDescriptor();
          const auto* pid_field = d->FindFieldByName("platform_id");
          const std::uint32_t pid =
              pid_field ? proto->GetReflection()->GetUInt32(*proto, pid_field) : 0;
          Out& out = outs[{ch.topic, pid}];
          if (!out.file) {
            const std::string name = dir + "/" + ch.topic + "_p" + std::to_string(pid) + ".csv";
            out.file = std::make_unique<std::ofstream>(name);
            if (!*out.file) throw std::runtime_error(name + ": cannot write");
            written.push_back(name);
            const auto cols = Columns(*proto);
            out.columns = cols.size();
            std::string header;
            for (std::size_t i = 0; i < cols.size(); ++i) header += (i ? "," : "") + cols[i];
            *out.file << header << "\n";
          }
          std::string line;
          char buf[32];
          std::snprintf(buf, sizeof buf, "%.9f", t);
          line = buf;
          for (int i = 0; i < d->field_count(); ++i) {
            const auto* f = d->field(i);
            const int n = f->is_repeated() ? proto->GetReflection()->FieldSize(*proto, f) : 1;
            for (int k = 0; k < n; ++k) {
              line.push_back(',');
              AppendValue(&line, *proto, f, f->is_repeated() ? k : -1);
            }
          }
          *out.file << line << "\n";
        });
    if (!r.ok) throw std::runtime_error(path + ": " + r.error);
  }
  return written;
}

JoinedCsvWriter::JoinedCsvWriter(const std::string& file, double start_s, double end_s)
    : file_(file), start_s_(start_s), end_s_(end_s), out_(file) {
  if (!out_) throw std::runtime_error(file + ": cannot write");
  out_ << "t_s,seq";
  for (const char* group : {"pose", "pose_ref", "error", "sliding"}) {
    for (const char* a : kAxes) out_ << "," << group << "_" << a;
  }
  for (const char* group : {"command_force", "applied_force", "leg_length"}) {
    for (int i = 1; i <= 6; ++i) out_ << "," << group << "_" << i;
  }
  out_ << ",has_reference,has_status,has_command,mode,fault_bits\n";
}

void JoinedCsvWriter::Add(const JoinedRow& r) {
  if (r.t < start_s_ || r.t > end_s_) return;
  t_min_ = std::min(t_min_, r.t);
  t_max_ = std::max(t_max_, r.t);
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9f", r.t);
  out_ << buf << "," << r.seq;
  for (const Vector6d* v :
       {&r.pose, &r.pose_ref, &r.error, &r.sliding, &r.command, &r.applied, &r.leg_length}) {
    for (int i = 0; i < 6; ++i) {
      std::snprintf(buf, sizeof buf, ",%.17g", (*v)[i]);
      out_ << buf;
    }
  }
  out_ << "," << r.has_reference << "," << r.has_status << "," << r.has_command << ","
       << PlatformModeName(r.mode) << "," << r.fault_bits << "\n";
}

void JoinedCsvWriter::Close() {
  out_.close();
  if (!out_) throw std::runtime_error(file_ + ": write failed (disk full?)");
}

std::string JoinedTables::Name(std::uint32_t platform_id) {
  return "platform_" + std::to_string(platform_id);
}

JoinedCsvWriter& JoinedTables::Of(std::uint32_t platform_id) {
  auto& w = tables_[platform_id];
  if (!w) {
    w = std::make_unique<JoinedCsvWriter>(dir_ + "/" + Name(platform_id) + ".csv", start_s_,
                                          end_s_);
  }
  return *w;
}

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
