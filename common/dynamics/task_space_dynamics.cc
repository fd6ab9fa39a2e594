#include "common/dynamics/task_space_dynamics.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "common/math/rotation.h"

namespace stewart {

void CalcTaskSpaceDynamics(const RigidBodyInertia& inertia, const Vector6d& pose,
                           const Vector6d& pose_dot, TaskSpaceDynamics* d) {
  const Eigen::Vector3d rpy = AnglesOf(pose);
  const Eigen::Vector3d rpy_dot = AnglesOf(pose_dot);
  const Eigen::Matrix3d E = CalcEulerRateToBodyOmega(rpy);
  const Eigen::Matrix3d E_dot = CalcEulerRateToBodyOmegaDot(rpy, rpy_dot);
  const Eigen::Matrix3d I_P = inertia.inertia_P.asDiagonal();
  const Eigen::Vector3d w_BP_P = E * rpy_dot;
  const Eigen::Matrix3d EtI = E.transpose() * I_P;

  d->M.setZero();
  d->M.topLeftCorner<3, 3>().diagonal().setConstant(inertia.mass);
  d->M.bottomRightCorner<3, 3>().noalias() = EtI * E;

  d->C.setZero();
  d->C.bottomRightCorner<3, 3>().noalias() = EtI * E_dot - E.transpose() * Skew(I_P * w_BP_P) * E;

  d->G.setZero();
  d->G[kZ] = inertia.mass * inertia.gravity;
}

Vector6d CalcInverseDynamics(const RigidBodyInertia& inertia, const EulerTrig& trig,
                             const Vector6d& pose_dot, const Vector6d& acceleration) {
  // Rotational part: Eᵀ·(I_P·(E·Θ̈ + Ė·Θ̇) + ω_b × I_P·ω_b), which equals the M and C rows.
  const Eigen::Vector3d rpy_dot = AnglesOf(pose_dot);
  const Eigen::Matrix3d E = CalcEulerRateToBodyOmega(trig);
  const Eigen::Vector3d w_BP_P = E * rpy_dot;
  const Eigen::Vector3d alpha_BP_P =
      E * AnglesOf(acceleration) + CalcEulerRateToBodyOmegaDot(trig, rpy_dot) * rpy_dot;
  const Eigen::Vector3d& I = inertia.inertia_P;
  Vector6d q;
  q.head<3>() = inertia.mass * PositionOf(acceleration);
  q[kZ] += inertia.mass * inertia.gravity;
  q.tail<3>() = E.transpose() * (I.cwiseProduct(alpha_BP_P) + w_BP_P.cross(I.cwiseProduct(w_BP_P)));
  return q;
}

double CalcKineticEnergy(const RigidBodyInertia& inertia, const Vector6d& pose,
                         const Vector6d& pose_dot) {
  const Eigen::Vector3d w_BP_P = CalcEulerRateToBodyOmega(AnglesOf(pose)) * AnglesOf(pose_dot);
  return 0.5 * inertia.mass * PositionOf(pose_dot).squaredNorm() +
         0.5 * w_BP_P.dot(inertia.inertia_P.cwiseProduct(w_BP_P));
}

void ValidateInertia(const RigidBodyInertia& inertia) {
  std::ostringstream os;
  if (!(std::isfinite(inertia.mass) && inertia.mass > 0.0)) {
    os << "mass " << inertia.mass << " kg must be finite and > 0";
  } else if (!(inertia.inertia_P.allFinite() && (inertia.inertia_P.array() > 0.0).all())) {
    os << "principal inertias [" << inertia.inertia_P.transpose()
       << "] kg·m² must be finite and > 0";
  } else {
    const Eigen::Vector3d& I = inertia.inertia_P;
    // A rigid body's principal moments satisfy the triangle inequality.
    if (I.x() > I.y() + I.z() || I.y() > I.x() + I.z() || I.z() > I.x() + I.y()) {
      os << "principal inertias [" << I.transpose()
         << "] kg·m² violate the triangle inequality of a rigid body";
    } else if (!(std::isfinite(inertia.gravity) && inertia.gravity >= 0.0)) {
      os << "gravity " << inertia.gravity << " m/s² must be finite and >= 0";
    } else {
      return;
    }
  }
  throw std::invalid_argument("platform inertia: " + os.str());
}

}  // namespace stewart
