#include "common/math/rotation.h"

#include <cmath>
#include <cstdio>
#include <limits>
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

// Near's angle sums against the library's sines and cosines: within a few ulp for every
// shift up to kNearAngle, exact for no shift, and Of itself beyond it or for non-finite angles.
TEST(RotationTest, TrigNearAPoseIsTheTrigThereToAFewUlp) {
  std::mt19937 rng(41);
  std::uniform_real_distribution<double> shift(-EulerTrig::kNearAngle, EulerTrig::kNearAngle);
  double worst = 0.0;
  for (int n = 0; n < 20000; ++n) {
    const Eigen::Vector3d a = RandomAngles(rng);
    const EulerTrig near = EulerTrig::Of(a);
    // Shifts of every size down to 1e-12 rad, as a period's motion at any speed gives.
    const double scale = std::pow(10.0, -12.0 * (n % 13) / 12.0);
    const Eigen::Vector3d b = a + scale * Eigen::Vector3d(shift(rng), shift(rng), shift(rng));
    const EulerTrig t = EulerTrig::Near(near, b), exact = EulerTrig::Of(b);
    const double d[] = {t.cr - exact.cr, t.sr - exact.sr, t.cp - exact.cp,
                        t.sp - exact.sp, t.cy - exact.cy, t.sy - exact.sy};
    for (double x : d) worst = std::max(worst, std::abs(x));
    EXPECT_EQ(t.rpy, b);
    EXPECT_NEAR(t.cr * t.cr + t.sr * t.sr, 1.0, 1e-15);
  }
  EXPECT_LE(worst, 4.5e-16);  // two ulp of 1
  std::printf("worst difference from sin/cos: %.3g\n", worst);

  const Eigen::Vector3d a(0.3, -0.2, 1.1);
  const EulerTrig near = EulerTrig::Of(a);
  const EulerTrig same = EulerTrig::Near(near, a);
  EXPECT_EQ(same.cr, near.cr);
  EXPECT_EQ(same.sr, near.sr);
  EXPECT_EQ(same.cy, near.cy);
  EXPECT_EQ(same.sy, near.sy);
  // Beyond the bound, or not finite: the library's values (NaN propagates).
  for (const Eigen::Vector3d& b :
       {Eigen::Vector3d(a + Eigen::Vector3d(0.0, 0.02, 0.0)), Eigen::Vector3d(1.0, 2.0, -3.0)}) {
    const EulerTrig far = EulerTrig::Near(near, b), exact = EulerTrig::Of(b);
    EXPECT_EQ(far.sp, exact.sp);
    EXPECT_EQ(far.cp, exact.cp);
  }
  const EulerTrig nan =
      EulerTrig::Near(near, Eigen::Vector3d(0.3, std::numeric_limits<double>::quiet_NaN(), 1.1));
  EXPECT_TRUE(std::isnan(nan.sp) && std::isnan(nan.cp));
  EXPECT_EQ(nan.cr, std::cos(0.3));
}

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
