#include "common/math/rotation.h"

#include <cmath>

namespace stewart {

EulerTrig EulerTrig::Of(const Eigen::Vector3d& rpy) {
  return {std::cos(rpy[0]), std::sin(rpy[0]), std::cos(rpy[1]),
          std::sin(rpy[1]), std::cos(rpy[2]), std::sin(rpy[2])};
}

Eigen::Matrix3d CalcRotation(const EulerTrig& t) {
  Eigen::Matrix3d R;
  R << t.cy * t.cp, t.cy * t.sp * t.sr - t.sy * t.cr, t.cy * t.sp * t.cr + t.sy * t.sr,  //
      t.sy * t.cp, t.sy * t.sp * t.sr + t.cy * t.cr, t.sy * t.sp * t.cr - t.cy * t.sr,   //
      -t.sp, t.cp * t.sr, t.cp * t.cr;
  return R;
}

Eigen::Matrix3d CalcEulerRateToBaseOmega(const EulerTrig& t) {
  // Columns: roll rate about Rz·Ry·x, pitch rate about Rz·y, yaw rate about z.
  Eigen::Matrix3d T;
  T << t.cy * t.cp, -t.sy, 0.0,  //
      t.sy * t.cp, t.cy, 0.0,    //
      -t.sp, 0.0, 1.0;
  return T;
}

Eigen::Matrix3d CalcEulerRateToBodyOmega(const EulerTrig& t) {
  Eigen::Matrix3d E;
  E << 1.0, 0.0, -t.sp,        //
      0.0, t.cr, t.sr * t.cp,  //
      0.0, -t.sr, t.cr * t.cp;
  return E;
}

Eigen::Matrix3d CalcEulerRateToBodyOmegaDot(const EulerTrig& t, const Eigen::Vector3d& rpy_dot) {
  const double dr = rpy_dot[0], dp = rpy_dot[1];
  Eigen::Matrix3d Ed;
  Ed << 0.0, 0.0, -t.cp * dp,                                //
      0.0, -t.sr * dr, t.cr * t.cp * dr - t.sr * t.sp * dp,  //
      0.0, -t.cr * dr, -t.sr * t.cp * dr - t.cr * t.sp * dp;
  return Ed;
}

Eigen::Vector3d SolveBodyOmegaToEulerRate(const EulerTrig& t, const Eigen::Vector3d& w) {
  const double q = (t.sr * w[1] + t.cr * w[2]) / t.cp;
  return {w[0] + q * t.sp, t.cr * w[1] - t.sr * w[2], q};
}

}  // namespace stewart
