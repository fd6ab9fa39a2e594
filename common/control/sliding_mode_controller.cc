#include "common/control/sliding_mode_controller.h"

#include <cmath>
#include <cstring>
#include <sstream>
#include <stdexcept>

#include "common/kinematics/kinematics.h"
#include "common/math/lu6.h"

namespace stewart {

const char* ToString(SwitchingFunction sw) {
  switch (sw) {
    case SwitchingFunction::kSign:
      return "sign";
    case SwitchingFunction::kSaturation:
      return "sat";
    case SwitchingFunction::kSmooth:
      return "smooth";
  }
  return "unknown";
}

bool ParseSwitchingFunction(const char* text, SwitchingFunction* sw) {
  for (auto candidate :
       {SwitchingFunction::kSign, SwitchingFunction::kSaturation, SwitchingFunction::kSmooth}) {
    if (std::strcmp(text, ToString(candidate)) == 0) {
      *sw = candidate;
      return true;
    }
  }
  return false;
}

const char* ToString(SmcStatus status) {
  switch (status) {
    case SmcStatus::kOk:
      return "ok";
    case SmcStatus::kNonFiniteInput:
      return "non-finite input";
    case SmcStatus::kSingularJacobian:
      return "singular Jacobian";
    case SmcStatus::kNonFiniteOutput:
      return "non-finite output";
  }
  return "unknown";
}

Vector6d CalcSwitching(const SmcGains& gains, const Vector6d& s) {
  Vector6d sw;
  switch (gains.switching) {
    case SwitchingFunction::kSign:
      for (int i = 0; i < 6; ++i) sw[i] = (s[i] > 0.0) ? 1.0 : (s[i] < 0.0 ? -1.0 : 0.0);
      break;
    case SwitchingFunction::kSaturation:
      sw = s.cwiseQuotient(gains.phi).cwiseMax(-1.0).cwiseMin(1.0);
      break;
    case SwitchingFunction::kSmooth:
      sw = s / (s.norm() + gains.smooth_delta);
      break;
  }
  return sw;
}

SmcOutput CalcSlidingModeControl(const ControllerModel& model, const SmcInput& in) {
  SmcOutput out;
  if (!in.pose.allFinite() || !in.pose_dot.allFinite() || !in.pose_ref.allFinite() ||
      !in.pose_dot_ref.allFinite() || !in.pose_ddot_ref.allFinite()) {
    out.status = SmcStatus::kNonFiniteInput;
    return out;
  }
  const SmcGains& g = model.gains;
  out.error = in.pose - in.pose_ref;
  const Vector6d e_dot = in.pose_dot - in.pose_dot_ref;
  out.sliding = g.lambda.cwiseProduct(out.error) + e_dot;

  LegKinematics legs;
  CalcLegKinematics(model.geometry, in.pose, &legs);
  Lu6 lu_t;
  if (!(lu_t.Factor(CalcPoseJacobian(legs).transpose()) >= kSingularPivotRatio)) {
    out.status = SmcStatus::kSingularJacobian;
    return out;
  }

  const Vector6d acc_cmd = in.pose_ddot_ref - g.lambda.cwiseProduct(e_dot) -
                           g.k.cwiseProduct(CalcSwitching(g, out.sliding));
  // M̂·acc_cmd + Ĉ·Ṗ + Ĝ, then Γ = J⁻ᵀ·(that).
  const Vector6d wrench = CalcInverseDynamics(model.nominal, legs.trig, in.pose_dot, acc_cmd);
  const Vector6d forces = lu_t.Solve(wrench);
  if (!forces.allFinite()) {
    out.status = SmcStatus::kNonFiniteOutput;
    return out;
  }
  for (int i = 0; i < kNumLegs; ++i) {
    if (std::abs(forces[i]) > g.leg_force_limit) {
      out.leg_forces[i] = std::copysign(g.leg_force_limit, forces[i]);
      out.saturated_mask = static_cast<std::uint8_t>(out.saturated_mask | (1u << i));
    } else {
      out.leg_forces[i] = forces[i];
    }
  }
  return out;
}

void ValidateGains(const SmcGains& g) {
  std::ostringstream os;
  auto positive = [](const Vector6d& v) { return v.allFinite() && (v.array() > 0.0).all(); };
  if (!positive(g.lambda)) {
    os << "lambda [" << g.lambda.transpose() << "] 1/s must be finite and > 0 on every axis";
  } else if (!(g.k.allFinite() && (g.k.array() >= 0.0).all())) {
    os << "k [" << g.k.transpose() << "] must be finite and >= 0 on every axis";
  } else if (!positive(g.phi)) {
    os << "phi [" << g.phi.transpose() << "] must be finite and > 0 on every axis";
  } else if (!(std::isfinite(g.smooth_delta) && g.smooth_delta > 0.0)) {
    os << "smooth_delta " << g.smooth_delta << " must be finite and > 0";
  } else if (!(std::isfinite(g.leg_force_limit) && g.leg_force_limit > 0.0)) {
    os << "leg_force_limit " << g.leg_force_limit << " N must be finite and > 0";
  } else {
    return;
  }
  throw std::invalid_argument("controller gains: " + os.str());
}

}  // namespace stewart
