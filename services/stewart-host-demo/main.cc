// stewart-host-demo: a flight-simulator host stand-in. Publishes PoseDemand profiles at a
// chosen rate with timing jitter, and ModeRequests, as a host would.
//
// Profiles (pose demands around the neutral pose; some deliberately outside the envelope):
//   steps   0-1 s neutral; x +0.6 m (outside); y −0.25 m; roll +0.8 rad (outside);
//           heave +0.1 m; back to neutral — each held 2 s
//   sine    0.15 m surge at 0.5 Hz with 0.1 rad roll at 0.3 Hz
// --manoeuvre publishes VehicleMotion instead (aircraft body axes, for the washout): takeoff,
//   climb, turn, turbulence, touchdown (common/cueing/manoeuvres.h), then level flight
//   until --duration.
// --request sends one ModeRequest and exits.
// --summary FILE writes, at exit, the samples it published per topic ("telemetry_published", as
//   the services' statistics files): beside a recording, stewart-telemetry summary then counts
//   the host's samples that are in no file, as it does the services'.

#include <time.h>

#include <cmath>
#include <random>
#include <thread>
#include <vector>

#include <spdlog/spdlog.h>

#include "common/config/stewart_config.h"
#include "common/cueing/manoeuvres.h"
#include "common/dds/telemetry.h"
#include "common/dds/topics.h"
#include "common/dds/translate.h"
#include "common/security/identity.h"
#include "common/service/clock.h"
#include "common/service/service.h"
#include "common/util/json_writer.h"

namespace {

using stewart::Vector6d;

// The samples written per host topic (each writer numbers its samples from 0).
struct HostPublished {
  uint64_t pose_demands = 0, vehicle_motions = 0, mode_requests = 0;
};

// The statistics file: the samples written per topic, as the services' statistics (beside a
// recording, summary counts what is in no file).
std::string HostSummaryJson(const stewart::StewartConfig& c, const HostPublished& p) {
  std::vector<stewart::dds::TelemetryPublished> published;
  auto add = [&](const char* topic, uint64_t n) {
    if (n > 0) published.push_back({topic, c.service.platform_id, n});
  };
  add(stewart::dds::kPoseDemandTopic, p.pose_demands);
  add(stewart::dds::kVehicleMotionTopic, p.vehicle_motions);
  add(stewart::dds::kModeRequestTopic, p.mode_requests);
  stewart::JsonWriter w;
  w.BeginObject().Key("pose_demands").Value(static_cast<long long>(p.pose_demands));
  w.Key("vehicle_motions").Value(static_cast<long long>(p.vehicle_motions));
  w.Key("mode_requests").Value(static_cast<long long>(p.mode_requests));
  stewart::dds::WriteTelemetryPublished(&w, published);
  w.EndObject();
  return w.str();
}

Vector6d StepsProfile(const stewart::StewartConfig& c, double t) {
  Vector6d p = c.geometry.neutral_pose;
  const int phase = t < 1.0 ? 0 : 1 + static_cast<int>((t - 1.0) / 2.0);
  switch (phase) {
    case 1:
      p[stewart::kX] += 0.6;
      break;
    case 2:
      p[stewart::kY] -= 0.25;
      break;
    case 3:
      p[stewart::kRoll] += 0.8;
      break;
    case 4:
      p[stewart::kZ] += 0.1;
      break;
    default:
      break;
  }
  return p;
}

Vector6d SineProfile(const stewart::StewartConfig& c, double t) {
  Vector6d p = c.geometry.neutral_pose;
  p[stewart::kX] += 0.15 * std::sin(2.0 * M_PI * 0.5 * t);
  p[stewart::kRoll] += 0.1 * std::sin(2.0 * M_PI * 0.3 * t);
  return p;
}

// Sends a mode request and repeats it every 100 ms until the platform's published mode shows
// it was taken (a request written before the plant's reader is discovered is lost: mode
// requests are read volatile on purpose: the history this writer keeps goes to a recorder that
// joins late, never to a plant). Returns 0 when acknowledged, 1 on timeout.
int Request(const stewart::StewartConfig& c, const std::string& what, stewart::StopSignal* stop,
            uint64_t* written) {
  using stewart::dds::Role;
  // Mode requests are the operator's (docs/security.md): a host identity may not publish them,
  // so --request runs as the platform's operator (operator-<platform_id> unless --identity).
  stewart::dds::Participant participant(
      c.service.domain, stewart::security::ServiceParticipantOptions(c, "operator"));
  stewart::dds::Topics topics(participant);
  stewart::dds::Writer<stewart_msg_ModeRequest> w(
      participant, topics.mode_request,
      stewart::dds::HostWriterQos(stewart::dds::kModeRequestTopic,
                                  stewart::HostHistoryDepth(c, 10.0)));  // every 100 ms
  stewart::dds::Reader<stewart_msg_PlatformMode> modes(
      participant, topics.platform_mode,
      stewart::dds::TopicQos(stewart::dds::kPlatformModeTopic, Role::kControl));
  stewart::NotifyReady();
  stewart_msg_ModeRequest r{};
  r.platform_id = c.service.platform_id;
  r.request = what == "engage"  ? stewart_msg_REQUEST_ENGAGE
              : what == "park"  ? stewart_msg_REQUEST_PARK
              : what == "estop" ? stewart_msg_REQUEST_ESTOP
                                : stewart_msg_REQUEST_RESET;
  auto taken = [&](stewart_msg_PlatformModeKind m) {
    switch (r.request) {
      case stewart_msg_REQUEST_ENGAGE:
        return m == stewart_msg_MODE_ENGAGING || m == stewart_msg_MODE_ENGAGED;
      case stewart_msg_REQUEST_PARK:
        return m == stewart_msg_MODE_PARKING || m == stewart_msg_MODE_IDLE;
      case stewart_msg_REQUEST_ESTOP:
        return m == stewart_msg_MODE_ESTOP;
      default:
        return m == stewart_msg_MODE_IDLE || m == stewart_msg_MODE_PARKING;
    }
  };
  std::vector<stewart_msg_PlatformMode> samples;
  std::vector<dds_sample_info_t> infos;
  for (int attempt = 0; attempt < 150 && !stop->stop_requested(); ++attempt) {
    r.seq = static_cast<uint64_t>(attempt);
    r.stamp_ns = stewart::WallClockNs();
    if (w.Write(r) != DDS_RETCODE_OK) spdlog::warn("{} request {} not written", what, r.seq);
    *written = r.seq + 1;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    modes.Take(&samples, &infos, 16);
    for (const auto& m : samples) {
      if (m.platform_id == c.service.platform_id && taken(m.mode)) {
        spdlog::info("{} taken by platform {} after {} request(s)", what, c.service.platform_id,
                     attempt + 1);
        return 0;
      }
    }
  }
  spdlog::error("platform {} did not take the {} request within 15 s", c.service.platform_id, what);
  return 1;
}

// VehicleMotion for a canned manoeuvre at `rate` with timing jitter; the attitude field is
// the integral of the body rates (small-angle), for the record.
int PublishManoeuvre(const stewart::StewartConfig& c, const stewart::dds::Participant& participant,
                     const stewart::dds::Topics& topics, const std::string& name, double rate,
                     double jitter, double duration, std::mt19937* rng, stewart::StopSignal* stop,
                     uint64_t* written) {
  stewart::dds::Writer<stewart_msg_VehicleMotion> writer(
      participant, topics.vehicle_motion,
      stewart::dds::HostWriterQos(stewart::dds::kVehicleMotionTopic,
                                  stewart::HostHistoryDepth(c, rate)));
  stewart::NotifyReady();
  for (int i = 0; i < 500 && writer.MatchedReaders() == 0 && !stop->stop_requested(); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  const stewart::Manoeuvre m = stewart::ParseManoeuvre(name);
  std::uniform_real_distribution<double> j(-jitter, jitter);
  const auto start = std::chrono::steady_clock::now();
  Eigen::Vector3d attitude = Eigen::Vector3d::Zero();
  uint64_t seq = 0;
  for (double t = 0.0; t < duration && !stop->stop_requested();
       t = static_cast<double>(seq) / rate) {
    std::this_thread::sleep_until(start +
                                  std::chrono::duration<double>(std::max(0.0, t + j(*rng))));
    const stewart::VehicleMotionSample s = stewart::ManoeuvreAt(m, t);
    attitude += s.angular_velocity / rate;
    stewart_msg_VehicleMotion v{};
    v.platform_id = c.service.platform_id;
    v.seq = seq++;
    v.stamp_ns = stewart::WallClockNs();
    v.platform_time = t;
    stewart::dds::ToIdl(s.specific_force, v.specific_force);
    stewart::dds::ToIdl(s.angular_velocity, v.angular_velocity);
    stewart::dds::ToIdl(attitude, v.attitude);
    if (writer.Write(v) != DDS_RETCODE_OK) spdlog::warn("vehicle motion {} not written", v.seq);
    *written = seq;
  }
  spdlog::info("published {} vehicle-motion samples of \"{}\" at {} Hz", seq, name, rate);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  stewart::ServiceMain service("stewart-host-demo",
                               "publishes PoseDemand profiles and ModeRequests like a host");
  CLI::App& app = service.cli();
  stewart::StopSignal& stop = *service.stop();
  std::string profile = "steps", request, manoeuvre;
  double rate = 50.0, jitter = 0.005, duration = 11.0;
  unsigned seed = 1;
  bool engage = false;
  app.add_option("--profile", profile, "pose demand profile")
      ->check(CLI::IsMember({"steps", "sine"}));
  app.add_option("--manoeuvre", manoeuvre,
                 "publish VehicleMotion for a canned manoeuvre instead of pose demands")
      ->check(CLI::IsMember(stewart::ManoeuvreNames()));
  app.add_option("--rate", rate, "demand rate (Hz)")->check(CLI::Range(1.0, 1000.0));
  app.add_option("--jitter", jitter, "uniform timing jitter, ± seconds")
      ->check(CLI::Range(0.0, 0.1));
  app.add_option("--duration", duration, "seconds of demands")->check(CLI::PositiveNumber);
  app.add_option("--seed", seed, "jitter random seed");
  app.add_flag("--engage", engage, "request ENGAGE before the first demand");
  app.add_option("--request", request, "send one mode request and exit")
      ->check(CLI::IsMember({"engage", "park", "estop", "reset"}));
  HostPublished published;  // written however the run ends
  service.WriteStatistics(
      "write the samples published per topic (JSON) here at exit",
      [&](const stewart::StewartConfig& c) { return HostSummaryJson(c, published); });
  return service.Run(argc, argv, [&](const stewart::StewartConfig& c) {
    if (!request.empty()) return Request(c, request, &stop, &published.mode_requests);
    if (engage && c.security.enabled) {
      // A host identity may not request modes (docs/security.md), and Cyclone gives every
      // participant of a process on one domain the permissions of the first: the operator
      // engages from a process of its own.
      spdlog::error(
          "--engage with --secure: a host may not request modes; engage as the "
          "operator: stewart-host-demo --secure DIR --request engage");
      return 2;
    }
    stewart::dds::Participant participant(c.service.domain,
                                          stewart::security::ServiceParticipantOptions(c, "host"));
    stewart::dds::Topics topics(participant);
    stewart::dds::Writer<stewart_msg_PoseDemand> writer(
        participant, topics.pose_demand,
        stewart::dds::HostWriterQos(stewart::dds::kPoseDemandTopic,
                                    stewart::HostHistoryDepth(c, rate)));
    stewart::NotifyReady();
    for (int i = 0; i < 500 && writer.MatchedReaders() == 0 && !stop.stop_requested(); ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    if (engage && Request(c, "engage", &stop, &published.mode_requests) != 0) return 1;
    std::mt19937 rng(seed);
    if (!manoeuvre.empty()) {
      return PublishManoeuvre(c, participant, topics, manoeuvre, rate, jitter, duration, &rng,
                              &stop, &published.vehicle_motions);
    }
    std::uniform_real_distribution<double> j(-jitter, jitter);
    const auto start = std::chrono::steady_clock::now();
    uint64_t seq = 0;
    for (double t = 0.0; t < duration && !stop.stop_requested();
         t = static_cast<double>(seq) / rate) {
      std::this_thread::sleep_until(start +
                                    std::chrono::duration<double>(std::max(0.0, t + j(rng))));
      stewart_msg_PoseDemand d{};
      d.platform_id = c.service.platform_id;
      d.seq = seq++;
      d.stamp_ns = stewart::WallClockNs();
      stewart::dds::ToIdl(profile == "sine" ? SineProfile(c, t) : StepsProfile(c, t), d.pose);
      if (writer.Write(d) != DDS_RETCODE_OK) spdlog::warn("pose demand {} not written", d.seq);
      published.pose_demands = seq;
    }
    spdlog::info("published {} pose demands at {} Hz (jitter ±{} ms)", seq, rate, jitter * 1e3);
    return 0;
  });
}
