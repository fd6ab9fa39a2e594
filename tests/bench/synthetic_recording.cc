// A long recording without flying it: SECONDS of one platform at 1 kHz as stewart-recorder
// writes it (the four loop topics, one message each per step, a host's vehicle motion at 100 Hz,
// their channels' metadata, the run metadata with a config), into a rotating set of files. For
// the bounded-memory benchmark of stewart-telemetry (deploy/bench-summary.sh): a 2 GB set is
// ~40 min of flight.
//
// Usage: synthetic_recording BASE.mcap SECONDS [MAX_FILE_BYTES]

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include <google/protobuf/descriptor.pb.h>

#include "common/mcap/rotating_writer.h"
#include "stewart.pb.h"

namespace {

template <typename Repeated>
void Six(Repeated* r, double base, double t) {
  for (int i = 0; i < 6; ++i) r->Add(base * std::sin(0.5 * t + i));
}

}  // namespace

int main(int argc, char** argv) {
  using namespace stewart;
  if (argc < 3) {
    std::fprintf(stderr, "usage: synthetic_recording BASE.mcap SECONDS [MAX_FILE_BYTES]\n");
    return 2;
  }
  const std::string base = argv[1];
  const double seconds = std::atof(argv[2]);
  mcap::RotationLimits limits;
  limits.max_bytes = argc > 3 ? std::strtoull(argv[3], nullptr, 10) : (512ULL << 20);
  if (!(seconds > 0)) return 2;
  const std::uint64_t t0 = 1'800'000'000'000'000'000ULL;
  mcap::RotatingWriter w(base, "", "synthetic_recording", limits, t0);
  w.WriteMetadata("stewart_run",
                  {{"software_version", "synthetic"},
                   {"config_source", "synthetic"},
                   {"config_toml", "[scenario]\nmetrics_start = 1.0\n"},
                   {"loop", "realtime"}},
                  true);
  auto schema = [&](const google::protobuf::Descriptor* d) {
    google::protobuf::FileDescriptorSet set;
    d->file()->CopyTo(set.add_file());
    return w.AddSchema(d->full_name(), "protobuf", set.SerializeAsString());
  };
  auto channel = [&](const google::protobuf::Descriptor* d, const char* topic, const char* who) {
    return w.AddChannel(schema(d), topic, "protobuf",
                        {{"dds_topic", topic},
                         {"proto_type", d->full_name()},
                         {"dds_participant_guid", std::string(who) + "000000000000000000001c1"},
                         {"dds_batch_writer_guid", std::string(who) + "000000000000000000004c2"}});
  };
  const auto ch_state = channel(msg::PlatformState::descriptor(), "stewart_platform_state", "p");
  const auto ch_ref = channel(msg::Reference::descriptor(), "stewart_reference", "q");
  const auto ch_cmd = channel(msg::ActuatorCommand::descriptor(), "stewart_actuator_cmd", "c");
  const auto ch_status =
      channel(msg::ControllerStatus::descriptor(), "stewart_controller_status", "c");
  const auto ch_motion = channel(msg::VehicleMotion::descriptor(), "stewart_vehicle_motion", "h");
  msg::PlatformState s;
  msg::Reference r;
  msg::ActuatorCommand c;
  msg::ControllerStatus st;
  msg::VehicleMotion m;
  std::string bytes;
  const auto steps = static_cast<std::uint64_t>(seconds * 1000.0);
  for (std::uint64_t k = 0; k < steps; ++k) {
    const double t = static_cast<double>(k) * 1e-3;
    const std::uint64_t now = t0 + k * 1'000'000;
    s.Clear();
    s.set_seq(k);
    s.set_stamp_ns(static_cast<std::int64_t>(now));
    s.set_platform_time(t);
    Six(s.mutable_pose(), 0.05, t);
    Six(s.mutable_pose_dot(), 0.02, t);
    Six(s.mutable_leg_length(), 0.01, t);
    for (auto& l : *s.mutable_leg_length()) l += 1.3;
    Six(s.mutable_leg_rate(), 0.01, t);
    Six(s.mutable_leg_force(), 2000.0, t);
    s.set_fk_iterations(2);
    s.set_fk_residual(1e-13);
    s.set_mode(msg::MODE_ENGAGED);
    s.set_force_source(msg::FORCE_CONTROLLER);
    s.add_controller_guid(0x0110ca11ab1e0001ULL);
    s.add_controller_guid(0x000001c1ULL);
    s.SerializeToString(&bytes);
    w.WriteMessage(ch_state, static_cast<std::uint32_t>(k), now, now, bytes);
    r.Clear();
    r.set_seq(k);
    r.set_stamp_ns(static_cast<std::int64_t>(now));
    r.set_state_seq(k);
    r.set_platform_time(t);
    Six(r.mutable_pose(), 0.05, t);
    Six(r.mutable_pose_dot(), 0.02, t);
    Six(r.mutable_pose_ddot(), 0.01, t);
    r.set_demand_seq(-1);
    r.SerializeToString(&bytes);
    w.WriteMessage(ch_ref, static_cast<std::uint32_t>(k), now, now, bytes);
    st.Clear();
    st.set_seq(k);
    st.set_stamp_ns(static_cast<std::int64_t>(now));
    st.set_state_seq(k);
    st.set_platform_time(t);
    Six(st.mutable_error(), 1e-6, t);
    Six(st.mutable_sliding(), 1e-5, t);
    st.SerializeToString(&bytes);
    w.WriteMessage(ch_status, static_cast<std::uint32_t>(k), now, now, bytes);
    c.Clear();
    c.set_seq(k);
    c.set_stamp_ns(static_cast<std::int64_t>(now));
    c.set_state_seq(k);
    Six(c.mutable_leg_force(), 2000.0, t);
    c.SerializeToString(&bytes);
    w.WriteMessage(ch_cmd, static_cast<std::uint32_t>(k), now, now, bytes);
    if (k % 10 == 0) {  // the aircraft, felt as the platform's own motion plus turbulence
      m.Clear();
      m.set_seq(k / 10);
      m.set_stamp_ns(static_cast<std::int64_t>(now));
      m.add_specific_force(0.3 * std::sin(0.5 * t) + 0.05 * std::sin(31.0 * t));
      m.add_specific_force(0.2 * std::cos(0.4 * t));
      m.add_specific_force(-9.80665 + 0.4 * std::sin(2.0 * t));
      for (int i = 0; i < 3; ++i) m.add_angular_velocity(0.025 * std::cos(0.5 * t + i));
      m.SerializeToString(&bytes);
      w.WriteMessage(ch_motion, static_cast<std::uint32_t>(k / 10), now, now, bytes);
    }
    if (k % 100 == 99) {
      w.Flush();
      w.MaybeRotate(now);
    }
  }
  if (!w.Close()) {
    std::fprintf(stderr, "synthetic_recording: %s\n", w.error().c_str());
    return 1;
  }
  std::printf("%llu steps, %llu messages, %llu bytes in %d files\n",
              static_cast<unsigned long long>(steps),
              static_cast<unsigned long long>(w.message_count()),
              static_cast<unsigned long long>(w.bytes_written()), w.files());
  return 0;
}
