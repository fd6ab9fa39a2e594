// loop_report: timing figures of a recorded real-time run (used by deploy/bench-loop.sh).
//   state -> command latency: ActuatorCommand.stamp_ns − PlatformState.stamp_ns of the state it
//     answers (both wall clocks of this machine);
//   host demand -> first command acting on it: for each step in the PoseDemand stream
//     (a jump of more than 1 mm or 1 mrad), the first Reference stamped after the demand and
//     the ActuatorCommand answering that reference's state;
//   states left unanswered and commands lost (gaps in each controller's command sequence);
//   silences: each publisher's stream (states; references; each controller's commands and
//     statuses, by channel) read by its own stamps, every gap over 5 ms with its start (wall
//     clock ns) and length, longest first (at most 20), to lay beside tests/bench/thread_trace.
// Prints one JSON object.

#include <algorithm>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "common/mcap/mcap_reader.h"
#include "common/util/json_writer.h"
#include "stewart.pb.h"
#include "tests/bench/percentile.h"

using stewart::bench::Percentile;

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: loop_report FILE.mcap\n");
    return 2;
  }
  std::map<uint64_t, int64_t> state_stamp;
  std::vector<stewart::msg::ActuatorCommand> commands;
  std::vector<stewart::msg::Reference> refs;
  std::vector<stewart::msg::PoseDemand> demands;
  std::map<uint16_t, uint64_t> last_seq;               // per channel (controller)
  std::map<std::string, std::vector<int64_t>> stamps;  // per publisher stream: stamp_ns
  uint64_t lost = 0;
  const auto r = stewart::mcap::ReadMcapFile(
      argv[1], [&](const stewart::mcap::Channel& ch, const stewart::mcap::Message& m) {
        if (ch.topic == "stewart_platform_state") {
          stewart::msg::PlatformState s;
          if (s.ParseFromString(m.data)) state_stamp[s.seq()] = s.stamp_ns();
          stamps["state"].push_back(s.stamp_ns());
        } else if (ch.topic == "stewart_actuator_cmd") {
          commands.emplace_back();
          commands.back().ParseFromString(m.data);
          // Gaps per channel: one channel per controller (hot standbys number their own).
          const uint64_t seq = commands.back().seq();
          const auto last = last_seq.find(ch.id);
          if (last != last_seq.end() && seq > last->second + 1) lost += seq - last->second - 1;
          last_seq[ch.id] = seq;
          stamps["command/" + std::to_string(ch.id)].push_back(commands.back().stamp_ns());
        } else if (ch.topic == "stewart_reference") {
          refs.emplace_back();
          refs.back().ParseFromString(m.data);
          stamps["reference"].push_back(refs.back().stamp_ns());
        } else if (ch.topic == "stewart_controller_status") {
          stewart::msg::ControllerStatus st;
          if (st.ParseFromString(m.data))
            stamps["status/" + std::to_string(ch.id)].push_back(st.stamp_ns());
        } else if (ch.topic == "stewart_pose_demand") {
          demands.emplace_back();
          demands.back().ParseFromString(m.data);
        }
      });
  if (!r.ok) {
    std::fprintf(stderr, "loop_report: %s: %s\n", argv[1], r.error.c_str());
    return 1;
  }
  std::vector<double> latency_us;
  std::map<uint64_t, const stewart::msg::ActuatorCommand*> by_state;
  for (size_t i = 0; i < commands.size(); ++i) {
    const auto& c = commands[i];
    by_state[c.state_seq()] = &c;
    auto it = state_stamp.find(c.state_seq());
    if (it != state_stamp.end())
      latency_us.push_back(static_cast<double>(c.stamp_ns() - it->second) * 1e-3);
  }
  std::vector<double> demand_us;
  for (size_t i = 1; i < demands.size(); ++i) {
    double jump = 0.0;
    for (int k = 0; k < 6; ++k)
      jump = std::max(jump, std::abs(demands[i].pose(k) - demands[i - 1].pose(k)));
    if (jump < 1e-3) continue;
    const int64_t t0 = demands[i].stamp_ns();
    auto ref = std::find_if(refs.begin(), refs.end(),
                            [&](const stewart::msg::Reference& x) { return x.stamp_ns() > t0; });
    if (ref == refs.end()) continue;
    auto cmd = by_state.lower_bound(ref->state_seq());
    if (cmd == by_state.end()) continue;
    demand_us.push_back(static_cast<double>(cmd->second->stamp_ns() - t0) * 1e-3);
  }
  const size_t states = state_stamp.size();
  stewart::JsonWriter w;
  w.BeginObject();
  w.Key("states").Value(static_cast<long long>(states));
  w.Key("commands").Value(static_cast<long long>(commands.size()));
  w.Key("states_without_command")
      .Value(static_cast<long long>(states - std::min(states, by_state.size())));
  w.Key("commands_lost").Value(static_cast<long long>(lost));
  w.Key("state_to_command_us").BeginObject();
  w.Key("p50").Value(Percentile(latency_us, 0.5)).Key("p99").Value(Percentile(latency_us, 0.99));
  w.Key("max").Value(latency_us.empty() ? 0.0
                                        : *std::max_element(latency_us.begin(), latency_us.end()));
  w.EndObject();
  w.Key("demand_steps").Value(static_cast<long long>(demand_us.size()));
  w.Key("demand_to_command_us").BeginObject();
  w.Key("p50").Value(Percentile(demand_us, 0.5));
  w.Key("max").Value(demand_us.empty() ? 0.0
                                       : *std::max_element(demand_us.begin(), demand_us.end()));
  w.EndObject();
  struct Silence {
    std::string stream;
    int64_t start_ns;
    double ms;
  };
  std::vector<Silence> silences;
  for (auto& [stream, t] : stamps) {
    std::sort(t.begin(), t.end());
    for (size_t i = 1; i < t.size(); ++i) {
      const double ms = static_cast<double>(t[i] - t[i - 1]) * 1e-6;
      if (ms > 5.0) silences.push_back({stream, t[i - 1], ms});
    }
  }
  std::sort(silences.begin(), silences.end(),
            [](const Silence& a, const Silence& b) { return a.ms > b.ms; });
  w.Key("silences_over_5ms").Value(static_cast<long long>(silences.size()));
  w.Key("silences").BeginArray();
  for (size_t i = 0; i < std::min<size_t>(silences.size(), 20); ++i) {
    w.BeginObject();
    w.Key("stream").Value(silences[i].stream);
    w.Key("start_ns").Value(static_cast<long long>(silences[i].start_ns));
    w.Key("ms").Value(silences[i].ms);
    w.EndObject();
  }
  w.EndArray();
  w.EndObject();
  std::printf("%s\n", w.str().c_str());
  return 0;
}
