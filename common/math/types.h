#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace stewart {

// Six-vectors and matrices of the task space and of the six legs.
using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;

// Index names into a pose P = [x y z roll pitch yaw] (m, rad).
inline constexpr int kX = 0;
inline constexpr int kY = 1;
inline constexpr int kZ = 2;
inline constexpr int kRoll = 3;
inline constexpr int kPitch = 4;
inline constexpr int kYaw = 5;
inline constexpr int kNumLegs = 6;

// Gravity (m/s²). The platform's model takes the paper's 9.81 (its experiment and the
// lockstep-equals-stewart-sim figures are computed with it); the cueing, which compares the
// specific force a pilot feels with an aircraft's, takes standard gravity (ISO 80000-3).
inline constexpr double kPaperGravity = 9.81;
inline constexpr double kStandardGravity = 9.80665;

// True when every coefficient is finite. x − x is +0 for a finite x and NaN for ±inf or NaN,
// and one NaN makes the sum NaN: a vectorised pass with no branch per coefficient. (Eigen's
// allFinite compares x − x with itself coefficient by coefficient, and g++ does not inline it:
// the ten checks of a simulated period took 10 % of its time.)
template <typename Derived>
inline bool AllFinite(const Eigen::MatrixBase<Derived>& v) {
  return (v - v).sum() == 0.0;
}

// Position part p_BoPo_B and Euler-angle part Θ = [roll pitch yaw] of a pose.
inline Eigen::Vector3d PositionOf(const Vector6d& pose) { return pose.head<3>(); }
inline Eigen::Vector3d AnglesOf(const Vector6d& pose) { return pose.tail<3>(); }

}  // namespace stewart
