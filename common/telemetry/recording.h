#pragma once

// A recording (the recorder's MCAP file of protobuf messages) loaded for analysis: every
// message decoded into its protobuf type, grouped by platform id in file order, with each
// (topic, platform) stream's sequence accounting, and the run's metadata (config TOML and
// software version, which the recorder embeds).

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "common/mcap/mcap_reader.h"
#include "common/util/sequence_tracker.h"
#include "stewart.pb.h"

namespace stewart::telemetry {

template <typename T>
struct Stamped {
  std::uint64_t log_time_ns = 0;      // when the recorder took it (its wall clock)
  std::uint64_t publish_time_ns = 0;  // when it was published (its writer's wall clock)
  T msg;
};

struct PlatformData {
  std::vector<Stamped<msg::PlatformState>> states;
  std::vector<Stamped<msg::Reference>> references;
  std::vector<Stamped<msg::ActuatorCommand>> commands;
  std::vector<Stamped<msg::ControllerStatus>> statuses;
  std::vector<Stamped<msg::PoseDemand>> demands;
  std::vector<Stamped<msg::VehicleMotion>> vehicle_motion;
  std::vector<Stamped<msg::ModeRequest>> mode_requests;
  std::vector<Stamped<msg::PlatformMode>> modes;
  std::vector<Stamped<msg::SafetyEvent>> safety_events;
};

struct TopicStream {
  SequenceCounts seq;
  std::uint64_t first_log_ns = 0, last_log_ns = 0;
  double max_interval_s = 0.0;  // longest time between two consecutive samples
};

// A writer of a stewart_ topic the recorder saw (its "dds_writer" metadata records, or the
// channels it made per writer), with the messages recorded from it: for the service outputs
// read from telemetry batches, the messages of its participant's batches on that topic.
struct WriterSeen {
  std::string topic, writer_guid, participant_guid, type_name;
  std::string participant;  // its participant's USER_DATA: "stewart ROLE [identity=.. subject=..]"
  std::uint64_t first_seen_ns = 0;
  std::uint64_t messages = 0;
};

// One file of a set, as read.
struct RecordingFile {
  std::string path;
  bool ok = false, complete = false, truncated = false;
  std::string error;
  std::uint64_t messages = 0, chunks = 0;
  std::uint64_t first_log_ns = 0, last_log_ns = 0;  // 0: no messages
};

struct Recording {
  // Structure, for a set merged: ok and complete when every file is, truncated when any is,
  // error the first file's error (named), messages, chunks and metadata of all files; channels
  // renumbered across the set so that one writer's channel has one id in every file.
  mcap::ReadResult file;
  std::vector<RecordingFile> files;  // in set order
  std::string config_toml, config_source, software_version, loop;
  std::map<std::uint32_t, PlatformData> platforms;
  std::map<std::pair<std::string, std::uint32_t>, TopicStream> streams;  // (topic, platform)
  std::map<std::uint16_t, std::uint64_t> channel_messages;  // messages read per channel id
  std::vector<WriterSeen> writers;                          // by topic, then writer GUID
  std::uint64_t undecodable = 0;  // messages that did not parse as their channel's type
  std::uint64_t unknown_topic = 0;
  // What the services said they published, by (topic, platform): the "telemetry_published"
  // arrays of their statistics files beside the recording (ReadPublishedCounts), summed over
  // the files, which published_sources names. Empty when there are none.
  std::map<std::pair<std::string, std::uint32_t>, std::uint64_t> published;
  std::vector<std::string> published_sources;
};

// Reads the statistics files of the services (*.json holding a "telemetry_published" array,
// common/dds/telemetry.h) beside `files` into rec->published: "<service>.json" in a
// directory that holds only this recording (stewart-launch's run directory), or
// "<set>.<service>.json" beside the set (the compose deployment's /data). Then the samples in
// no file are known even where no later sample shows the gap (a run's tail after the
// recorder's final death, or its start before the first recorder). Other JSON files are not
// read as such; a malformed "telemetry_published" throws std::runtime_error naming its file.
void ReadPublishedCounts(const std::vector<std::string>& files, Recording* rec);

// The samples of `stream` (topic, platform) that the services published and no file holds
// (negative: more distinct samples recorded than the statistics say were published, as when a
// restarted service overwrote its file); nothing when no statistics file said.
std::optional<long long> SamplesInNoFile(const Recording& rec,
                                         const std::pair<std::string, std::uint32_t>& key,
                                         const TopicStream& stream);

// The six pose axes, in the order of every pose array, and the PlatformModeKind names, as the
// reports, tables and figures print them.
inline constexpr const char* kPoseAxisNames[6] = {"x", "y", "z", "roll", "pitch", "yaw"};
const char* PlatformModeName(int mode);  // "POWER_UP" ... "ESTOP", "UNKNOWN" out of range

// A repeated double field as a fixed-size vector (entries it lacks are 0).
template <int N, typename Repeated>
Eigen::Matrix<double, N, 1> FixedVector(const Repeated& r) {
  Eigen::Matrix<double, N, 1> v = Eigen::Matrix<double, N, 1>::Zero();
  for (int i = 0; i < N && i < r.size(); ++i) v[i] = r.Get(i);
  return v;
}

// Reads and decodes `path`. A file that is not MCAP or is corrupt gives file.ok == false and
// file.error; a truncated one is loaded up to its last complete record (file.truncated).
Recording LoadRecording(const std::string& path, const mcap::ReadOptions& options = {});
// A set of files (common/mcap/file_set.h, in that order) as one run: each writer's sequence
// numbers are followed across the files, so what no file holds is counted as lost.
Recording LoadRecording(const std::vector<std::string>& paths,
                        const mcap::ReadOptions& options = {});

// When a sample was taken (Stamped's times).
struct SampleTime {
  std::uint64_t log_time_ns = 0, publish_time_ns = 0;
};

// Where the loop's high-rate samples go instead of Recording::platforms, as they are read:
// a recording of any length in bounded memory (references, demands and vehicle motion are then
// counted in the streams but not kept; modes, mode requests and safety events are kept).
class SampleSink {
 public:
  virtual ~SampleSink() = default;
  // The run's metadata records, as they are read (stewart_run comes before any sample).
  virtual void Metadata(const std::string& name,
                        const std::map<std::string, std::string>& entries) = 0;
  virtual void State(const msg::PlatformState& s, const SampleTime& when) = 0;
  virtual void Status(const msg::ControllerStatus& s) = 0;
  virtual void Command(const msg::ActuatorCommand& c) = 0;
  virtual void Reference(const msg::Reference&) {}  // (not kept in the Recording either)
  virtual void VehicleMotion(const msg::VehicleMotion&, const SampleTime&) {}
};
Recording LoadRecording(const std::vector<std::string>& paths, SampleSink* sink);

// What a sink with one analyser per platform shares: the run's config text (the first
// stewart_run metadata's config_toml, "" without one: it comes before any sample), the platform
// it keeps (only_platform >= 0) or all, and each platform's analyser, made by `make` from the
// config text at the platform's first sample.
template <typename Analyser>
class PerPlatform {
 public:
  using Make =
      std::function<std::unique_ptr<Analyser>(std::uint32_t platform_id, const std::string& toml)>;
  PerPlatform(Make make, long long only_platform)
      : make_(std::move(make)), only_platform_(only_platform) {}
  // SampleSink::Metadata.
  void Metadata(const std::string& name, const std::map<std::string, std::string>& entries) {
    if (name != "stewart_run" || have_config_) return;
    const auto it = entries.find("config_toml");
    if (it != entries.end()) config_toml_ = it->second;
    have_config_ = true;
  }
  // Nothing for a platform not kept.
  Analyser* Of(std::uint32_t platform_id) {
    if (only_platform_ >= 0 && platform_id != static_cast<std::uint32_t>(only_platform_)) {
      return nullptr;
    }
    auto& a = analysers_[platform_id];
    if (!a) a = make_(platform_id, config_toml_);
    return a.get();
  }
  // By platform id.
  const std::map<std::uint32_t, std::unique_ptr<Analyser>>& all() const { return analysers_; }

 private:
  Make make_;
  long long only_platform_;
  std::string config_toml_;
  bool have_config_ = false;
  std::map<std::uint32_t, std::unique_ptr<Analyser>> analysers_;
};

// Every sample to both sinks, a first (e.g. an analysis and a join in the same pass).
class TeeSink final : public SampleSink {
 public:
  TeeSink(SampleSink* a, SampleSink* b) : a_(a), b_(b) {}
  void Metadata(const std::string& name,
                const std::map<std::string, std::string>& entries) override {
    a_->Metadata(name, entries);
    b_->Metadata(name, entries);
  }
  void State(const msg::PlatformState& s, const SampleTime& when) override {
    a_->State(s, when);
    b_->State(s, when);
  }
  void Status(const msg::ControllerStatus& s) override {
    a_->Status(s);
    b_->Status(s);
  }
  void Command(const msg::ActuatorCommand& c) override {
    a_->Command(c);
    b_->Command(c);
  }
  void Reference(const msg::Reference& r) override {
    a_->Reference(r);
    b_->Reference(r);
  }
  void VehicleMotion(const msg::VehicleMotion& m, const SampleTime& when) override {
    a_->VehicleMotion(m, when);
    b_->VehicleMotion(m, when);
  }

 private:
  SampleSink* a_;
  SampleSink* b_;
};

}  // namespace stewart::telemetry
