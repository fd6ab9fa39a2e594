#include "common/trajectory/paper_trajectory.h"

#include <cmath>

namespace stewart {

PoseReference CalcPaperReference(const PaperTrajectory& tr, double t) {
  const double w = tr.omega;
  const double c = std::cos(w * t), s = std::sin(w * t);
  PoseReference ref;
  ref.pose[kX] = tr.radius * c;
  ref.pose[kY] = tr.radius * s;
  ref.pose[kZ] = tr.centre_height + tr.heave_amplitude * s;
  ref.pose_dot[kX] = -tr.radius * w * s;
  ref.pose_dot[kY] = tr.radius * w * c;
  ref.pose_dot[kZ] = tr.heave_amplitude * w * c;
  ref.pose_ddot[kX] = -tr.radius * w * w * c;
  ref.pose_ddot[kY] = -tr.radius * w * w * s;
  ref.pose_ddot[kZ] = -tr.heave_amplitude * w * w * s;
  return ref;
}

}  // namespace stewart
