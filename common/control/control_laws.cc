#include "common/control/control_laws.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "common/control/computed_torque.h"

namespace stewart {
namespace {

Vector6d Clamp(const Vector6d& v, const Vector6d& limit) {
  return v.cwiseMax(-limit).cwiseMin(limit);
}

bool Integrates(double dt, const SmcOutput& out) {
  return std::isfinite(dt) && dt > 0.0 && out.status == SmcStatus::kOk;
}

SmcOutput CalcIntegral(const ControllerModel& model, const SmcInput& in,
                       const PoseKinematics* at_pose, double dt, ControlLawState* state) {
  const SmcGains& g = model.gains;
  const Vector6d& mu = g.integral_rate;
  const Vector6d lambda_s = g.lambda + mu;              // Λ + μ
  const Vector6d lambda_i = g.lambda.cwiseProduct(mu);  // Λ_I = Λ·μ
  const Vector6d& z = state->integral_e;
  const std::uint8_t armed = state->integral_armed;
  auto is_armed = [&](int i) { return ((armed >> i) & 1u) != 0; };
  // The axes that integrate this step: armed, inside the layer.
  std::uint8_t integrating = 0;
  SmcOutput out = internal::CalcComputedTorque(
      model, in, at_pose,
      [&](const Vector6d& e, const Vector6d& e_dot) -> Vector6d {
        Vector6d s;
        for (int i = 0; i < 6; ++i) {
          s[i] = is_armed(i) ? lambda_s[i] * e[i] + e_dot[i] + lambda_i[i] * z[i]
                             : g.lambda[i] * e[i] + e_dot[i];
        }
        return s;
      },
      [&](const Vector6d& e, const Vector6d& e_dot, const Vector6d& s) -> Vector6d {
        Vector6d a;
        for (int i = 0; i < 6; ++i) {
          const double sw = std::clamp(s[i] / g.phi[i], -1.0, 1.0);
          if (!is_armed(i)) {
            a[i] = in.pose_ddot_ref[i] - g.lambda[i] * e_dot[i] - g.k[i] * sw;
            continue;
          }
          // −Λ_I·ż, ż = e while the axis integrates, 0 while z is held: ṡ = −K·sat(s/φ) + Δ
          // either way.
          const bool inside = std::abs(s[i]) <= g.phi[i];
          if (inside) integrating = static_cast<std::uint8_t>(integrating | (1u << i));
          a[i] = in.pose_ddot_ref[i] - lambda_s[i] * e_dot[i] -
                 (inside ? lambda_i[i] * e[i] : 0.0) - g.k[i] * sw;
        }
        return a;
      });
  if (!Integrates(dt, out)) return out;
  Vector6d next = z;
  std::uint8_t next_armed = armed;
  for (int i = 0; i < 6; ++i) {
    if (!is_armed(i)) {
      // Entering the layer of the paper's surface s_p for the first time: z is chosen so the
      // demand stays what the paper's law asks (a bumpless switch). Inside both layers that
      // needs s = s_p·(1 − μφ/K): −(Λ+μ)ė − Λμe − K·s/φ = −Λė − K·s_p/φ.
      const double s_p = out.sliding[i];
      if (std::abs(s_p) <= g.phi[i]) {
        const double factor =
            g.k[i] > 0.0 ? std::clamp(1.0 - mu[i] * g.phi[i] / g.k[i], -1.0, 1.0) : 1.0;
        next[i] = (factor * s_p - lambda_s[i] * out.error[i] -
                   (out.sliding[i] - g.lambda[i] * out.error[i])) /
                  lambda_i[i];
        next_armed = static_cast<std::uint8_t>(next_armed | (1u << i));
      }
    } else if (((integrating >> i) & 1u) != 0 && out.saturated_mask == 0) {
      // Anti-windup: z is held while the axis is outside its layer or a leg saturates.
      next[i] += dt * out.error[i];
    }
  }
  state->integral_e = Clamp(next, g.integral_limit);
  state->integral_armed = next_armed;
  return out;
}

SmcOutput CalcSuperTwisting(const ControllerModel& model, const SmcInput& in,
                            const PoseKinematics* at_pose, double dt, ControlLawState* state) {
  const SmcGains& g = model.gains;
  const Vector6d& w = state->twisting_w;
  const std::uint8_t armed = state->twisting_armed;
  auto is_armed = [&](int i) { return ((armed >> i) & 1u) != 0; };
  SmcOutput out = internal::CalcComputedTorque(
      model, in, at_pose, internal::PaperSurface{g},
      [&](const Vector6d&, const Vector6d& e_dot, const Vector6d& s) -> Vector6d {
        Vector6d a;
        for (int i = 0; i < 6; ++i) {
          const double v = is_armed(i) ? -g.twisting_k1[i] * std::sqrt(std::abs(s[i])) *
                                                 ((s[i] > 0.0) - (s[i] < 0.0)) +
                                             w[i]
                                       : -g.k[i] * std::clamp(s[i] / g.phi[i], -1.0, 1.0);
          a[i] = in.pose_ddot_ref[i] - g.lambda[i] * e_dot[i] + v;
        }
        return a;
      });
  if (!Integrates(dt, out)) return out;
  Vector6d next = w;
  Vector6d inside = state->twisting_inside;
  std::uint8_t next_armed = armed;
  for (int i = 0; i < 6; ++i) {
    const double s_i = out.sliding[i];
    if (!is_armed(i)) {
      // Reaching as the paper's law does (w would wind up on the way). Once the axis has been
      // inside the layer for kTwistingDwell layer time constants φ/K (the paper's law has
      // settled there, its command is the equivalent control), the twisting takes over with
      // w such that the command is unchanged: −k₁|s|^½sgn(s) + w = −K·s/φ (a bumpless switch).
      inside[i] = std::abs(s_i) <= g.phi[i] ? inside[i] + dt : 0.0;
      const double dwell = g.k[i] > 0.0 ? kTwistingDwell * g.phi[i] / g.k[i] : 0.0;
      if (std::abs(s_i) <= g.phi[i] && inside[i] >= dwell) {
        next[i] = -g.k[i] * s_i / g.phi[i] +
                  g.twisting_k1[i] * std::sqrt(std::abs(s_i)) * ((s_i > 0.0) - (s_i < 0.0));
        next_armed = static_cast<std::uint8_t>(next_armed | (1u << i));
      }
    } else if (out.saturated_mask == 0) {
      next[i] -= dt * g.twisting_k2[i] * ((s_i > 0.0) - (s_i < 0.0));
    }
  }
  state->twisting_w = Clamp(next, g.twisting_w_limit);
  state->twisting_inside = inside;
  state->twisting_armed = next_armed;
  return out;
}

SmcOutput CalcAdaptive(const ControllerModel& model, const SmcInput& in,
                       const PoseKinematics* at_pose, double dt, ControlLawState* state) {
  const SmcGains& g = model.gains;
  // K̂ starts at K (and returns there after a Reset).
  const Vector6d k_hat = state->adaptive_started ? state->adaptive_k : g.k;
  SmcOutput out = internal::CalcComputedTorque(
      model, in, at_pose, internal::PaperSurface{g},
      [&](const Vector6d&, const Vector6d& e_dot, const Vector6d& s) -> Vector6d {
        return in.pose_ddot_ref - g.lambda.cwiseProduct(e_dot) -
               k_hat.cwiseProduct(CalcSaturation(s, g.phi));
      });
  if (Integrates(dt, out)) {
    Vector6d next = k_hat;
    for (int i = 0; i < 6; ++i) {
      const double s = std::abs(out.sliding[i]);
      // Growing while a leg saturates would only wind the gain up: the force cannot follow.
      if (s > g.phi[i]) {
        if (out.saturated_mask == 0) next[i] += dt * g.adaptive_rate[i] * s;
      } else {
        next[i] -= dt * g.adaptive_decay[i] * (k_hat[i] - g.k[i]);
      }
      next[i] = std::min(std::max(next[i], g.k[i]), g.adaptive_k_max[i]);
    }
    state->adaptive_k = next;
    state->adaptive_started = true;
  }
  return out;
}

SmcOutput CalcComputedTorquePd(const ControllerModel& model, const SmcInput& in,
                               const PoseKinematics* at_pose) {
  const SmcGains& g = model.gains;
  return internal::CalcComputedTorque(
      model, in, at_pose, internal::PaperSurface{g},
      [&](const Vector6d& e, const Vector6d& e_dot, const Vector6d&) -> Vector6d {
        return in.pose_ddot_ref - g.kd.cwiseProduct(e_dot) - g.kp.cwiseProduct(e);
      });
}

SmcOutput CalcControlLaw(const ControllerModel& model, const SmcInput& input,
                         const PoseKinematics* at_pose, double dt, ControlLawState* state) {
  switch (model.gains.law) {
    case ControlLaw::kPaper:
      break;
    case ControlLaw::kIntegral:
      return CalcIntegral(model, input, at_pose, dt, state);
    case ControlLaw::kSuperTwisting:
      return CalcSuperTwisting(model, input, at_pose, dt, state);
    case ControlLaw::kAdaptive:
      return CalcAdaptive(model, input, at_pose, dt, state);
    case ControlLaw::kComputedTorque:
      return CalcComputedTorquePd(model, input, at_pose);
  }
  return internal::CalcSlidingModeControlAt(model, input, at_pose);
}

}  // namespace

SmcOutput CalcControlLaw(const ControllerModel& model, const SmcInput& input, double dt,
                         ControlLawState* state) {
  return CalcControlLaw(model, input, nullptr, dt, state);
}

SmcOutput CalcControlLaw(const ControllerModel& model, const SmcInput& input,
                         const PoseKinematics& at_pose, double dt, ControlLawState* state) {
  return CalcControlLaw(model, input, &at_pose, dt, state);
}

}  // namespace stewart
