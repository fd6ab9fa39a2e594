#include "common/kinematics/kinematics.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include <Eigen/LU>
#include <Eigen/SVD>

#include "common/math/rotation.h"

namespace stewart {

namespace {

// The inverse kinematics from the pose's sines and cosines (legs->trig, already set).
void CalcLegKinematicsFromTrig(const PlatformGeometry& geometry, const Vector6d& pose,
                               LegKinematics* legs) {
  legs->R_BP = CalcRotation(legs->trig);
  legs->T = CalcEulerRateToBaseOmega(legs->trig);
  // All six legs at once, a coordinate at a time (LegVectors): the square roots and divisions
  // run two at a time and side by side rather than as one chain of latencies.
  //   l_i = (p + R·p_i) − b_i,   L_i = ‖l_i‖,   n_i = l_i·(1/L_i)
  const Eigen::Matrix3d& R = legs->R_BP;
  const LegVectors& p_P = geometry.p_PoPi_P;
  const LegVectors& b_B = geometry.p_BoBi_B;
  LegVectors l_B;
  for (int r = 0; r < 3; ++r) {
    legs->p_PoPi_B.col(r) = R(r, 0) * p_P.col(0) + R(r, 1) * p_P.col(1) + R(r, 2) * p_P.col(2);
    l_B.col(r) = (Vector6d::Constant(pose[r]) + legs->p_PoPi_B.col(r)) - b_B.col(r);
  }
  legs->length = l_B.rowwise().squaredNorm().cwiseSqrt();
  const Vector6d inv_L = legs->length.cwiseInverse();
  legs->n_B = l_B.array().colwise() * inv_L.array();
}

}  // namespace

void CalcLegKinematics(const PlatformGeometry& geometry, const Vector6d& pose,
                       LegKinematics* legs) {
  legs->trig = EulerTrig::Of(AnglesOf(pose));
  CalcLegKinematicsFromTrig(geometry, pose, legs);
}

void CalcLegKinematics(const PlatformGeometry& geometry, const Vector6d& pose,
                       const EulerTrig& near, LegKinematics* legs) {
  legs->trig = EulerTrig::Near(near, AnglesOf(pose));
  CalcLegKinematicsFromTrig(geometry, pose, legs);
}

void CalcPoseKinematics(const PlatformGeometry& geometry, const Vector6d& pose,
                        PoseKinematics* kinematics) {
  CalcLegKinematics(geometry, pose, &kinematics->legs);
  FactorPoseJacobian(kinematics);
}

void FactorPoseJacobian(PoseKinematics* kinematics) {
  kinematics->pivot_ratio = kinematics->lu_J.Factor(CalcPoseJacobian(kinematics->legs));
}

namespace {

// Row i: a_i × b_i.
LegVectors CrossRows(const LegVectors& a, const LegVectors& b) {
  LegVectors c;
  c.col(0) = a.col(1).cwiseProduct(b.col(2)) - a.col(2).cwiseProduct(b.col(1));
  c.col(1) = a.col(2).cwiseProduct(b.col(0)) - a.col(0).cwiseProduct(b.col(2));
  c.col(2) = a.col(0).cwiseProduct(b.col(1)) - a.col(1).cwiseProduct(b.col(0));
  return c;
}

}  // namespace

Matrix6d CalcTwistJacobian(const LegKinematics& legs) {
  Matrix6d J_w;
  J_w.leftCols<3>() = legs.n_B;
  J_w.rightCols<3>() = CrossRows(legs.p_PoPi_B, legs.n_B);
  return J_w;
}

Matrix6d CalcPoseJacobian(const LegKinematics& legs) {
  Matrix6d J;
  J.leftCols<3>() = legs.n_B;
  J.rightCols<3>().noalias() = CrossRows(legs.p_PoPi_B, legs.n_B) * legs.T;
  return J;
}

Vector6d CalcLegWrench(const LegKinematics& legs, const Vector6d& leg_forces) {
  const LegVectors f_B = legs.n_B.array().colwise() * leg_forces.array();  // row i: Γ_i·n_i
  Vector6d w;
  w.head<3>() = f_B.colwise().sum().transpose();
  w.tail<3>() = CrossRows(legs.p_PoPi_B, f_B).colwise().sum().transpose();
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
