#include "common/math/rotation.h"

#include <cmath>

namespace stewart {

EulerTrig EulerTrig::Of(const Eigen::Vector3d& rpy) {
  // The angles copied first: the result may alias rpy, and with them in registers the
  // compiler pairs each cos with its sin in one sincos call.
  const double r = rpy[0], p = rpy[1], y = rpy[2];
  return {std::cos(r), std::sin(r), std::cos(p), std::sin(p), std::cos(y), std::sin(y), {r, p, y}};
}

namespace {

// cos and sin of a + d from those of a, for |d| <= EulerTrig::kNearAngle: the series of
// sin d to d⁷ and cos d to d⁸ leave out less than d⁹/9! (3e-22 at 1/64).
void AddSmallAngle(double c, double s, double d, double* c_out, double* s_out) {
  const double d2 = d * d;
  const double sin_d =
      d * (1.0 - d2 * (1.0 / 6.0) * (1.0 - d2 * (1.0 / 20.0) * (1.0 - d2 * (1.0 / 42.0))));
  const double cos_d_minus_1 =
      -0.5 * d2 * (1.0 - d2 * (1.0 / 12.0) * (1.0 - d2 * (1.0 / 30.0) * (1.0 - d2 * (1.0 / 56.0))));
  *c_out = c + (c * cos_d_minus_1 - s * sin_d);
  *s_out = s + (s * cos_d_minus_1 + c * sin_d);
}

}  // namespace

EulerTrig EulerTrig::Near(const EulerTrig& near, const Eigen::Vector3d& rpy) {
  const Eigen::Vector3d d = rpy - near.rpy;
  if (!(d.cwiseAbs().maxCoeff() <= kNearAngle)) return Of(rpy);  // far, or not finite
  EulerTrig t;
  AddSmallAngle(near.cr, near.sr, d[0], &t.cr, &t.sr);
  AddSmallAngle(near.cp, near.sp, d[1], &t.cp, &t.sp);
  AddSmallAngle(near.cy, near.sy, d[2], &t.cy, &t.sy);
  t.rpy = rpy;
  return t;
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
  const double q = (t.sr * w[1] + t.cr * w[2]) * (1.0 / t.cp);  // 1/cθ without waiting for w
  return {w[0] + q * t.sp, t.cr * w[1] - t.sr * w[2], q};
}

}  // namespace stewart
