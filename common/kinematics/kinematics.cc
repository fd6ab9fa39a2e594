#include "common/kinematics/kinematics.h"

#include <sstream>
#include <stdexcept>

#include <Eigen/LU>
#include <Eigen/SVD>

#include "common/math/rotation.h"

namespace stewart {

void CalcLegKinematics(const PlatformGeometry& geometry, const Vector6d& pose,
                       LegKinematics* legs) {
  const Eigen::Vector3d rpy = AnglesOf(pose);
  const Eigen::Vector3d p_BoPo_B = PositionOf(pose);
  legs->trig = EulerTrig::Of(rpy);
  legs->R_BP = CalcRotation(legs->trig);
  legs->T = CalcEulerRateToBaseOmega(legs->trig);
  for (int i = 0; i < kNumLegs; ++i) {
    legs->p_PoPi_B[i] = legs->R_BP * geometry.p_PoPi_P[i];
    const Eigen::Vector3d p_BiPi_B = p_BoPo_B + legs->p_PoPi_B[i] - geometry.p_BoBi_B[i];
    const double L = p_BiPi_B.norm();
    legs->length[i] = L;
    legs->n_B[i] = p_BiPi_B * (1.0 / L);
  }
}

void CalcPoseKinematics(const PlatformGeometry& geometry, const Vector6d& pose,
                        PoseKinematics* kinematics) {
  CalcLegKinematics(geometry, pose, &kinematics->legs);
  FactorPoseJacobian(kinematics);
}

void FactorPoseJacobian(PoseKinematics* kinematics) {
  kinematics->pivot_ratio = kinematics->lu_J.Factor(CalcPoseJacobian(kinematics->legs));
}

Matrix6d CalcTwistJacobian(const LegKinematics& legs) {
  Matrix6d J_w;
  for (int i = 0; i < kNumLegs; ++i) {
    J_w.block<1, 3>(i, 0) = legs.n_B[i].transpose();
    J_w.block<1, 3>(i, 3) = legs.p_PoPi_B[i].cross(legs.n_B[i]).transpose();
  }
  return J_w;
}

Matrix6d CalcPoseJacobian(const LegKinematics& legs) {
  Matrix6d J;
  for (int i = 0; i < kNumLegs; ++i) {
    J.block<1, 3>(i, 0) = legs.n_B[i].transpose();
    J.block<1, 3>(i, 3) = legs.p_PoPi_B[i].cross(legs.n_B[i]).transpose() * legs.T;
  }
  return J;
}

Vector6d CalcLegWrench(const LegKinematics& legs, const Vector6d& leg_forces) {
  Vector6d w = Vector6d::Zero();
  for (int i = 0; i < kNumLegs; ++i) {
    const Eigen::Vector3d f = leg_forces[i] * legs.n_B[i];
    w.head<3>() += f;
    w.tail<3>() += legs.p_PoPi_B[i].cross(f);
  }
  return w;
}

Vector6d CalcLegLengths(const PlatformGeometry& geometry, const Vector6d& pose) {
  LegKinematics legs;
  CalcLegKinematics(geometry, pose, &legs);
  return legs.length;
}

void ValidatePlatformKinematics(const PlatformGeometry& geometry) {
  ValidateGeometry(geometry);
  LegKinematics legs;
  CalcLegKinematics(geometry, geometry.neutral_pose, &legs);
  const Eigen::JacobiSVD<Matrix6d> svd(CalcPoseJacobian(legs));
  const double sigma_min = svd.singularValues()[kNumLegs - 1];
  const double sigma_max = svd.singularValues()[0];
  if (!(sigma_min > 1e-6 * sigma_max)) {
    std::ostringstream os;
    os << "platform geometry: the Jacobian at the neutral pose is singular (singular values "
       << sigma_max << " .. " << sigma_min << "); check the joint layout";
    throw std::invalid_argument(os.str());
  }
}

}  // namespace stewart
