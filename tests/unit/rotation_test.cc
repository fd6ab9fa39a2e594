#include "common/math/rotation.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

namespace stewart {
namespace {

Eigen::Vector3d RandomAngles(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.2, 1.2);
  return {u(rng), u(rng), u(rng)};
}

// Vee of a skew matrix.
Eigen::Vector3d Vee(const Eigen::Matrix3d& S) { return {S(2, 1), S(0, 2), S(1, 0)}; }

TEST(RotationTest, MatchesYawPitchRollComposition) {
  std::mt19937 rng(1);
  for (int n = 0; n < 100; ++n) {
    const Eigen::Vector3d a = RandomAngles(rng);
    const Eigen::Matrix3d expected = (Eigen::AngleAxisd(a[2], Eigen::Vector3d::UnitZ()) *
                                      Eigen::AngleAxisd(a[1], Eigen::Vector3d::UnitY()) *
                                      Eigen::AngleAxisd(a[0], Eigen::Vector3d::UnitX()))
                                         .toRotationMatrix();
    EXPECT_LT((CalcRotation(a) - expected).norm(), 1e-14);
    EXPECT_LT((CalcRotation(a) * CalcRotation(a).transpose() - Eigen::Matrix3d::Identity()).norm(),
              1e-14);
    EXPECT_NEAR(CalcRotation(a).determinant(), 1.0, 1e-14);
  }
}

// T(Θ)·Θ̇ must equal the angular velocity from Ṙ·Rᵀ = [ω×] (central differences).
TEST(RotationTest, BaseRateMatrixMatchesFiniteDifference) {
  std::mt19937 rng(2);
  const double h = 1e-6;
  for (int n = 0; n < 100; ++n) {
    const Eigen::Vector3d a = RandomAngles(rng);
    const Eigen::Vector3d a_dot = RandomAngles(rng);
    const Eigen::Matrix3d R_dot =
        (CalcRotation(a + h * a_dot) - CalcRotation(a - h * a_dot)) / (2.0 * h);
    const Eigen::Vector3d w_fd = Vee(R_dot * CalcRotation(a).transpose());
    EXPECT_LT((CalcEulerRateToBaseOmega(a) * a_dot - w_fd).norm(), 1e-8);
    // Body rate: Rᵀ·Ṙ = [ω_b×].
    const Eigen::Vector3d wb_fd = Vee(CalcRotation(a).transpose() * R_dot);
    EXPECT_LT((CalcEulerRateToBodyOmega(a) * a_dot - wb_fd).norm(), 1e-8);
  }
}

TEST(RotationTest, BodyRateMatrixDerivativeMatchesFiniteDifference) {
  std::mt19937 rng(3);
  const double h = 1e-6;
  for (int n = 0; n < 100; ++n) {
    const Eigen::Vector3d a = RandomAngles(rng);
    const Eigen::Vector3d a_dot = RandomAngles(rng);
    const Eigen::Matrix3d fd =
        (CalcEulerRateToBodyOmega(a + h * a_dot) - CalcEulerRateToBodyOmega(a - h * a_dot)) /
        (2.0 * h);
    EXPECT_LT((CalcEulerRateToBodyOmegaDot(a, a_dot) - fd).norm(), 1e-8);
  }
}

TEST(RotationTest, BodyRateIsRotatedBaseRate) {
  std::mt19937 rng(4);
  for (int n = 0; n < 50; ++n) {
    const Eigen::Vector3d a = RandomAngles(rng);
    EXPECT_LT(
        (CalcEulerRateToBodyOmega(a) - CalcRotation(a).transpose() * CalcEulerRateToBaseOmega(a))
            .norm(),
        1e-14);
  }
}

// The paper's eq. (8) matrix is not the rate matrix of its own Ry·Rx·Rz order, nor of ours.
TEST(RotationTest, PaperEquationEightIsNotARateMatrix) {
  const Eigen::Vector3d a(0.3, -0.2, 0.4);  // α, β, γ
  Eigen::Matrix3d paper;
  paper << std::cos(a[1]), 0, 0, 0, 1, -std::sin(a[0]), -std::sin(a[1]), 0, std::cos(a[0]);
  // Base angular velocity of R = Ry(β)·Rx(α)·Rz(γ) by finite differences.
  auto R_yxz = [](const Eigen::Vector3d& v) {
    return (Eigen::AngleAxisd(v[1], Eigen::Vector3d::UnitY()) *
            Eigen::AngleAxisd(v[0], Eigen::Vector3d::UnitX()) *
            Eigen::AngleAxisd(v[2], Eigen::Vector3d::UnitZ()))
        .toRotationMatrix();
  };
  const double h = 1e-6;
  Eigen::Matrix3d true_rate;
  for (int j = 0; j < 3; ++j) {
    const Eigen::Vector3d d = Eigen::Vector3d::Unit(j) * h;
    true_rate.col(j) = Vee((R_yxz(a + d) - R_yxz(a - d)) / (2 * h) * R_yxz(a).transpose());
  }
  EXPECT_GT((paper - true_rate).norm(), 0.1);
  EXPECT_GT((paper - CalcEulerRateToBaseOmega(a)).norm(), 0.1);
}

}  // namespace
}  // namespace stewart
