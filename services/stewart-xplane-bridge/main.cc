// stewart-xplane-bridge: for hosts that do not speak DDS. Receives X-Plane's UDP "DATA" output
// (groups 4 g-loads, 16 angular velocities, 17 attitude; see common/xplane/xplane_data.h) on
// a UDP port and publishes VehicleMotion for the cueing's washout. Malformed or truncated
// datagrams are counted and dropped with a log line; they never stop the bridge.

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <map>
#include <string>
#include <vector>

#include <spdlog/spdlog.h>

#include "common/config/stewart_config.h"
#include "common/dds/telemetry.h"
#include "common/dds/topics.h"
#include "common/dds/translate.h"
#include "common/security/identity.h"
#include "common/service/clock.h"
#include "common/service/service.h"
#include "common/service/udp_socket.h"
#include "common/util/json_writer.h"
#include "common/xplane/xplane_data.h"

namespace {

struct BridgeStats {
  long long datagrams = 0, published = 0, malformed = 0;
  uint64_t numbered = 0;  // VehicleMotion seqs used: 0 .. numbered − 1
  std::map<std::string, long long> reasons;
};

int RunBridge(const stewart::StewartConfig& c, const std::string& address, int port,
              stewart::StopSignal* stop, BridgeStats* stats) {
  stewart::UdpSocket sock(address, port);
  stewart::dds::Participant participant(c.service.domain,
                                        stewart::security::ServiceParticipantOptions(c, "host"));
  stewart::dds::Topics topics(participant);
  stewart::dds::Writer<stewart_msg_VehicleMotion> writer(
      participant, topics.vehicle_motion,
      // X-Plane sends DATA once per frame: at most ~1 kHz of history for a late recorder.
      stewart::dds::HostWriterQos(stewart::dds::kVehicleMotionTopic,
                                  stewart::HostHistoryDepth(c, 1000.0)));
  spdlog::info(
      "listening for X-Plane DATA on udp {}:{}, publishing VehicleMotion (platform {}, "
      "domain {})",
      address, port, c.service.platform_id, c.service.domain);
  stewart::NotifyReady();
  std::vector<std::uint8_t> buf(65536);
  std::vector<stewart::XPlaneGroup> groups;
  uint64_t seq = 0;
  while (!stop->stop_requested()) {
    pollfd p{sock.fd(), POLLIN, 0};
    const int ready = poll(&p, 1, 200);
    if (ready < 0 && errno != EINTR) {
      spdlog::error("poll: {}", std::strerror(errno));
      return 1;
    }
    if (ready <= 0) continue;
    const ssize_t n = recv(sock.fd(), buf.data(), buf.size(), 0);
    if (n < 0) continue;
    ++stats->datagrams;
    std::string error;
    stewart::XPlaneMotion m;
    if (!stewart::DecodeXPlaneData(buf.data(), static_cast<std::size_t>(n), &groups, &error) ||
        !stewart::ExtractXPlaneMotion(groups, c.washout.gravity, &m, &error)) {
      ++stats->malformed;
      const long long k = ++stats->reasons[error];
      if (k <= 5 || k % 1000 == 0) {
        spdlog::warn("dropped datagram {} ({} bytes): {} [{} so far]", stats->datagrams, n, error,
                     k);
      }
      continue;
    }
    stewart_msg_VehicleMotion v{};
    v.platform_id = c.service.platform_id;
    v.seq = seq++;
    v.stamp_ns = stewart::WallClockNs();
    stewart::dds::ToIdl(m.motion.specific_force, v.specific_force);
    stewart::dds::ToIdl(m.motion.angular_velocity, v.angular_velocity);
    stewart::dds::ToIdl(m.attitude, v.attitude);
    stats->numbered = seq;
    if (writer.Write(v) == DDS_RETCODE_OK) ++stats->published;
  }
  return 0;
}

// The statistics file: the datagrams and, as the services' statistics, the VehicleMotion
// seqs numbered (beside a recording, summary counts what is in no file).
std::string StatsJson(const stewart::StewartConfig& c, const BridgeStats& stats) {
  stewart::JsonWriter w;
  w.BeginObject().Key("datagrams").Value(stats.datagrams);
  w.Key("published").Value(stats.published).Key("malformed").Value(stats.malformed);
  w.Key("reasons").BeginObject();
  for (const auto& [why, n] : stats.reasons) w.Key(why).Value(n);
  w.EndObject();
  std::vector<stewart::dds::TelemetryPublished> numbered;
  if (stats.numbered > 0) {
    numbered.push_back({stewart::dds::kVehicleMotionTopic, c.service.platform_id, stats.numbered});
  }
  stewart::dds::WriteTelemetryPublished(&w, numbered);
  w.EndObject();
  return w.str();
}

}  // namespace

int main(int argc, char** argv) {
  stewart::ServiceMain service("stewart-xplane-bridge",
                               "X-Plane UDP DATA output -> VehicleMotion on DDS");
  std::string address = "127.0.0.1";
  int port = 49005;
  service.cli().add_option("--address", address,
                           "IPv4 address to receive on (X-Plane's data target)");
  service.cli().add_option("--port", port, "UDP port to receive on")->check(CLI::Range(1, 65535));
  BridgeStats stats;
  service.WriteStatistics("write datagram statistics (JSON) here at exit",
                          [&](const stewart::StewartConfig& c) { return StatsJson(c, stats); });
  return service.Run(argc, argv, [&](const stewart::StewartConfig& c) {
    int rc = 0;
    try {
      rc = RunBridge(c, address, port, service.stop(), &stats);
    } catch (const std::runtime_error& e) {
      spdlog::error("{}", e.what());
      rc = 1;
    }
    spdlog::info("{} datagrams: {} published, {} malformed", stats.datagrams, stats.published,
                 stats.malformed);
    return rc;
  });
}
