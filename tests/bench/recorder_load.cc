// recorder_load: a synthetic domain for the recorder benchmark (deploy/bench-recorder.sh).
// Publishes, for P platforms at R Hz for D seconds on absolute deadlines, what one running
// platform publishes each period: PlatformState, Reference, ActuatorCommand and
// ControllerStatus, filled like real ones, with the real-time services' writer QoS, and their
// telemetry batches (one TelemetryPublisher per platform, as each platform's services have
// their own), which the recorder records.
// Usage: recorder_load DOMAIN PLATFORMS RATE_HZ DURATION_S   (prints samples written, JSON)

#include <time.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include <memory>

#include "common/dds/telemetry.h"
#include "common/dds/topics.h"
#include "common/security/identity.h"
#include "common/service/clock.h"

namespace {

using namespace stewart;

}  // namespace

int main(int argc, char** argv) {
  if (argc != 5) {
    std::fprintf(stderr, "usage: recorder_load DOMAIN PLATFORMS RATE_HZ DURATION_S\n");
    return 2;
  }
  const auto domain = static_cast<uint32_t>(std::atoi(argv[1]));
  const int platforms = std::atoi(argv[2]);
  const double rate = std::atof(argv[3]), duration = std::atof(argv[4]);
  if (platforms < 1 || !(rate > 0) || !(duration > 0)) return 2;
  std::vector<uint32_t> ids;  // every platform's partition, as each platform's services
  for (int id = 0; id < platforms; ++id) ids.push_back(static_cast<uint32_t>(id));
  dds::Participant p(domain, security::PlatformsParticipantOptions(ids));
  dds::Topics topics(p);
  using dds::Role;
  using dds::TopicQos;
  dds::Writer<stewart_msg_PlatformState> states(p, topics.platform_state,
                                                TopicQos(dds::kPlatformStateTopic, Role::kWriter));
  dds::Writer<stewart_msg_Reference> refs(p, topics.reference,
                                          TopicQos(dds::kReferenceTopic, Role::kWriter));
  dds::Writer<stewart_msg_ActuatorCommand> cmds(
      p, topics.actuator_command, TopicQos(dds::kActuatorCommandTopic, Role::kWriter));
  dds::Writer<stewart_msg_ControllerStatus> status(
      p, topics.controller_status, TopicQos(dds::kControllerStatusTopic, Role::kWriter));
  struct PlatformTelemetry {
    explicit PlatformTelemetry(const dds::Participant& p, const dds::Topics& topics)
        : publisher(p, 0.002, /*history_depth=*/5000),  // 10 s at 500 batches/s, as a service
          states(publisher.Add<stewart_msg_PlatformState>(topics.platform_state_telemetry)),
          refs(publisher.Add<stewart_msg_Reference>(topics.reference_telemetry)),
          cmds(publisher.Add<stewart_msg_ActuatorCommand>(topics.actuator_command_telemetry)),
          status(publisher.Add<stewart_msg_ControllerStatus>(topics.controller_status_telemetry)) {
      publisher.Start();
    }
    dds::TelemetryPublisher publisher;
    dds::TelemetryQueue<stewart_msg_PlatformState>& states;
    dds::TelemetryQueue<stewart_msg_Reference>& refs;
    dds::TelemetryQueue<stewart_msg_ActuatorCommand>& cmds;
    dds::TelemetryQueue<stewart_msg_ControllerStatus>& status;
  };
  std::vector<std::unique_ptr<PlatformTelemetry>> telemetry;
  for (int id = 0; id < platforms; ++id) {
    telemetry.push_back(std::make_unique<PlatformTelemetry>(p, topics));
  }
  // Wait for the recorder.
  auto matched = [&] { return telemetry[0]->states.MatchedReaders(); };
  for (int i = 0; i < 500 && matched() < 1; ++i) SleepUntilMonotonicNs(MonotonicNs() + 10000000);
  if (matched() < 1) {
    std::fprintf(stderr, "recorder_load: no recorder on domain %u\n", domain);
    return 1;
  }
  SleepUntilMonotonicNs(MonotonicNs() + 500000000);  // every topic matched
  const auto period = static_cast<int64_t>(1e9 / rate);
  const auto steps = static_cast<long long>(std::llround(duration * rate));
  long long written = 0, failed = 0;
  int64_t next = MonotonicNs() + period;
  for (long long k = 0; k < steps; ++k) {
    SleepUntilMonotonicNs(next);
    next += period;
    const double t = static_cast<double>(k) / rate;
    for (int id = 0; id < platforms; ++id) {
      const auto pid = static_cast<uint32_t>(id);
      const auto seq = static_cast<uint64_t>(k);
      const int64_t now = WallClockNs();
      stewart_msg_PlatformState s{};
      s.platform_id = pid;
      s.seq = seq;
      s.stamp_ns = now;
      s.platform_time = t;
      for (int i = 0; i < 6; ++i) {
        s.pose[i] = 0.1 * std::sin(t + i);
        s.pose_dot[i] = 0.1 * std::cos(t + i);
        s.leg_length[i] = 0.9 + 0.05 * std::sin(t + i);
        s.leg_rate[i] = 0.05 * std::cos(t + i);
        s.leg_force[i] = 1500.0 + 300.0 * std::sin(t + i);
      }
      s.fk_iterations = 2;
      s.fk_residual = 1e-12;
      s.mode = stewart_msg_MODE_ENGAGED;
      stewart_msg_Reference r{};
      r.platform_id = pid;
      r.seq = seq;
      r.stamp_ns = now;
      r.state_seq = seq;
      r.platform_time = t;
      r.demand_seq = -1;
      stewart_msg_ActuatorCommand c{};
      c.platform_id = pid;
      c.seq = seq;
      c.stamp_ns = now;
      c.state_seq = seq;
      stewart_msg_ControllerStatus st{};
      st.platform_id = pid;
      st.seq = seq;
      st.stamp_ns = now;
      st.state_seq = seq;
      st.platform_time = t;
      for (int i = 0; i < 6; ++i) {
        r.pose[i] = s.pose[i];
        r.pose_dot[i] = s.pose_dot[i];
        r.pose_ddot[i] = -s.pose[i];
        c.leg_force[i] = s.leg_force[i];
        st.error[i] = 1e-7 * std::sin(t * 3 + i);
        st.sliding[i] = 1e-6 * std::cos(t * 3 + i);
      }
      failed += states.Write(s) != DDS_RETCODE_OK;
      failed += refs.Write(r) != DDS_RETCODE_OK;
      failed += cmds.Write(c) != DDS_RETCODE_OK;
      failed += status.Write(st) != DDS_RETCODE_OK;
      PlatformTelemetry& tm = *telemetry[static_cast<size_t>(id)];
      failed += !tm.states.Push(s) + !tm.refs.Push(r) + !tm.cmds.Push(c) + !tm.status.Push(st);
      written += 4;
    }
  }
  telemetry.clear();  // sends what is still queued; the writers linger until acknowledged
  std::printf(
      "{\"platforms\":%d,\"rate_hz\":%g,\"duration_s\":%g,\"written\":%lld,\"failed\":%lld}\n",
      platforms, rate, duration, written, failed);
  return failed == 0 ? 0 : 1;
}
