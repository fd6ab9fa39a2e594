#include "common/trajectory/blend.h"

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

}  // namespace stewart
