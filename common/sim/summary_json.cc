#include "common/sim/summary_json.h"

#include "common/control/sliding_mode_controller.h"

namespace stewart {

std::string FormatSummaryJson(const ScenarioResult& result, const ScenarioConfig& config,
                              const std::function<void(JsonWriter*)>& more) {
  const TrackingSummary& s = result.summary;
  JsonWriter w;
  w.BeginObject();
  w.Key("ok").Value(result.ok);
  if (!result.ok) w.Key("failure").Value(result.failure);
  w.Key("axes").BeginArray();
  for (const char* axis : {"x", "y", "z", "roll", "pitch", "yaw"}) w.Value(axis);
  w.EndArray();
  w.Key("rms_error").Array(s.rms_error);
  w.Key("max_error").Array(s.max_error);
  w.Key("max_abs_sliding").Array(s.max_abs_sliding);
  w.Key("boundary_layer_bound")
      .Array(config.controller.gains.phi.cwiseQuotient(config.controller.gains.lambda));
  w.Key("peak_leg_force").Value(s.peak_leg_force);
  w.Key("leg_force_limit").Value(config.controller.gains.leg_force_limit);
  w.Key("leg_length_min").Value(s.leg_length_min);
  w.Key("leg_length_max").Value(s.leg_length_max);
  w.Key("force_total_variation").Value(s.force_total_variation);
  w.Key("force_total_variation_per_s")
      .Value(s.window_duration > 0.0 ? s.force_total_variation / s.window_duration : 0.0);
  w.Key("saturated_steps").Value(static_cast<long long>(s.saturated_steps));
  w.Key("steps").Value(static_cast<long long>(s.steps));
  w.Key("metrics_start").Value(config.metrics_start);
  w.Key("window_samples").Value(static_cast<long long>(s.window_samples));
  w.Key("fk_max_iterations").Value(result.fk_max_iterations);
  w.Key("fk_max_residual").Value(result.fk_max_residual);
  w.Key("dt").Value(config.dt);
  w.Key("duration").Value(config.duration);
  w.Key("omega").Value(config.trajectory.omega);
  w.Key("switching").Value(ToString(config.controller.gains.switching));
  w.Key("law").Value(ToString(config.controller.gains.law));
  w.Key("mass_scale").Value(config.plant.inertia.mass / config.controller.nominal.mass);
  w.Key("inertia_scale")
      .Value(config.plant.inertia.inertia_P.x() / config.controller.nominal.inertia_P.x());
  if (more) more(&w);
  w.EndObject();
  return w.str();
}

}  // namespace stewart
