#pragma once

// The project's one configuration file (TOML), shared by stewart-sim and every service.
// Every key is optional; missing keys take the documented defaults (deploy/config/paper.toml
// lists them all). Unknown keys, wrong types and out-of-range values are errors that name the
// key, the value, the accepted range and the file:line they came from.
//
//   [geometry]    6-3 layout: base_radius, base_half_angle_deg, platform_radius,
//                 nominal_height, leg_length_min, leg_length_max; or explicit
//                 base_joints / platform_joints = [[x, y, z] × 6] (m, frames B and P)
//   [envelope]    min / max = [x y z roll pitch yaw] (m, rad)
//   [inertia]     mass, ixx, iyy, izz, gravity            the controller's nominal model
//   [controller]  lambda, k, phi (scalar or 6 values), switching, smooth_delta
//   [limits]      leg_force (N), applied by the controller and by the actuators
//   [plant]       dt, mass_scale, inertia_scale, disturbance_force, disturbance_torque,
//                 end_stop_stiffness, end_stop_damping
//   [scenario]    duration, omega, metrics_start, radius, centre_height, heave_amplitude

#include <stdexcept>
#include <string>
#include <string_view>

#include "common/sim/closed_loop.h"

namespace stewart {

// A configuration problem; what() reads "FILE:LINE: key: message".
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct PlantScaling {
  double mass_scale = 1.0;     // true mass over the controller's nominal mass
  double inertia_scale = 1.0;  // true inertia over the nominal inertia
};

struct StewartConfig {
  std::string source = "<defaults>";
  PlatformGeometry geometry;
  RigidBodyInertia nominal_inertia;  // the controller's model
  SmcGains gains;
  PlantScaling scaling;
  double end_stop_stiffness = 2.0e6;  // N/m
  double end_stop_damping = 2.0e4;    // N·s/m
  ExternalWrench disturbance;
  double dt = 0.001;           // s
  double duration = 20.0;      // s
  double metrics_start = 5.0;  // s
  PaperTrajectory trajectory;
};

StewartConfig DefaultConfig();

// Parses TOML text; source_name is used in error messages.
StewartConfig ParseConfig(std::string_view toml_text, std::string_view source_name);

// Reads and parses a file. Throws ConfigError.
StewartConfig LoadConfigFile(const std::string& path);

// Re-validates a config after command-line overrides; throws ConfigError naming `origin`.
void ValidateConfig(const StewartConfig& config, std::string_view origin);

// The scenario that stewart-sim runs: the plant's true inertia is the nominal one scaled.
ScenarioConfig MakeScenarioConfig(const StewartConfig& config);

}  // namespace stewart
