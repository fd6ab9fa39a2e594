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
//   [controller]  lambda, k, phi (scalar or 6 values), switching, smooth_delta,
//                 law ("paper" | "integral" | "super_twisting" | "adaptive" | "computed_torque"),
//                 integral_rate, integral_limit, twisting_k1, twisting_k2, twisting_w_limit,
//                 adaptive_rate, adaptive_decay, adaptive_k_max, kp, kd (docs/control.md),
//                 ownership_strength, liveliness_lease (hot standby)
//   [limits]      leg_force (N), applied by the controller and by the actuators
//   [actuator]    rated_force (N): what the actuators are rated for; leg_force may not exceed it
//   [plant]       dt, mass_scale, inertia_scale, disturbance_force, disturbance_torque,
//                 end_stop_stiffness, end_stop_damping; the true plant's effects (all off by
//                 default, common/plant/platform_plant.h and platform_effects.h):
//                 friction_coulomb (N), friction_viscous (N·s/m), friction_velocity (m/s),
//                 payload_mass (kg), payload_com ([x, y, z] m in P), payload_inertia
//                 ([ixx, iyy, izz] kg·m² about its CoM), actuator_bandwidth (Hz),
//                 delay_periods, encoder_resolution (m), encoder_noise (m),
//                 encoder_rate_noise (m/s), noise_seed
//   [scenario]    duration, omega, metrics_start, radius, centre_height, heave_amplitude
//   [service]     platform_id, domain, loop ("realtime" | "lockstep"), command_deadline,
//                 state_max_age, reference_max_age, startup_timeout, lockstep_timeout,
//                 wait_for_readers, realtime_priority, spin_margin,
//                 telemetry_interval, engage_answers
//   [modes]       start_engaged, engage_duration, park_duration, park_pose, fallback_duration,
//                 settle_position, settle_velocity
//   [cueing]      source ("paper" | "demand" | "washout" | "host"), max_velocity,
//                 max_acceleration, max_jerk, bandwidth,
//                 envelope_margin, demand_timeout
//   [washout]     translational_gain, specific_force_limit, hp_frequency, hp_damping, hp_break
//                 (x y z), tilt_lp_frequency, tilt_lp_damping, tilt_max, tilt_rate_max,
//                 rotational_gain, angular_rate_limit, rot_hp_frequency, rot_hp_damping
//                 (roll pitch yaw), pilot_position (m, in P)
//   [recorder]    path, flush_interval, max_file_bytes, max_file_seconds, catch_up
//   [plant]       backend ("sim" | "udp")
//   [drives]      address, bridge_address, watchdog_timeout, feedback_timeout, reset_timeout,
//                 force_bandwidth, brake_deceleration, encoder_resolution, continuous_force,
//                 thermal_time_constant

#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>

#include "common/cueing/cue_generator.h"
#include "common/cueing/cueing.h"
#include "common/cueing/washout.h"
#include "common/plant/mode_machine.h"
#include "common/plant/platform_effects.h"
#include "common/plant/platform_plant.h"
#include "common/plant/safety_supervisor.h"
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

enum class LoopMode { kRealTime, kLockstep };

// Settings of the distributed service (services/*), shared by all four processes.
struct ServiceConfig {
  uint32_t platform_id = 0;
  uint32_t domain = 0;
  LoopMode loop = LoopMode::kRealTime;
  double command_deadline = 0.1;      // s, at most kMaxCommandDeadline: no accepted command
                                      // for this long -> fault, park on the local law
  double state_max_age = 0.01;        // s: the controller never commands from an older state
  double reference_max_age = 0.05;    // s: ... nor from a reference older than this
  double startup_timeout = 5.0;       // s: no first command within this after engage -> fault
  double lockstep_timeout = 2.0;      // s wall clock: lockstep answer missing -> fault
  int wait_for_readers = 3;           // plant starts when its state has this many readers
  int realtime_priority = 0;          // SCHED_FIFO priority of the real-time loops, 0: normal
  double spin_margin = 0.0;           // s before each real-time tick polled instead of slept
  double telemetry_interval = 0.002;  // s: telemetry copies are sent in batches this often
  int engage_answers = 50;  // states in a row a controller and a cueing answer before ENGAGE
  // Hot standby (docs/service.md): controllers beyond the primary that ENGAGE may bind, 0..3.
  // Above 0 the ActuatorCommand topic is OWNERSHIP EXCLUSIVE with MANUAL_BY_TOPIC liveliness:
  // the plant's reader takes the strongest live controller's commands.
  int standby_controllers = 0;
};

// One controller instance's place among hot standbys ([controller] ownership_strength,
// liveliness_lease; used when service.standby_controllers > 0).
struct ControllerInstanceConfig {
  int ownership_strength = 100;    // the strongest live controller owns the commands
  double liveliness_lease = 0.01;  // s: a controller silent this long loses the ownership
};

// The longest command deadline accepted (s): ride-through on the plant's own law covers a late
// controller for at most this long before the fault parks the platform.
inline constexpr double kMaxCommandDeadline = 0.1;

// The mode machine's parameters (common/plant/mode_machine.h).
using ModeConfig = ModeParams;

// [cueing] source (CueSource, common/cueing/cue_generator.h): paper: the built-in trajectory;
// demand: host PoseDemands; washout: host VehicleMotion through the classical washout; host:
// both, the most recently received kind in charge (bumpless).

struct CueingConfig {
  CueSource source = CueSource::kPaper;
  Vector6d max_velocity = (Vector6d() << 0.5, 0.5, 0.5, 0.8, 0.8, 0.8).finished();
  Vector6d max_acceleration = (Vector6d() << 4.0, 4.0, 4.0, 6.0, 6.0, 6.0).finished();
  Vector6d max_jerk = (Vector6d() << 40.0, 40.0, 40.0, 60.0, 60.0, 60.0).finished();  // /s³
  double bandwidth = 6.0;          // rad/s, natural frequency of the demand follower
  double envelope_margin = 0.005;  // m/rad kept inside the envelope
  double demand_timeout = 0.5;     // s: after this without demands, hold the last one
  // Lockstep with a lockstep host (stewart-telemetry replay): demands apply from their
  // platform_time, and a reference waits until the host's stream has passed its time.
  bool host_lockstep = false;
  double switch_duration = 1.0;  // s: blend between demand and washout cueing (source "host")
};

// What stands behind the plant service (docs/drives.md): the simulated platform in-process
// ("sim", the default, what lockstep runs use) or drives over the cyclic UDP protocol ("udp";
// stewart-drive-sim, or hardware speaking it).
enum class PlantBackend { kSim, kUdp };

// [drives]: the cyclic drive protocol and the drive simulator (common/drive/).
struct DrivesConfig {
  std::string address = "127.0.0.1:7710";      // the drives (stewart-drive-sim listens here)
  std::string bridge_address = "127.0.0.1:0";  // the plant's end (port 0: any)
  double watchdog_timeout = 0.005;             // s without a valid setpoint -> STO
  // s without feedback -> the plant faults. The drives' own watchdog (watchdog_timeout) is
  // what removes torque when the bridge stops; this only has to notice a dead drive link, and
  // is longer than a scheduling hiccup of two unsynchronised processes (docs/drives.md).
  double feedback_timeout = 0.05;
  double reset_timeout = 0.2;           // s a RESET waits for the drives to clear
  double force_bandwidth = 0.0;         // Hz, first-order force loop; 0: ideal
  double brake_deceleration = 5.0;      // m/s² of the fastest leg while braking
  double encoder_resolution = 0.0;      // m per count; 0: exact
  double continuous_force = 4000.0;     // N (i²t)
  double thermal_time_constant = 30.0;  // s
};

struct RecorderConfig {
  std::string path = "stewart.mcap";
  double flush_interval = 0.1;  // s
  // Rotation (0: never): the recorder ends a file and opens the next (run.mcap, run-0001.mcap,
  // ...) once it holds this many bytes or has been open this long (s, wall clock).
  long long max_file_bytes = 0;
  double max_file_seconds = 0.0;
  // s of telemetry batches each service keeps for a recorder that joins late (a restart):
  // the services' telemetry writers' history (TelemetryHistoryDepth).
  double catch_up = 10.0;
};

// DDS Security (docs/security.md): off by default; on, every participant of the service
// authenticates with identity `identity` of the site PKI in `dir` (deploy/security/make-pki.sh)
// and is confined to its permissions.
struct SecurityConfig {
  bool enabled = false;
  std::string dir;         // the site PKI directory
  std::string identity;    // "": the service's default (plant-<platform_id>, recorder, ...)
  std::string plugin_dir;  // "": where Debian installs Cyclone's security plugins
};

struct StewartConfig {
  std::string source = "<defaults>";
  PlatformGeometry geometry;
  RigidBodyInertia nominal_inertia;  // the controller's model
  ControllerInstanceConfig controller;
  SmcGains gains;
  double actuator_rated_force = 5000.0;  // N, [actuator] rated_force: bounds limits.leg_force
  PlantScaling scaling;
  double end_stop_stiffness = 2.0e6;  // N/m
  double end_stop_damping = 2.0e4;    // N·s/m
  LegFriction friction;               // [plant] friction_*: the true legs' friction (off)
  Payload payload;                    // [plant] payload_*: on the true platform (none); not
                                      // scaled by mass_scale / inertia_scale
  PlatformEffectsParams effects;      // [plant] actuator, delay and encoder effects (off)
  ExternalWrench disturbance;
  double dt = 0.001;           // s
  double duration = 20.0;      // s
  double metrics_start = 5.0;  // s
  PaperTrajectory trajectory;
  ServiceConfig service;
  ModeConfig modes;
  CueingConfig cueing;
  WashoutParams washout;  // neutral_pose and envelope come from [geometry] / [envelope]
  Eigen::Vector3d pilot_position_P{0.0, 0.0, 0.8};  // m, the pilot's head in P (fidelity)
  RecorderConfig recorder;
  SecurityConfig security;
  PlantBackend plant_backend = PlantBackend::kSim;  // [plant] backend
  DrivesConfig drives;
  std::string text;  // the TOML text it was parsed from (embedded in recordings)
};

StewartConfig DefaultConfig();

// Parses TOML text; source_name is used in error messages.
StewartConfig ParseConfig(std::string_view toml_text, std::string_view source_name);

// "A.B.C.D:PORT" (IPv4, port 0..65535).
bool IsHostPort(std::string_view text);

// The batches each telemetry writer keeps for late joiners: recorder.catch_up seconds of a
// real-time run (a batch every service.telemetry_interval, at most 32 samples of one period
// dt each), at least 1. Lockstep runs faster, so the same depth covers less time.
int TelemetryHistoryDepth(const StewartConfig& config);
// Samples a host's writer publishing at `rate_hz` keeps for a recorder that joins late
// (HostWriterQos): recorder.catch_up seconds of them, 1 .. 1 000 000.
int HostHistoryDepth(const StewartConfig& config, double rate_hz);

// A security identity's name: 1-64 letters, digits, '-' and '_'.
bool IsIdentityName(std::string_view name);

// Reads and parses a file. Throws ConfigError.
StewartConfig LoadConfigFile(const std::string& path);

// Re-validates a config after command-line overrides; throws ConfigError naming `origin`.
void ValidateConfig(const StewartConfig& config, std::string_view origin);

// The scenario that stewart-sim runs: the plant's true inertia is the nominal one scaled.
ScenarioConfig MakeScenarioConfig(const StewartConfig& config);

// Where a run starts, at rest: the neutral pose when started engaged, else the park pose.
Vector6d InitialPose(const StewartConfig& config);

// The plant's safety supervisor as the config sets it up: its local law is the controller's
// nominal model with the same gains.
SupervisorParams MakeSupervisorParams(const StewartConfig& config);

// The demand follower as the config sets it up (cueing.*, the envelope, the control period).
DemandFollowerParams MakeDemandFollowerParams(const StewartConfig& config);
// The cueing service's (the follower's, the washout's, the mode blends', the host timeouts').
CueGeneratorParams MakeCueGeneratorParams(const StewartConfig& config);

}  // namespace stewart
