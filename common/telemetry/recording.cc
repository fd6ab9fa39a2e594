#include "common/telemetry/recording.h"

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <sstream>
#include <stdexcept>
#include <tuple>

#include "common/mcap/file_set.h"
#include "common/util/durations.h"
#include "common/util/json_reader.h"

namespace stewart::telemetry {
namespace {

// Decodes m as the element type of `PlatformData::*member` and appends it to its platform.
template <typename T>
bool Decode(const mcap::Message& m, std::vector<Stamped<T>> PlatformData::*member, Recording* rec,
            std::uint32_t* platform, std::uint64_t* seq) {
  Stamped<T> s;
  s.log_time_ns = m.log_time;
  s.publish_time_ns = m.publish_time;
  if (!s.msg.ParseFromString(m.data)) return false;
  *platform = s.msg.platform_id();
  *seq = s.msg.seq();
  (rec->platforms[*platform].*member).push_back(std::move(s));
  return true;
}

std::string Get(const std::map<std::string, std::string>& m, const char* key) {
  const auto it = m.find(key);
  return it == m.end() ? std::string() : it->second;
}

// rec->writers from the "dds_writer" metadata records and the channels' writer metadata,
// with the messages of each writer's channels.
void AttributeWriters(Recording* rec) {
  std::map<std::pair<std::string, std::string>, WriterSeen> by_key;  // (topic, writer GUID)
  for (const auto& [name, entries] : rec->file.metadata) {
    if (name != "dds_writer") continue;
    WriterSeen w;
    w.topic = Get(entries, "topic");
    w.writer_guid = Get(entries, "writer_guid");
    w.participant_guid = Get(entries, "participant_guid");
    w.type_name = Get(entries, "type_name");
    w.participant = Get(entries, "participant");
    w.first_seen_ns = std::strtoull(Get(entries, "first_seen_ns").c_str(), nullptr, 10);
    by_key.emplace(std::make_pair(w.topic, w.writer_guid), w);
  }
  for (const auto& [id, ch] : rec->file.channels) {
    const auto n = rec->channel_messages.find(id);
    const std::uint64_t messages = n == rec->channel_messages.end() ? 0 : n->second;
    const std::string direct = Get(ch.metadata, "dds_writer_guid");
    const std::string participant = Get(ch.metadata, "dds_participant_guid");
    if (!direct.empty()) {
      WriterSeen& w = by_key[{ch.topic, direct}];
      w.topic = ch.topic;
      w.writer_guid = direct;
      if (w.participant_guid.empty()) w.participant_guid = participant;
      w.messages += messages;
    } else if (!participant.empty()) {
      // A telemetry batch channel: the participant's writer of the topic itself.
      bool found = false;
      for (auto& [key, w] : by_key) {
        if (key.first == ch.topic && w.participant_guid == participant) {
          w.messages += messages;
          found = true;
          break;
        }
      }
      if (!found) {
        WriterSeen& w = by_key[{ch.topic, "?" + participant}];
        w.topic = ch.topic;
        w.writer_guid = "?";
        w.participant_guid = participant;
        w.messages += messages;
      }
    }
  }
  for (auto& [key, w] : by_key) rec->writers.push_back(std::move(w));
}

}  // namespace

const char* PlatformModeName(int mode) {
  static constexpr const char* kNames[7] = {"POWER_UP", "IDLE",  "ENGAGING", "ENGAGED",
                                            "PARKING",  "FAULT", "ESTOP"};
  return mode >= 0 && mode < 7 ? kNames[mode] : "UNKNOWN";
}

Recording LoadRecording(const std::string& path, const mcap::ReadOptions& options) {
  return LoadRecording(std::vector<std::string>{path}, options);
}

namespace {

Recording Load(const std::vector<std::string>& paths, const mcap::ReadOptions& options,
               SampleSink* sink) {
  Recording rec;
  // With a sink: one decoded message of each streamed type, reused.
  msg::PlatformState state;
  msg::ControllerStatus status;
  msg::ActuatorCommand command;
  msg::Reference reference;
  msg::PoseDemand demand;
  msg::VehicleMotion motion;
  auto stream = [&](auto* m, const mcap::Message& raw, std::uint32_t* platform,
                    std::uint64_t* seq) {
    if (!m->ParseFromString(raw.data)) return false;
    *platform = m->platform_id();
    *seq = m->seq();
    return true;
  };
  rec.file.ok = true;
  rec.file.complete = !paths.empty();
  // Sequence numbers per writer: (topic, platform, channel); summed per (topic, platform).
  std::map<std::tuple<std::string, std::uint32_t, std::uint16_t>, SequenceTracker> trackers;
  // One id per channel across the set: a channel is its topic and its metadata (the writer).
  std::map<std::pair<std::string, std::map<std::string, std::string>>, std::uint16_t> global;
  for (const std::string& path : paths) {
    RecordingFile file;
    file.path = path;
    std::map<std::uint16_t, std::uint16_t> local_to_global;
    auto global_id = [&](const mcap::Channel& ch) {
      const auto it = local_to_global.find(ch.id);
      if (it != local_to_global.end()) return it->second;
      const auto [g, added] =
          global.try_emplace({ch.topic, ch.metadata}, static_cast<std::uint16_t>(global.size()));
      if (added) {
        mcap::Channel renumbered = ch;
        renumbered.id = g->second;
        rec.file.channels[g->second] = renumbered;
      }
      local_to_global[ch.id] = g->second;
      return g->second;
    };
    mcap::ReadResult r = mcap::ReadMcapFile(
        path,
        [&](const mcap::Channel& ch, const mcap::Message& m) {
          const std::uint16_t id = global_id(ch);
          ++rec.channel_messages[id];
          if (file.first_log_ns == 0) file.first_log_ns = m.log_time;
          file.last_log_ns = std::max(file.last_log_ns, m.log_time);
          std::uint32_t platform = 0;
          std::uint64_t seq = 0;
          bool ok = false;
          const std::string& t = ch.topic;
          const SampleTime when{m.log_time, m.publish_time};
          if (sink != nullptr && t == "stewart_platform_state") {
            if ((ok = stream(&state, m, &platform, &seq))) sink->State(state, when);
          } else if (sink != nullptr && t == "stewart_controller_status") {
            if ((ok = stream(&status, m, &platform, &seq))) sink->Status(status);
          } else if (sink != nullptr && t == "stewart_actuator_cmd") {
            if ((ok = stream(&command, m, &platform, &seq))) sink->Command(command);
          } else if (sink != nullptr && t == "stewart_reference") {
            if ((ok = stream(&reference, m, &platform, &seq))) sink->Reference(reference);
          } else if (sink != nullptr && t == "stewart_pose_demand") {
            ok = stream(&demand, m, &platform, &seq);
          } else if (sink != nullptr && t == "stewart_vehicle_motion") {
            if ((ok = stream(&motion, m, &platform, &seq))) sink->VehicleMotion(motion, when);
          } else if (t == "stewart_platform_state") {
            ok = Decode(m, &PlatformData::states, &rec, &platform, &seq);
          } else if (t == "stewart_reference") {
            ok = Decode(m, &PlatformData::references, &rec, &platform, &seq);
          } else if (t == "stewart_actuator_cmd") {
            ok = Decode(m, &PlatformData::commands, &rec, &platform, &seq);
          } else if (t == "stewart_controller_status") {
            ok = Decode(m, &PlatformData::statuses, &rec, &platform, &seq);
          } else if (t == "stewart_pose_demand") {
            ok = Decode(m, &PlatformData::demands, &rec, &platform, &seq);
          } else if (t == "stewart_vehicle_motion") {
            ok = Decode(m, &PlatformData::vehicle_motion, &rec, &platform, &seq);
          } else if (t == "stewart_mode_request") {
            ok = Decode(m, &PlatformData::mode_requests, &rec, &platform, &seq);
          } else if (t == "stewart_platform_mode") {
            ok = Decode(m, &PlatformData::modes, &rec, &platform, &seq);
          } else if (t == "stewart_safety_event") {
            ok = Decode(m, &PlatformData::safety_events, &rec, &platform, &seq);
          } else {
            ++rec.unknown_topic;
            return;
          }
          if (!ok) {
            ++rec.undecodable;
            return;
          }
          rec.platforms[platform];  // a platform the recording holds, its samples streamed or not
          const auto key = std::make_pair(t, platform);
          trackers[std::make_tuple(t, platform, id)].Add(seq);
          TopicStream& s = rec.streams[key];
          if (s.last_log_ns != 0) {
            const double gap = NsToSeconds(m.log_time - s.last_log_ns);
            if (m.log_time > s.last_log_ns && gap > s.max_interval_s) s.max_interval_s = gap;
          } else {
            s.first_log_ns = m.log_time;
          }
          s.last_log_ns = m.log_time;
        },
        options);
    for (const auto& [id, channel] : r.channels) global_id(channel);  // channels without messages
    file.ok = r.ok;
    file.complete = r.complete;
    file.truncated = r.truncated;
    file.error = r.error;
    file.messages = r.message_count;
    file.chunks = r.chunks.size();
    if (!r.ok && rec.file.ok) {
      rec.file.ok = false;
      rec.file.error = paths.size() > 1 ? path + ": " + r.error : r.error;
    }
    if (r.truncated && rec.file.error.empty()) {
      rec.file.error = paths.size() > 1 ? path + ": " + r.error : r.error;
    }
    rec.file.truncated = rec.file.truncated || r.truncated;
    rec.file.complete = rec.file.complete && r.complete;
    rec.file.message_count += r.message_count;
    rec.file.last_good_offset = r.last_good_offset;
    if (rec.file.library.empty()) rec.file.library = r.library;
    rec.file.profile = r.profile;
    for (auto& [id, schema] : r.schemas) rec.file.schemas.emplace(id, schema);
    for (auto& m : r.metadata) rec.file.metadata.push_back(std::move(m));
    for (auto& c : r.chunks) rec.file.chunks.push_back(c);
    for (auto& c : r.chunk_indexes) rec.file.chunk_indexes.push_back(std::move(c));
    if (paths.size() == 1) {
      rec.file.has_statistics = r.has_statistics;
      rec.file.statistics = r.statistics;
    }
    rec.files.push_back(std::move(file));
  }
  for (const auto& [key, tracker] : trackers) {
    rec.streams[{std::get<0>(key), std::get<1>(key)}].seq += tracker.counts();
  }
  AttributeWriters(&rec);
  for (const auto& [name, entries] : rec.file.metadata) {
    if (name != "stewart_run") continue;
    auto get = [&](const char* k) {
      auto it = entries.find(k);
      return it == entries.end() ? std::string() : it->second;
    };
    rec.config_toml = get("config_toml");
    rec.config_source = get("config_source");
    rec.software_version = get("software_version");
    rec.loop = get("loop");
  }
  return rec;
}

}  // namespace

Recording LoadRecording(const std::vector<std::string>& paths, const mcap::ReadOptions& options) {
  return Load(paths, options, nullptr);
}

Recording LoadRecording(const std::vector<std::string>& paths, SampleSink* sink) {
  mcap::ReadOptions options;
  options.on_metadata = [sink](const std::string& name,
                               const std::map<std::string, std::string>& entries) {
    sink->Metadata(name, entries);
  };
  return Load(paths, options, sink);
}

void ReadPublishedCounts(const std::vector<std::string>& files, Recording* rec) {
  // The sets read, by directory.
  std::map<std::filesystem::path, std::set<std::string>> sets;
  for (const auto& f : files) {
    sets[std::filesystem::absolute(f).parent_path()].insert(mcap::FileSetStem(f));
  }
  constexpr std::uintmax_t kMaxStatisticsBytes = 16u << 20;  // a statistics file is small
  for (const auto& [dir, stems] : sets) {
    std::error_code ec;
    std::set<std::string> stems_here;  // of every recording in the directory
    std::vector<std::filesystem::path> json;
    for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
      if (!e.is_regular_file(ec)) continue;
      if (e.path().extension() == ".mcap") stems_here.insert(mcap::FileSetStem(e.path()));
      if (e.path().extension() == ".json" && e.file_size(ec) <= kMaxStatisticsBytes) {
        json.push_back(e.path());
      }
    }
    // Whose statistics a file holds, by its name: "<set>.<service>.json" (the compose
    // deployment's /data, many runs side by side) is the set's; "<service>.json" (a
    // stewart-launch run directory) is the only recording's in its directory, and nobody's
    // where there are several.
    auto ours = [&](const std::filesystem::path& p) {
      const std::string name = p.stem().string();
      if (name.find('.') == std::string::npos) return stems_here.size() == 1;
      return std::any_of(stems.begin(), stems.end(),
                         [&](const std::string& s) { return name.starts_with(s + "."); });
    };
    std::vector<std::filesystem::path> stats;
    std::copy_if(json.begin(), json.end(), std::back_inserter(stats), ours);
    std::sort(stats.begin(), stats.end());
    for (const auto& path : stats) {
      std::ifstream in(path);
      std::ostringstream text;
      text << in.rdbuf();
      JsonValue v;
      try {
        v = JsonValue::Parse(text.str());
      } catch (const std::exception&) {
        continue;  // not a statistics file of ours
      }
      if (v.type() != JsonValue::Type::kObject || !v.has("telemetry_published")) continue;
      try {
        for (const auto& p : v["telemetry_published"].array()) {
          const double platform = p["platform_id"].number(), samples = p["samples"].number();
          if (!(platform >= 0 && platform <= 4294967295.0 && samples >= 0 && samples < 9e15)) {
            throw std::invalid_argument("a platform_id or samples out of range");
          }
          rec->published[{p["topic"].string(), static_cast<std::uint32_t>(platform)}] +=
              static_cast<std::uint64_t>(samples);
        }
      } catch (const std::exception& e) {
        throw std::runtime_error(path.string() + ": telemetry_published: " + e.what());
      }
      rec->published_sources.push_back(path.string());
    }
  }
}

std::optional<long long> SamplesInNoFile(const Recording& rec,
                                         const std::pair<std::string, std::uint32_t>& key,
                                         const TopicStream& stream) {
  const auto it = rec.published.find(key);
  if (it == rec.published.end()) return std::nullopt;
  // Distinct samples recorded: a duplicate (a lockstep re-publish) is one sample published.
  return static_cast<long long>(it->second) - (stream.seq.samples - stream.seq.duplicates);
}

}  // namespace stewart::telemetry
