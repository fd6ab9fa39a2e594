#include "common/config/stewart_config.h"

#include <arpa/inet.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <numbers>
#include <optional>
#include <set>
#include <sstream>
#include <utility>
#include <vector>

#include <Eigen/Eigenvalues>

#include <toml++/toml.h>

#include "common/kinematics/kinematics.h"

namespace stewart {
namespace {

// Reads one TOML table, checking types, ranges and unknown keys, and reporting file:line.
class TableReader {
 public:
  TableReader(const toml::table* table, std::string name, std::string_view source)
      : table_(table), name_(std::move(name)), source_(source) {}

  [[noreturn]] void Fail(const toml::node* node, const std::string& key,
                         const std::string& message) const {
    std::ostringstream os;
    os << source_;
    if (node != nullptr && node->source().begin.line > 0) os << ':' << node->source().begin.line;
    os << ": " << Qualified(key) << ": " << message;
    throw ConfigError(os.str());
  }

  const toml::node* Find(const std::string& key) {
    seen_.insert(key);
    return table_ == nullptr ? nullptr : table_->get(key);
  }

  // A number in [lo, hi] (inclusive unless open_lo): key = 1.5 or key = 2.
  void Number(const std::string& key, double* out, double lo, double hi, bool open_lo = false) {
    const toml::node* node = Find(key);
    if (node == nullptr) return;
    *out = AsNumber(node, key);
    CheckRange(node, key, *out, lo, hi, open_lo);
  }

  // An integer in [lo, hi]: key = 3 (3.0 or 0.7 are errors, not truncated).
  template <typename T>
  void Integer(const std::string& key, T* out, long long lo, long long hi) {
    const toml::node* node = Find(key);
    if (node == nullptr) return;
    if (!node->is_integer()) Fail(node, key, "expected an integer");
    const long long v = *node->value<long long>();
    if (v < lo || v > hi) {
      Fail(node, key,
           "value " + std::to_string(v) + " is outside [" + std::to_string(lo) + ", " +
               std::to_string(hi) + "]");
    }
    *out = static_cast<T>(v);
  }

  // A scalar applied to all six axes, or an array of six numbers.
  void Vector6(const std::string& key, Vector6d* out, double lo, double hi, bool open_lo) {
    const toml::node* node = Find(key);
    if (node == nullptr) return;
    if (const toml::array* arr = node->as_array()) {
      if (arr->size() != 6)
        Fail(node, key, "expected 6 values, got " + std::to_string(arr->size()));
      for (int i = 0; i < 6; ++i) {
        (*out)[i] = AsNumber(arr->get(static_cast<std::size_t>(i)), key);
        CheckRange(node, key, (*out)[i], lo, hi, open_lo);
      }
    } else {
      const double v = AsNumber(node, key);
      CheckRange(node, key, v, lo, hi, open_lo);
      out->setConstant(v);
    }
  }

  void Vector3(const std::string& key, Eigen::Vector3d* out, double lo, double hi) {
    const toml::node* node = Find(key);
    if (node == nullptr) return;
    *out = AsVector3(node, key, lo, hi);
  }

  // Six 3-vectors: [[x, y, z], ...].
  bool Points6(const std::string& key, LegVectors* out, double lo, double hi) {
    const toml::node* node = Find(key);
    if (node == nullptr) return false;
    const toml::array* arr = node->as_array();
    if (arr == nullptr || arr->size() != 6)
      Fail(node, key, "expected an array of 6 [x, y, z] points");
    for (std::size_t i = 0; i < 6; ++i) {
      out->row(static_cast<Eigen::Index>(i)) = AsVector3(arr->get(i), key, lo, hi).transpose();
    }
    return true;
  }

  std::optional<std::string> String(const std::string& key) {
    const toml::node* node = Find(key);
    if (node == nullptr) return std::nullopt;
    if (!node->is_string()) Fail(node, key, "expected a string");
    return node->value<std::string>();
  }

  // A string naming one of `choices`; *out takes the matching value.
  template <typename T>
  void Choice(const std::string& key, const std::vector<std::pair<std::string, T>>& choices,
              T* out) {
    const std::optional<std::string> text = String(key);
    if (!text) return;
    std::string names;
    for (const auto& [name, value] : choices) {
      if (*text == name) {
        *out = value;
        return;
      }
      names += (names.empty() ? "\"" : ", \"") + name + "\"";
    }
    Fail(NodeOf(key), key, "\"" + *text + "\" is not one of " + names);
  }

  const toml::node* NodeOf(const std::string& key) const {
    return table_ == nullptr ? nullptr : table_->get(key);
  }

  // Every key of the table must have been asked for.
  void RejectUnknownKeys() const {
    if (table_ == nullptr) return;
    for (const auto& [k, v] : *table_) {
      const std::string key(k.str());
      if (!seen_.count(key)) Fail(&v, key, "unknown key");
    }
  }

 private:
  std::string Qualified(const std::string& key) const {
    return name_.empty() ? key : name_ + "." + key;
  }

  double AsNumber(const toml::node* node, const std::string& key) const {
    if (node == nullptr || !(node->is_floating_point() || node->is_integer())) {
      Fail(node, key, "expected a number");
    }
    return *node->value<double>();
  }

  Eigen::Vector3d AsVector3(const toml::node* node, const std::string& key, double lo,
                            double hi) const {
    const toml::array* arr = node == nullptr ? nullptr : node->as_array();
    if (arr == nullptr || arr->size() != 3) Fail(node, key, "expected [x, y, z]");
    Eigen::Vector3d v;
    for (std::size_t i = 0; i < 3; ++i) {
      v[static_cast<Eigen::Index>(i)] = AsNumber(arr->get(i), key);
      CheckRange(node, key, v[static_cast<Eigen::Index>(i)], lo, hi, false);
    }
    return v;
  }

  void CheckRange(const toml::node* node, const std::string& key, double v, double lo, double hi,
                  bool open_lo) const {
    const bool ok = std::isfinite(v) && (open_lo ? v > lo : v >= lo) && v <= hi;
    if (!ok) {
      std::ostringstream os;
      os << "value " << v << " is outside " << (open_lo ? "(" : "[") << lo << ", " << hi << "]";
      Fail(node, key, os.str());
    }
  }

  const toml::table* table_;
  std::string name_;
  std::string source_;
  std::set<std::string> seen_;
};

constexpr double kInf = std::numeric_limits<double>::infinity();

void ReadGeometry(TableReader& r, StewartConfig* c) {
  SixThreeLayout layout;
  r.Number("base_radius", &layout.base_radius, 0.0, 20.0, true);
  double half_angle_deg = layout.base_half_angle * 180.0 / std::numbers::pi;
  r.Number("base_half_angle_deg", &half_angle_deg, 0.0, 60.0, true);
  layout.base_half_angle = half_angle_deg * std::numbers::pi / 180.0;
  r.Number("platform_radius", &layout.platform_radius, 0.0, 20.0, true);
  r.Number("nominal_height", &layout.nominal_height, 0.0, 20.0, true);
  r.Number("leg_length_min", &layout.leg_length_min, 0.0, 50.0, true);
  r.Number("leg_length_max", &layout.leg_length_max, 0.0, 50.0, true);
  c->geometry = MakeSixThreeGeometry(layout);
  r.Points6("base_joints", &c->geometry.p_BoBi_B, -20.0, 20.0);
  r.Points6("platform_joints", &c->geometry.p_PoPi_P, -20.0, 20.0);
  r.RejectUnknownKeys();
}

}  // namespace

StewartConfig DefaultConfig() {
  StewartConfig c;
  c.geometry = MakeSixThreeGeometry(SixThreeLayout{});
  c.modes.park_pose = c.geometry.neutral_pose;
  c.modes.park_pose[kZ] -= 0.15;
  return c;
}

void ValidateConfig(const StewartConfig& c, std::string_view origin) {
  try {
    ValidatePlatformKinematics(c.geometry);
    ValidateInertia(c.nominal_inertia);
    ValidateGains(c.gains);
    ValidateWashoutParams(c.washout);
    ValidateLegFriction(c.friction);
    ValidatePayload(c.payload);
    ValidatePlatformEffects(c.effects);
  } catch (const std::invalid_argument& e) {
    throw ConfigError(std::string(origin) + ": " + e.what());
  }
  auto fail = [&](const std::string& m) { throw ConfigError(std::string(origin) + ": " + m); };
  if (!(c.scaling.mass_scale > 0.0 && c.scaling.inertia_scale > 0.0 &&
        std::isfinite(c.scaling.mass_scale) && std::isfinite(c.scaling.inertia_scale))) {
    fail("plant mass_scale and inertia_scale must be finite and > 0");
  }
  if (!(c.dt > 0.0 && c.dt <= 0.01)) fail("plant.dt must be in (0, 0.01] s");
  {
    // Friction's slope near rest, F_c/v_s + b, acts as a damper on a leg; RK4 is stable while
    // dt·slope/m_leg < 2.8, with m_leg = 1/λ_max(J·M⁻¹·Jᵀ) the lightest mass a leg moves (at
    // the neutral pose, the true platform without its payload: the conservative side).
    const double slope = c.friction.coulomb / c.friction.velocity_scale + c.friction.viscous;
    double limit = std::numeric_limits<double>::infinity();
    if (slope > 0.0) {
      RigidBodyInertia true_inertia = c.nominal_inertia;
      true_inertia.mass *= c.scaling.mass_scale;
      true_inertia.inertia_P *= c.scaling.inertia_scale;
      TaskSpaceDynamics d;
      CalcTaskSpaceDynamics(true_inertia, c.geometry.neutral_pose, Vector6d::Zero(), &d);
      LegKinematics legs;
      CalcLegKinematics(c.geometry, c.geometry.neutral_pose, &legs);
      const Matrix6d J = CalcPoseJacobian(legs);
      const Matrix6d A = J * d.M.inverse() * J.transpose();
      const double lambda_max = Eigen::SelfAdjointEigenSolver<Matrix6d>(0.5 * (A + A.transpose()))
                                    .eigenvalues()
                                    .maxCoeff();
      limit = 2.8 / (lambda_max * c.dt);
    }
    if (slope > limit) {
      std::ostringstream os;
      os << "plant.friction_coulomb / friction_velocity + friction_viscous = " << slope
         << " N·s/m would make the " << c.dt << " s RK4 step unstable; keep it below " << limit
         << " N·s/m (2.8 × the lightest mass a leg moves / dt)";
      fail(os.str());
    }
  }
  if (!(c.duration > 0.0 && std::isfinite(c.duration))) fail("scenario.duration must be > 0 s");
  if (!(c.metrics_start >= 0.0 && c.metrics_start < c.duration)) {
    std::ostringstream os;
    os << "scenario.metrics_start = " << c.metrics_start
       << " s must be in [0, duration = " << c.duration << " s)";
    fail(os.str());
  }
  if (!(std::isfinite(c.trajectory.omega) && c.trajectory.omega >= 0.0)) {
    fail("scenario.omega must be finite and >= 0 rad/s");
  }
  if (!c.geometry.envelope.Contains(c.modes.park_pose)) {
    fail("modes.park_pose must lie inside the envelope");
  }
  if (c.security.enabled && c.security.dir.empty()) {
    fail("security.enabled needs security.dir (the site PKI directory, make-pki.sh OUT_DIR)");
  }
  if (!c.security.identity.empty() && !IsIdentityName(c.security.identity)) {
    fail("security.identity '" + c.security.identity +
         "' is not an identity name (letters, digits, '-' and '_')");
  }
  if (!(c.service.command_deadline >= c.dt && c.service.command_deadline <= kMaxCommandDeadline)) {
    std::ostringstream os;
    os << "service.command_deadline = " << c.service.command_deadline
       << " s must be in [plant.dt = " << c.dt << " s, " << kMaxCommandDeadline << " s]";
    fail(os.str());
  }
  if (!(c.gains.leg_force_limit > 0.0 && c.gains.leg_force_limit <= c.actuator_rated_force)) {
    std::ostringstream os;
    os << "limits.leg_force = " << c.gains.leg_force_limit
       << " N must be in (0, actuator.rated_force = " << c.actuator_rated_force << " N]";
    fail(os.str());
  }
  if (c.service.spin_margin >= c.dt) {
    fail("service.spin_margin must be shorter than one period (plant.dt)");
  }
  if (c.controller.ownership_strength < c.service.standby_controllers) {
    fail(
        "controller.ownership_strength must be at least service.standby_controllers (the "
        "launcher gives standby i the strength minus i: the primary must stay the strongest)");
  }
  if (c.service.standby_controllers > 0 &&
      !(c.controller.liveliness_lease >= 2.0 * c.dt &&
        c.controller.liveliness_lease < c.service.command_deadline)) {
    std::ostringstream os;
    os << "controller.liveliness_lease = " << c.controller.liveliness_lease
       << " s must be at least two periods (2 plant.dt) and shorter than service.command_deadline"
          " (the standby must own the commands before the deadline faults)";
    fail(os.str());
  }
  if (c.cueing.host_lockstep &&
      (c.service.loop != LoopMode::kLockstep || c.cueing.source != CueSource::kDemand)) {
    fail("cueing.host_lockstep needs service.loop = \"lockstep\" and cueing.source = \"demand\"");
  }
}

StewartConfig ParseConfig(std::string_view toml_text, std::string_view source_name) {
  toml::table root;
  try {
    root = toml::parse(toml_text, source_name);
  } catch (const toml::parse_error& e) {
    std::ostringstream os;
    os << source_name << ':' << e.source().begin.line << ": " << e.description();
    throw ConfigError(os.str());
  }
  StewartConfig c = DefaultConfig();
  c.source = std::string(source_name);

  static const std::set<std::string> kTables = {
      "geometry", "envelope", "inertia", "controller", "limits",   "actuator", "plant", "scenario",
      "service",  "modes",    "cueing",  "washout",    "recorder", "security", "drives"};
  const toml::node* leg_force_node = nullptr;
  std::map<std::string, const toml::table*> tables;
  for (const auto& [k, v] : root) {
    const std::string key(k.str());
    if (!kTables.count(key) || !v.is_table()) {
      TableReader(nullptr, "", source_name).Fail(&v, key, "unknown section");
    }
    tables[key] = v.as_table();
  }
  auto table = [&](const std::string& name) {
    auto it = tables.find(name);
    return TableReader(it == tables.end() ? nullptr : it->second, name, source_name);
  };

  {
    TableReader r = table("geometry");
    ReadGeometry(r, &c);
  }
  {
    TableReader r = table("envelope");
    r.Vector6("min", &c.geometry.envelope.min, -kInf, kInf, false);
    r.Vector6("max", &c.geometry.envelope.max, -kInf, kInf, false);
    r.RejectUnknownKeys();
  }
  {
    TableReader r = table("inertia");
    r.Number("mass", &c.nominal_inertia.mass, 0.0, 1e6, true);
    r.Number("ixx", &c.nominal_inertia.inertia_P.x(), 0.0, 1e6, true);
    r.Number("iyy", &c.nominal_inertia.inertia_P.y(), 0.0, 1e6, true);
    r.Number("izz", &c.nominal_inertia.inertia_P.z(), 0.0, 1e6, true);
    r.Number("gravity", &c.nominal_inertia.gravity, 0.0, 100.0);
    r.RejectUnknownKeys();
  }
  {
    TableReader r = table("controller");
    r.Vector6("lambda", &c.gains.lambda, 0.0, 1e4, true);
    r.Vector6("k", &c.gains.k, 0.0, 1e4, false);
    r.Vector6("phi", &c.gains.phi, 0.0, 1e3, true);
    r.Number("smooth_delta", &c.gains.smooth_delta, 0.0, 1e3, true);
    r.Choice<SwitchingFunction>("switching",
                                {{"sign", SwitchingFunction::kSign},
                                 {"sat", SwitchingFunction::kSaturation},
                                 {"smooth", SwitchingFunction::kSmooth}},
                                &c.gains.switching);
    r.Choice<ControlLaw>("law",
                         {{"paper", ControlLaw::kPaper},
                          {"integral", ControlLaw::kIntegral},
                          {"super_twisting", ControlLaw::kSuperTwisting},
                          {"adaptive", ControlLaw::kAdaptive},
                          {"computed_torque", ControlLaw::kComputedTorque}},
                         &c.gains.law);
    r.Vector6("integral_rate", &c.gains.integral_rate, 0.0, 1e6, true);
    r.Vector6("integral_limit", &c.gains.integral_limit, 0.0, 1e3, true);
    r.Vector6("twisting_k1", &c.gains.twisting_k1, 0.0, 1e4, true);
    r.Vector6("twisting_k2", &c.gains.twisting_k2, 0.0, 1e6, true);
    r.Vector6("twisting_w_limit", &c.gains.twisting_w_limit, 0.0, 1e4, true);
    r.Vector6("adaptive_rate", &c.gains.adaptive_rate, 0.0, 1e6, true);
    r.Vector6("adaptive_decay", &c.gains.adaptive_decay, 0.0, 1e4, true);
    r.Vector6("adaptive_k_max", &c.gains.adaptive_k_max, 0.0, 1e4, false);
    r.Vector6("kp", &c.gains.kp, 0.0, 1e6, true);
    r.Vector6("kd", &c.gains.kd, 0.0, 1e4, true);
    r.Integer("ownership_strength", &c.controller.ownership_strength, 0, 1000000000);
    r.Number("liveliness_lease", &c.controller.liveliness_lease, 0.001, kMaxCommandDeadline);
    r.RejectUnknownKeys();
  }
  {
    TableReader r = table("limits");
    r.Number("leg_force", &c.gains.leg_force_limit, 0.0, 1e7, true);
    r.RejectUnknownKeys();
    // Checked against [actuator] below, with this key's line.
    leg_force_node = r.NodeOf("leg_force");
  }
  {
    TableReader r = table("actuator");
    r.Number("rated_force", &c.actuator_rated_force, 0.0, 1e6, true);
    r.RejectUnknownKeys();
    if (c.gains.leg_force_limit > c.actuator_rated_force) {
      std::ostringstream os;
      if (leg_force_node != nullptr) {
        os << "value " << c.gains.leg_force_limit
           << " N is above actuator.rated_force = " << c.actuator_rated_force << " N";
        table("limits").Fail(leg_force_node, "leg_force", os.str());
      }
      os << "value " << c.actuator_rated_force
         << " N is below limits.leg_force = " << c.gains.leg_force_limit << " N";
      r.Fail(r.NodeOf("rated_force"), "rated_force", os.str());
    }
  }
  {
    TableReader r = table("plant");
    r.Number("dt", &c.dt, 0.0, 0.01, true);
    r.Number("mass_scale", &c.scaling.mass_scale, 0.0, 100.0, true);
    r.Number("inertia_scale", &c.scaling.inertia_scale, 0.0, 100.0, true);
    r.Vector3("disturbance_force", &c.disturbance.force_B, -1e6, 1e6);
    r.Vector3("disturbance_torque", &c.disturbance.torque_B, -1e6, 1e6);
    r.Number("end_stop_stiffness", &c.end_stop_stiffness, 0.0, 1e9);
    r.Number("end_stop_damping", &c.end_stop_damping, 0.0, 1e8);
    r.Number("friction_coulomb", &c.friction.coulomb, 0.0, 1e5);
    r.Number("friction_viscous", &c.friction.viscous, 0.0, 1e6);
    r.Number("friction_velocity", &c.friction.velocity_scale, 0.0, 1.0, true);
    r.Number("payload_mass", &c.payload.mass, 0.0, 1e4);
    r.Vector3("payload_com", &c.payload.p_PoPc_P, -10.0, 10.0);
    r.Vector3("payload_inertia", &c.payload.inertia_Pc, 0.0, 1e5);
    r.Number("actuator_bandwidth", &c.effects.actuator_bandwidth, 0.0, 1e4);
    r.Integer("delay_periods", &c.effects.delay_periods, 0, kMaxDelayPeriods);
    r.Number("encoder_resolution", &c.effects.encoder_resolution, 0.0, 1e-2);
    r.Number("encoder_noise", &c.effects.encoder_noise, 0.0, 1e-2);
    r.Number("encoder_rate_noise", &c.effects.encoder_rate_noise, 0.0, 1.0);
    r.Integer("noise_seed", &c.effects.noise_seed, 0, std::numeric_limits<long long>::max());
    r.Choice<PlantBackend>("backend", {{"sim", PlantBackend::kSim}, {"udp", PlantBackend::kUdp}},
                           &c.plant_backend);
    r.RejectUnknownKeys();
  }
  {
    TableReader r = table("scenario");
    r.Number("duration", &c.duration, 0.0, 1e6, true);
    r.Number("omega", &c.trajectory.omega, 0.0, 100.0);
    r.Number("metrics_start", &c.metrics_start, 0.0, 1e6);
    r.Number("radius", &c.trajectory.radius, 0.0, 10.0);
    r.Number("centre_height", &c.trajectory.centre_height, 0.0, 20.0, true);
    r.Number("heave_amplitude", &c.trajectory.heave_amplitude, 0.0, 10.0);
    r.RejectUnknownKeys();
  }
  {
    TableReader r = table("service");
    r.Integer("platform_id", &c.service.platform_id, 0, 1000000000);
    r.Integer("domain", &c.service.domain, 0, 230);
    r.Choice<LoopMode>("loop",
                       {{"realtime", LoopMode::kRealTime}, {"lockstep", LoopMode::kLockstep}},
                       &c.service.loop);
    r.Number("command_deadline", &c.service.command_deadline, 0.0, kMaxCommandDeadline, true);
    r.Number("state_max_age", &c.service.state_max_age, 0.0, 10.0, true);
    r.Number("reference_max_age", &c.service.reference_max_age, 0.0, 10.0, true);
    r.Number("startup_timeout", &c.service.startup_timeout, 0.0, 600.0, true);
    c.modes.startup_timeout = c.service.startup_timeout;
    r.Number("lockstep_timeout", &c.service.lockstep_timeout, 0.0, 600.0, true);
    r.Integer("wait_for_readers", &c.service.wait_for_readers, 0, 100);
    r.Integer("realtime_priority", &c.service.realtime_priority, 0, 99);
    r.Integer("engage_answers", &c.service.engage_answers, 1, 10000);
    r.Integer("standby_controllers", &c.service.standby_controllers, 0, 3);
    r.Number("spin_margin", &c.service.spin_margin, 0.0, 0.01);
    r.Number("telemetry_interval", &c.service.telemetry_interval, 0.0, 1.0, true);
    r.RejectUnknownKeys();
  }
  {
    TableReader r = table("modes");
    if (const toml::node* n = r.Find("start_engaged")) {
      if (!n->is_boolean()) r.Fail(n, "start_engaged", "expected true or false");
      c.modes.start_engaged = *n->value<bool>();
    }
    r.Number("engage_duration", &c.modes.engage_duration, 0.0, 600.0, true);
    r.Number("park_duration", &c.modes.park_duration, 0.0, 600.0, true);
    r.Number("fallback_duration", &c.modes.fallback_duration, 0.0, 600.0, true);
    c.modes.park_pose = c.geometry.neutral_pose;
    c.modes.park_pose[kZ] -= 0.15;
    r.Vector6("park_pose", &c.modes.park_pose, -kInf, kInf, false);
    r.Number("settle_position", &c.modes.settle_position, 0.0, 1.0, true);
    r.Number("settle_velocity", &c.modes.settle_velocity, 0.0, 1.0, true);
    r.RejectUnknownKeys();
  }
  {
    TableReader r = table("cueing");
    r.Choice<CueSource>("source",
                        {{"paper", CueSource::kPaper},
                         {"demand", CueSource::kDemand},
                         {"washout", CueSource::kWashout},
                         {"host", CueSource::kHost}},
                        &c.cueing.source);
    r.Number("switch_duration", &c.cueing.switch_duration, 0.0, 60.0, true);
    r.Vector6("max_velocity", &c.cueing.max_velocity, 0.0, 100.0, true);
    r.Vector6("max_acceleration", &c.cueing.max_acceleration, 0.0, 1000.0, true);
    r.Vector6("max_jerk", &c.cueing.max_jerk, 0.0, 1e5, true);
    r.Number("bandwidth", &c.cueing.bandwidth, 0.0, 200.0, true);
    r.Number("envelope_margin", &c.cueing.envelope_margin, 0.0, 1.0);
    r.Number("demand_timeout", &c.cueing.demand_timeout, 0.0, 600.0, true);
    if (const toml::node* n = r.Find("host_lockstep")) {
      if (!n->is_boolean()) r.Fail(n, "host_lockstep", "expected true or false");
      c.cueing.host_lockstep = *n->value<bool>();
    }
    r.RejectUnknownKeys();
  }
  {
    TableReader r = table("washout");
    WashoutParams& w = c.washout;
    constexpr double kTiny = 1e-6;
    r.Vector3("translational_gain", &w.translational_gain, 0.0, 10.0);
    r.Vector3("specific_force_limit", &w.specific_force_limit, kTiny, 100.0);
    r.Vector3("hp_frequency", &w.hp_frequency, kTiny, 100.0);
    r.Vector3("hp_damping", &w.hp_damping, kTiny, 10.0);
    r.Vector3("hp_break", &w.hp_break, kTiny, 100.0);
    r.Number("tilt_lp_frequency", &w.tilt_lp_frequency, 0.0, 100.0, true);
    r.Number("tilt_lp_damping", &w.tilt_lp_damping, 0.0, 10.0, true);
    r.Number("tilt_max", &w.tilt_max, 0.0, 1.0, true);
    r.Number("tilt_rate_max", &w.tilt_rate_max, 0.0, 1.0, true);
    r.Vector3("rotational_gain", &w.rotational_gain, 0.0, 10.0);
    r.Vector3("angular_rate_limit", &w.angular_rate_limit, kTiny, 10.0);
    r.Vector3("rot_hp_frequency", &w.rot_hp_frequency, kTiny, 100.0);
    r.Vector3("rot_hp_damping", &w.rot_hp_damping, kTiny, 10.0);
    r.Vector3("pilot_position", &c.pilot_position_P, -5.0, 5.0);
    r.RejectUnknownKeys();
  }
  {
    TableReader r = table("recorder");
    if (auto path = r.String("path")) c.recorder.path = *path;
    r.Number("flush_interval", &c.recorder.flush_interval, 0.0, 60.0, true);
    // A file holds at least its header, schemas and one chunk: 64 kB at the least.
    r.Integer("max_file_bytes", &c.recorder.max_file_bytes, 0, 1LL << 50);
    if (c.recorder.max_file_bytes != 0 && c.recorder.max_file_bytes < (64 << 10)) {
      r.Fail(r.Find("max_file_bytes"), "max_file_bytes",
             "value " + std::to_string(c.recorder.max_file_bytes) +
                 " is below 65536 (0: no rotation)");
    }
    r.Number("max_file_seconds", &c.recorder.max_file_seconds, 0.0, 1e7, true);
    r.Number("catch_up", &c.recorder.catch_up, 0.0, 600.0);
    r.RejectUnknownKeys();
  }
  {
    TableReader r = table("drives");
    DrivesConfig& d = c.drives;
    for (auto [key, out] :
         {std::pair{"address", &d.address}, std::pair{"bridge_address", &d.bridge_address}}) {
      if (auto text = r.String(key)) {
        if (!IsHostPort(*text)) {
          r.Fail(r.Find(key), key, "expected IPv4-ADDRESS:PORT, e.g. \"127.0.0.1:7710\"");
        }
        *out = *text;
      }
    }
    r.Number("watchdog_timeout", &d.watchdog_timeout, 0.0, 1.0, true);
    r.Number("feedback_timeout", &d.feedback_timeout, 0.0, 1.0, true);
    r.Number("reset_timeout", &d.reset_timeout, 0.0, 10.0, true);
    r.Number("force_bandwidth", &d.force_bandwidth, 0.0, 1e4);
    r.Number("brake_deceleration", &d.brake_deceleration, 0.0, 1e3, true);
    r.Number("encoder_resolution", &d.encoder_resolution, 0.0, 0.001);
    r.Number("continuous_force", &d.continuous_force, 0.0, 1e7, true);
    r.Number("thermal_time_constant", &d.thermal_time_constant, 0.0, 1e5, true);
    if (d.watchdog_timeout < c.dt) {
      r.Fail(r.Find("watchdog_timeout"), "watchdog_timeout", "must be at least one period (dt)");
    }
    r.RejectUnknownKeys();
  }
  {
    TableReader r = table("security");
    if (const toml::node* n = r.Find("enabled")) {
      if (!n->is_boolean()) r.Fail(n, "enabled", "expected true or false");
      c.security.enabled = *n->value<bool>();
    }
    if (auto dir = r.String("dir")) c.security.dir = *dir;
    if (auto id = r.String("identity")) {
      if (!id->empty() && !IsIdentityName(*id)) {
        r.Fail(r.Find("identity"), "identity",
               "an identity name is letters, digits, '-' and '_' (a directory of dir/identities)");
      }
      c.security.identity = *id;
    }
    if (auto dir = r.String("plugin_dir")) c.security.plugin_dir = *dir;
    if (c.security.enabled && c.security.dir.empty()) {
      r.Fail(r.Find("enabled"), "enabled", "security on needs dir (the site PKI directory)");
    }
    r.RejectUnknownKeys();
  }
  c.text = std::string(toml_text);
  ValidateConfig(c, source_name);
  return c;
}

int TelemetryHistoryDepth(const StewartConfig& config) {
  const double interval = config.service.telemetry_interval;
  const double batches_per_interval = std::ceil(interval / config.dt / 32.0 - 1e-9);
  const double depth =
      std::ceil(config.recorder.catch_up / interval * std::max(1.0, batches_per_interval) - 1e-9);
  return static_cast<int>(std::clamp(depth, 1.0, 1e7));
}

int HostHistoryDepth(const StewartConfig& config, double rate_hz) {
  const double depth = std::ceil(config.recorder.catch_up * std::max(rate_hz, 1.0) - 1e-9);
  return static_cast<int>(std::clamp(depth, 1.0, 1e6));
}

bool IsHostPort(std::string_view text) {
  const size_t colon = text.rfind(':');
  if (colon == std::string_view::npos || colon == 0) return false;
  const std::string host(text.substr(0, colon)), port(text.substr(colon + 1));
  in_addr a{};
  if (inet_pton(AF_INET, host.c_str(), &a) != 1) return false;
  if (port.empty() || port.size() > 5 ||
      port.find_first_not_of("0123456789") != std::string::npos) {
    return false;
  }
  return std::stoi(port) <= 65535;
}

bool IsIdentityName(std::string_view name) {
  if (name.empty() || name.size() > 64) return false;
  return std::all_of(name.begin(), name.end(), [](char ch) {
    return std::isalnum(static_cast<unsigned char>(ch)) || ch == '-' || ch == '_';
  });
}

StewartConfig LoadConfigFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(path + ": cannot open config file");
  std::ostringstream text;
  text << in.rdbuf();
  return ParseConfig(text.str(), path);
}

DemandFollowerParams MakeDemandFollowerParams(const StewartConfig& config) {
  DemandFollowerParams p;
  p.envelope = config.geometry.envelope;
  p.envelope_margin = config.cueing.envelope_margin;
  p.bandwidth = config.cueing.bandwidth;
  p.max_velocity = config.cueing.max_velocity;
  p.max_acceleration = config.cueing.max_acceleration;
  p.max_jerk = config.cueing.max_jerk;
  p.dt = config.dt;
  return p;
}

CueGeneratorParams MakeCueGeneratorParams(const StewartConfig& config) {
  CueGeneratorParams p;
  p.source = config.cueing.source;
  p.dt = config.dt;
  p.trajectory = config.trajectory;
  p.follower = MakeDemandFollowerParams(config);
  p.washout = config.washout;
  p.washout.neutral_pose = config.geometry.neutral_pose;
  p.washout.envelope = config.geometry.envelope;
  p.washout.envelope_margin = config.cueing.envelope_margin;
  p.initial_pose = InitialPose(config);
  p.park_pose = config.modes.park_pose;
  p.demand_timeout = config.cueing.demand_timeout;
  p.switch_duration = config.cueing.switch_duration;
  p.engage_duration = config.modes.engage_duration;
  p.park_duration = config.modes.park_duration;
  p.host_lockstep = config.cueing.host_lockstep;
  return p;
}

SupervisorParams MakeSupervisorParams(const StewartConfig& config) {
  SupervisorParams p;
  p.modes = config.modes;
  p.modes.startup_timeout = config.service.startup_timeout;
  p.local_law = MakeScenarioConfig(config).controller;
  p.command_deadline = config.service.command_deadline;
  p.period = config.dt;
  // The plant's own stalls are excused only where the platform's physics pauses with its loop:
  // the simulated platform in real time (threshold well below the deadline, so that a pause
  // just under it is excused too). Lockstep has its own timeout; real drives do not pause.
  if (config.service.loop == LoopMode::kRealTime && config.plant_backend != PlantBackend::kUdp) {
    p.own_stall_threshold = std::min(config.service.command_deadline / 2.0, 10.0 * config.dt);
  }
  p.reference_max_age = config.service.reference_max_age;
  p.leg_force_limit = config.gains.leg_force_limit;
  p.engage_answers = config.service.engage_answers;
  p.standby_controllers = config.service.standby_controllers;
  p.drive_reset_ticks =
      std::max(1, static_cast<int>(std::ceil(config.drives.reset_timeout / config.dt)));
  return p;
}

Vector6d InitialPose(const StewartConfig& c) {
  return c.modes.start_engaged ? c.geometry.neutral_pose : c.modes.park_pose;
}

ScenarioConfig MakeScenarioConfig(const StewartConfig& c) {
  ScenarioConfig s;
  s.controller.geometry = c.geometry;
  s.controller.nominal = c.nominal_inertia;
  s.controller.gains = c.gains;
  s.plant.geometry = c.geometry;
  s.plant.inertia = c.nominal_inertia;
  s.plant.inertia.mass *= c.scaling.mass_scale;
  s.plant.inertia.inertia_P *= c.scaling.inertia_scale;
  s.plant.leg_force_limit = c.gains.leg_force_limit;
  s.plant.end_stop_stiffness = c.end_stop_stiffness;
  s.plant.end_stop_damping = c.end_stop_damping;
  s.plant.friction = c.friction;
  s.plant.payload = c.payload;
  s.effects = c.effects;
  s.trajectory = c.trajectory;
  s.disturbance = c.disturbance;
  s.dt = c.dt;
  s.duration = c.duration;
  s.metrics_start = c.metrics_start;
  return s;
}

}  // namespace stewart
