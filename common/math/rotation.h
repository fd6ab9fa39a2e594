#pragma once

// Orientation conventions of the project (docs/model.md, section "Conventions").
//
//   Θ = [φ θ ψ] = [roll pitch yaw] (rad)
//   R_BP = Rz(ψ)·Ry(θ)·Rx(φ)                 platform orientation in the base frame
//   w_BP_B = T(Θ)·Θ̇                          angular velocity, expressed in base
//   w_BP_P = E(Θ)·Θ̇,  E = R_BPᵀ·T            angular velocity, expressed in platform
//
//        | cψcθ  -sψ  0 |            | 1    0     -sθ  |
//   T =  | sψcθ   cψ  0 |       E =  | 0    cφ   sφcθ  |
//        | -sθ    0   1 |            | 0   -sφ   cφcθ  |
//
// T and E are singular at θ = ±π/2 (gimbal lock); motion platforms stay far from it.
// The paper's eqs. (7)-(8) mix Ry·Rx·Rz with another order and are not used.

#include <Eigen/Core>

namespace stewart {

// Sines and cosines of Θ, computed once and shared by R, T, E and Ė on hot paths.
struct alignas(16) EulerTrig {
  double cr, sr, cp, sp, cy, sy;  // cos/sin of roll, pitch, yaw
  Eigen::Vector3d rpy;            // the angles themselves (rad)
  static EulerTrig Of(const Eigen::Vector3d& rpy);
  // The same at rpy, from the sines and cosines at `near` by the angle-sum identities, when no
  // angle is more than kNearAngle from near's (the RK4 stages, and forward kinematics' warm
  // start, a period or less away): cos and sin of the small differences from their Taylor
  // series, whose truncation (< 1e-19 at kNearAngle) is far below rounding. Within a few ulp of
  // Of(rpy), and a third of its cost; Of(rpy) when an angle is further. Exactly near's values
  // when rpy equals near.rpy.
  static EulerTrig Near(const EulerTrig& near, const Eigen::Vector3d& rpy);
  static constexpr double kNearAngle = 1.0 / 64.0;  // rad
};

// R_BP = Rz(yaw)·Ry(pitch)·Rx(roll).
Eigen::Matrix3d CalcRotation(const EulerTrig& trig);

// T(Θ): Euler-angle rates to angular velocity expressed in the base frame.
Eigen::Matrix3d CalcEulerRateToBaseOmega(const EulerTrig& trig);

// E(Θ) = R_BPᵀ·T(Θ): Euler-angle rates to angular velocity expressed in the platform frame.
Eigen::Matrix3d CalcEulerRateToBodyOmega(const EulerTrig& trig);

// Ė = dE/dt along Θ̇.
Eigen::Matrix3d CalcEulerRateToBodyOmegaDot(const EulerTrig& trig, const Eigen::Vector3d& rpy_dot);

// E⁻¹·w in closed form (|pitch| < π/2): the Euler-angle rates (or their derivative) that give
// the body-frame vector w.
Eigen::Vector3d SolveBodyOmegaToEulerRate(const EulerTrig& trig, const Eigen::Vector3d& w);

inline Eigen::Matrix3d CalcRotation(const Eigen::Vector3d& rpy) {
  return CalcRotation(EulerTrig::Of(rpy));
}
inline Eigen::Matrix3d CalcEulerRateToBaseOmega(const Eigen::Vector3d& rpy) {
  return CalcEulerRateToBaseOmega(EulerTrig::Of(rpy));
}
inline Eigen::Matrix3d CalcEulerRateToBodyOmega(const Eigen::Vector3d& rpy) {
  return CalcEulerRateToBodyOmega(EulerTrig::Of(rpy));
}
inline Eigen::Matrix3d CalcEulerRateToBodyOmegaDot(const Eigen::Vector3d& rpy,
                                                   const Eigen::Vector3d& rpy_dot) {
  return CalcEulerRateToBodyOmegaDot(EulerTrig::Of(rpy), rpy_dot);
}

// [v×]: the cross-product matrix, [v×]·u = v × u.
inline Eigen::Matrix3d Skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return m;
}

}  // namespace stewart
