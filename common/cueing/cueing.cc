#include "common/cueing/cueing.h"

#include <algorithm>
#include <cmath>

namespace stewart {

Smoothstep CalcSmoothstep(double u) {
  if (u <= 0.0) return {0.0, 0.0, 0.0};
  if (u >= 1.0) return {1.0, 0.0, 0.0};
  const double u2 = u * u, u3 = u2 * u;
  return {u3 * (10.0 - 15.0 * u + 6.0 * u2), 30.0 * u2 * (1.0 - 2.0 * u + u2),
          60.0 * u * (1.0 - 3.0 * u + 2.0 * u2)};
}

PoseReference BlendReferences(const PoseReference& from, const PoseReference& to, double t,
                              double t0, double duration) {
  const double u = duration > 0.0 ? (t - t0) / duration : 1.0;
  const Smoothstep s = CalcSmoothstep(u);
  const bool inside = u > 0.0 && u < 1.0;
  const double rate = inside ? 1.0 / duration : 0.0;
  const Vector6d diff = to.pose - from.pose;
  const Vector6d diff_dot = to.pose_dot - from.pose_dot;
  const Vector6d diff_ddot = to.pose_ddot - from.pose_ddot;
  PoseReference r;
  r.pose = from.pose + s.value * diff;
  r.pose_dot = from.pose_dot + s.d1 * rate * diff + s.value * diff_dot;
  r.pose_ddot = from.pose_ddot + s.d2 * rate * rate * diff + 2.0 * s.d1 * rate * diff_dot +
                s.value * diff_ddot;
  return r;
}

PoseReference StillReference(const Vector6d& pose) {
  PoseReference r;
  r.pose = pose;
  return r;
}

Vector6d ClampDemand(const DemandFollowerParams& p, const Vector6d& demand,
                     const Vector6d& previous_target) {
  Vector6d out;
  for (int i = 0; i < 6; ++i) {
    const double lo = p.envelope.min[i] + p.envelope_margin;
    const double hi = p.envelope.max[i] - p.envelope_margin;
    out[i] = std::isfinite(demand[i]) ? std::clamp(demand[i], lo, hi) : previous_target[i];
  }
  return out;
}

const PoseReference& StepDemandFollower(const DemandFollowerParams& p, double dt,
                                        DemandFollowerState* s) {
  PoseReference& r = s->output;
  if (!(dt > 0.0)) return r;
  const double w = p.bandwidth;
  for (int i = 0; i < 6; ++i) {
    const double vmax = p.max_velocity[i], amax = p.max_acceleration[i];
    // Critically damped follower, then the limits. Braking distance: the velocity is also
    // limited to what can still be stopped before the target, sqrt(2·amax·|Δ|).
    const double delta = s->target[i] - r.pose[i];
    double a = w * w * delta - 2.0 * w * r.pose_dot[i];
    a = std::clamp(a, -amax, amax);
    double v = r.pose_dot[i] + a * dt;
    const double v_stop = std::sqrt(2.0 * amax * std::abs(delta));
    v = std::clamp(v, -std::min(vmax, v_stop + amax * dt), std::min(vmax, v_stop + amax * dt));
    a = (v - r.pose_dot[i]) / dt;
    double x = r.pose[i] + 0.5 * (r.pose_dot[i] + v) * dt;
    const double lo = p.envelope.min[i] + p.envelope_margin;
    const double hi = p.envelope.max[i] - p.envelope_margin;
    if (x < lo || x > hi) {  // never leave the envelope, whatever the limits did
      x = std::clamp(x, lo, hi);
      v = 0.0;
      a = 0.0;
    }
    r.pose[i] = x;
    r.pose_dot[i] = v;
    r.pose_ddot[i] = a;
  }
  return r;
}

}  // namespace stewart
