#include "common/control/sliding_mode_controller.h"

#include <cmath>
#include <cstring>
#include <sstream>
#include <stdexcept>

#include "common/control/computed_torque.h"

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

const char* ToString(ControlLaw law) {
  switch (law) {
    case ControlLaw::kPaper:
      return "paper";
    case ControlLaw::kIntegral:
      return "integral";
    case ControlLaw::kSuperTwisting:
      return "super_twisting";
    case ControlLaw::kAdaptive:
      return "adaptive";
    case ControlLaw::kComputedTorque:
      return "computed_torque";
  }
  return "unknown";
}

bool ParseControlLaw(const char* text, ControlLaw* law) {
  for (auto candidate : {ControlLaw::kPaper, ControlLaw::kIntegral, ControlLaw::kSuperTwisting,
                         ControlLaw::kAdaptive, ControlLaw::kComputedTorque}) {
    if (std::strcmp(text, ToString(candidate)) == 0) {
      *law = candidate;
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

Vector6d CalcSaturation(const Vector6d& s, const Vector6d& phi) {
  return s.cwiseQuotient(phi).cwiseMax(-1.0).cwiseMin(1.0);
}

Vector6d CalcSwitching(const SmcGains& gains, const Vector6d& s) {
  Vector6d sw;
  switch (gains.switching) {
    case SwitchingFunction::kSign:
      for (int i = 0; i < 6; ++i) sw[i] = (s[i] > 0.0) ? 1.0 : (s[i] < 0.0 ? -1.0 : 0.0);
      break;
    case SwitchingFunction::kSaturation:
      sw = CalcSaturation(s, gains.phi);
      break;
    case SwitchingFunction::kSmooth:
      sw = s / (s.norm() + gains.smooth_delta);
      break;
  }
  return sw;
}

SmcOutput internal::CalcSlidingModeControlAt(const ControllerModel& model, const SmcInput& in,
                                             const PoseKinematics* at_pose) {
  const SmcGains& g = model.gains;
  return internal::CalcComputedTorque(
      model, in, at_pose, PaperSurface{g},
      [&](const Vector6d&, const Vector6d& e_dot, const Vector6d& s) -> Vector6d {
        return in.pose_ddot_ref - g.lambda.cwiseProduct(e_dot) -
               g.k.cwiseProduct(CalcSwitching(g, s));
      });
}

SmcOutput CalcSlidingModeControl(const ControllerModel& model, const SmcInput& in) {
  return internal::CalcSlidingModeControlAt(model, in, nullptr);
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
  } else if (!positive(g.integral_rate) || !positive(g.integral_limit)) {
    os << "integral_rate [" << g.integral_rate.transpose() << "] and integral_limit ["
       << g.integral_limit.transpose() << "] must be finite and > 0 on every axis";
  } else if (!positive(g.twisting_k1) || !positive(g.twisting_k2) ||
             !positive(g.twisting_w_limit)) {
    os << "twisting_k1 [" << g.twisting_k1.transpose() << "], twisting_k2 ["
       << g.twisting_k2.transpose() << "] and twisting_w_limit [" << g.twisting_w_limit.transpose()
       << "] must be finite and > 0 on every axis";
  } else if (!positive(g.adaptive_rate) || !positive(g.adaptive_decay) ||
             !(g.adaptive_k_max.allFinite() && (g.adaptive_k_max.array() >= g.k.array()).all())) {
    os << "adaptive_rate and adaptive_decay must be finite and > 0, adaptive_k_max ["
       << g.adaptive_k_max.transpose() << "] finite and >= k on every axis";
  } else if (!positive(g.kp) || !positive(g.kd)) {
    os << "kp [" << g.kp.transpose() << "] and kd [" << g.kd.transpose()
       << "] must be finite and > 0 on every axis";
  } else {
    return;
  }
  throw std::invalid_argument("controller gains: " + os.str());
}

}  // namespace stewart
