#include "common/plant/plant_run_stats.h"

#include "common/util/json_writer.h"

namespace stewart {

std::string FormatPlantStatsJson(const PlantRunStats& s) {
  JsonWriter w;
  w.BeginObject();
  w.Key("steps").Value(static_cast<long long>(s.steps));
  w.Key("platform_time").Value(s.platform_time);
  w.Key("loop_wall_time").Value(s.loop_wall_time);
  w.Key("steps_per_second")
      .Value(s.loop_wall_time > 0 ? static_cast<double>(s.steps) / s.loop_wall_time : 0.0);
  w.Key("overruns").Value(static_cast<long long>(s.overruns));
  w.Key("jitter_us");
  WriteLatencyJson(&w, s.jitter_us, "ticks");
  w.Key("state_to_apply_us");
  WriteLatencyJson(&w, s.state_to_apply_us);
  w.Key("dds_missed_deadlines").Value(static_cast<long long>(s.dds_missed_deadlines));
  w.Key("telemetry_dropped").Value(static_cast<long long>(s.telemetry_dropped));
  WriteTelemetryPublished(&w, s.telemetry_published);
  w.Key("lockstep_retries").Value(static_cast<long long>(s.lockstep_retries));
  w.Key("commands").Value(static_cast<long long>(s.commands));
  w.Key("fault_bits").Value(static_cast<long long>(s.faults));
  w.Key("fault_detect_latency").Value(s.fault_detect_latency);
  w.Key("fault_detect_ticks").Value(s.fault_detect_ticks);
  w.Key("fault_previous_tick_age").Value(s.fault_previous_tick_age);
  w.Key("peak_applied_force").Value(s.peak_applied_force);
  w.Key("nonfinite_forces").Value(static_cast<long long>(s.supervisor.nonfinite_forces));
  w.Key("ride_through_ticks").Value(static_cast<long long>(s.supervisor.ride_through_ticks));
  w.Key("controller_handovers").Value(static_cast<long long>(s.supervisor.controller_handovers));
  w.Key("duplicate_answers").Value(static_cast<long long>(s.supervisor.duplicate_answers));
  w.Key("plant_stalls").Value(static_cast<long long>(s.supervisor.plant_stalls));
  w.Key("longest_plant_stall").Value(s.supervisor.longest_plant_stall);
  auto by_reason = [&](const char* key, const auto& counts) {
    w.Key(key).BeginObject();
    for (int i = 0; i < static_cast<int>(Refusal::kCount); ++i) {
      w.Key(ToString(static_cast<Refusal>(i)))
          .Value(static_cast<long long>(counts[static_cast<size_t>(i)]));
    }
    w.EndObject();
  };
  by_reason("refused_commands", s.supervisor.commands_refused);
  by_reason("refused_references", s.supervisor.references_refused);
  w.Key("engage_refused").Value(static_cast<long long>(s.supervisor.engage_refused));
  w.Key("reset_refused").Value(static_cast<long long>(s.supervisor.reset_refused));
  w.Key("engaged_without_standby")
      .Value(static_cast<long long>(s.supervisor.engaged_without_standby));
  w.Key("foreign_writers").BeginArray();
  for (const auto& g : s.foreign_writers) w.Value(g);
  w.EndArray();
  w.Key("events_unwritten").Value(static_cast<long long>(s.events_unwritten));
  w.Key("states_unwritten").Value(static_cast<long long>(s.states_unwritten));
  w.Key("fk_failures").Value(static_cast<long long>(s.fk_failures));
  w.Key("fk_max_iterations").Value(s.fk_max_iterations);
  w.Key("fk_max_residual").Value(s.fk_max_residual);
  w.Key("final_mode").Value(s.final_mode);
  w.Key("final_pose").BeginArray();
  for (int i = 0; i < 6; ++i) w.Value(s.final_pose[i]);
  w.EndArray();
  w.Key("final_pose_dot").BeginArray();
  for (int i = 0; i < 6; ++i) w.Value(s.final_pose_dot[i]);
  w.EndArray();
  w.Key("braked_at_exit").Value(s.braked_at_exit);
  w.Key("stop_park_time").Value(s.stop_park_time);
  w.Key("stop_immediate").Value(s.stop_immediate);
  w.Key("mode_changes").BeginArray();
  for (const auto& [t, m] : s.mode_changes) {
    w.BeginObject().Key("t").Value(t).Key("mode").Value(m).EndObject();
  }
  w.EndArray();
  w.Key("actuators").Raw(s.backend_json.empty() ? "{}" : s.backend_json);
  w.EndObject();
  return w.str();
}

}  // namespace stewart
