#include "common/telemetry/recording.h"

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

}  // namespace

const char* PlatformModeName(int mode) {
  static constexpr const char* kNames[7] = {"POWER_UP", "IDLE",  "ENGAGING", "ENGAGED",
                                            "PARKING",  "FAULT", "ESTOP"};
  return mode >= 0 && mode < 7 ? kNames[mode] : "UNKNOWN";
}

Recording LoadRecording(const std::string& path, const mcap::ReadOptions& options) {
  Recording rec;
  std::map<std::pair<std::string, std::uint32_t>, SequenceTracker> trackers;
  rec.file = mcap::ReadMcapFile(
      path,
      [&](const mcap::Channel& ch, const mcap::Message& m) {
        ++rec.channel_messages[ch.id];
        std::uint32_t platform = 0;
        std::uint64_t seq = 0;
        bool ok = false;
        const std::string& t = ch.topic;
        if (t == "stewart_platform_state") {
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
        const auto key = std::make_pair(t, platform);
        trackers[key].Add(seq);
        TopicStream& s = rec.streams[key];
        if (s.last_log_ns != 0) {
          const double gap = static_cast<double>(m.log_time - s.last_log_ns) * 1e-9;
          if (m.log_time > s.last_log_ns && gap > s.max_interval_s) s.max_interval_s = gap;
        } else {
          s.first_log_ns = m.log_time;
        }
        s.last_log_ns = m.log_time;
      },
      options);
  for (const auto& [key, tracker] : trackers) rec.streams[key].seq = tracker.counts();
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

}  // namespace stewart::telemetry
