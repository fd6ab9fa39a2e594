#include "common/kinematics/kinematics.h"

#include <random>

#include <gtest/gtest.h>

#include "common/kinematics/forward_kinematics.h"
#include "tests/unit/test_util.h"

namespace stewart {
namespace {

const PlatformGeometry& Geometry() {
  static const PlatformGeometry g = MakeSixThreeGeometry(SixThreeLayout{});
  return g;
}

TEST(GeometryTest, DefaultLayoutIsSixThree) {
  const PlatformGeometry& g = Geometry();
  ValidatePlatformKinematics(g);
  for (int k = 0; k < 3; ++k) {
    // Two legs share each platform joint; their base joints are at 120°k ± 45° on r = 1 m.
    EXPECT_EQ(g.p_PoPi_P.row(2 * k), g.p_PoPi_P.row(2 * k + 1));
    EXPECT_NEAR(g.p_PoPi_P.row(2 * k).norm(), 0.6, 1e-15);
    EXPECT_NEAR(g.p_BoBi_B.row(2 * k).norm(), 1.0, 1e-15);
    const double a0 = std::atan2(g.p_BoBi_B.row(2 * k).y(), g.p_BoBi_B.row(2 * k).x());
    const double a1 = std::atan2(g.p_BoBi_B.row(2 * k + 1).y(), g.p_BoBi_B.row(2 * k + 1).x());
    EXPECT_NEAR(std::remainder(a1 - a0, 2 * M_PI), M_PI / 2, 1e-12);
  }
  // All legs equal at neutral by symmetry.
  const Vector6d L = CalcLegLengths(g, g.neutral_pose);
  EXPECT_NEAR(L.maxCoeff() - L.minCoeff(), 0.0, 1e-14);
}

TEST(GeometryTest, RejectsBrokenGeometry) {
  PlatformGeometry g = Geometry();
  g.leg_length_max = 0.6;  // neutral legs are ≈ 0.90 m
  EXPECT_THROW(ValidatePlatformKinematics(g), std::invalid_argument);
  g = Geometry();
  // Collapse every platform joint to the centre: J loses rank (no moment arm).
  g.p_PoPi_P.setZero();
  EXPECT_THROW(ValidatePlatformKinematics(g), std::invalid_argument);
}

TEST(KinematicsTest, LegVectorsCloseTheLoop) {
  std::mt19937 rng(10);
  for (int n = 0; n < 100; ++n) {
    const Vector6d P = testing::RandomPoseInStroke(rng, Geometry());
    LegKinematics legs;
    CalcLegKinematics(Geometry(), P, &legs);
    for (int i = 0; i < 6; ++i) {
      // B_i + L_i·n_i must land on the platform joint c + R·p_i.
      const Eigen::Vector3d end =
          Geometry().p_BoBi_B.row(i).transpose() + legs.length[i] * legs.n_B.row(i).transpose();
      const Eigen::Vector3d joint =
          P.head<3>() + legs.R_BP * Geometry().p_PoPi_P.row(i).transpose();
      EXPECT_LT((end - joint).norm(), 1e-14);
      EXPECT_NEAR(legs.n_B.row(i).norm(), 1.0, 1e-15);
    }
  }
}

// L̇ = J·Ṗ exactly: J against central differences of L(P) (step 1e-6, tolerance 1e-8).
TEST(KinematicsTest, PoseJacobianMatchesFiniteDifference) {
  std::mt19937 rng(11);
  const double h = 1e-6;
  for (int n = 0; n < 100; ++n) {
    const Vector6d P = testing::RandomPoseInStroke(rng, Geometry());
    LegKinematics legs;
    CalcLegKinematics(Geometry(), P, &legs);
    const Matrix6d J = CalcPoseJacobian(legs);
    for (int j = 0; j < 6; ++j) {
      const Vector6d d = Vector6d::Unit(j) * h;
      const Vector6d fd =
          (CalcLegLengths(Geometry(), P + d) - CalcLegLengths(Geometry(), P - d)) / (2 * h);
      EXPECT_LT((J.col(j) - fd).norm(), 1e-8) << "column " << j;
    }
  }
}

// The paper's J (J_ω) applied to Euler-angle rates is wrong away from zero angles.
TEST(KinematicsTest, TwistJacobianDiffersFromPoseJacobianAwayFromLevel) {
  Vector6d P;
  P << 0.05, -0.02, 0.6, 0.2, -0.25, 0.3;
  LegKinematics legs;
  CalcLegKinematics(Geometry(), P, &legs);
  const Matrix6d J = CalcPoseJacobian(legs);
  const Matrix6d J_w = CalcTwistJacobian(legs);
  EXPECT_GT((J - J_w).norm(), 0.05);
  // At level orientation T = I only when pitch = yaw = 0: then both agree.
  CalcLegKinematics(Geometry(), Geometry().neutral_pose, &legs);
  EXPECT_LT((CalcPoseJacobian(legs) - CalcTwistJacobian(legs)).norm(), 1e-15);
}

// Static equilibrium: Γ = J⁻ᵀ·G must give legs whose forces balance the weight by Newton's
// laws (Σ Γ_i n_i = m g ẑ, Σ (R p_i) × Γ_i n_i = 0), cross-checking Jᵀ as the force map.
TEST(KinematicsTest, TransposeJacobianMapsLegForcesToWrench) {
  std::mt19937 rng(12);
  for (int n = 0; n < 50; ++n) {
    const Vector6d P = testing::RandomPoseInStroke(rng, Geometry());
    LegKinematics legs;
    CalcLegKinematics(Geometry(), P, &legs);
    const Vector6d gamma = testing::RandomVector(rng, 1000.0);
    Eigen::Vector3d force = Eigen::Vector3d::Zero(), torque = Eigen::Vector3d::Zero();
    for (int i = 0; i < 6; ++i) {
      const Eigen::Vector3d n_i = legs.n_B.row(i).transpose();
      force += gamma[i] * n_i;
      torque += legs.p_PoPi_B.row(i).transpose().cross(gamma[i] * n_i);
    }
    const Vector6d q = CalcPoseJacobian(legs).transpose() * gamma;
    EXPECT_LT((q.head<3>() - force).norm(), 1e-9);
    EXPECT_LT((q.tail<3>() - legs.T.transpose() * torque).norm(), 1e-9);
  }
}

TEST(ForwardKinematicsTest, InvertsInverseKinematicsFromColdStart) {
  std::mt19937 rng(20);
  int worst_iterations = 0;
  for (int n = 0; n < 500; ++n) {
    const Vector6d P = testing::RandomPoseInStroke(rng, Geometry());
    const FkResult r =
        SolveForwardKinematics(Geometry(), CalcLegLengths(Geometry(), P), Geometry().neutral_pose);
    ASSERT_EQ(r.status, FkStatus::kOk) << ToString(r.status) << " at " << P.transpose();
    EXPECT_LT((r.pose - P).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_LE(r.residual, 1e-11);
    worst_iterations = std::max(worst_iterations, r.iterations);
  }
  EXPECT_LE(worst_iterations, 10);
}

TEST(ForwardKinematicsTest, WarmStartConvergesInFewIterations) {
  std::mt19937 rng(21);
  for (int n = 0; n < 500; ++n) {
    const Vector6d P = testing::RandomPoseInStroke(rng, Geometry());
    // The previous pose of a platform moving at 1 m/s and 1 rad/s sampled at 1 kHz.
    const Vector6d previous = P - testing::RandomVector(rng, 1e-3);
    const FkResult r = SolveForwardKinematics(Geometry(), CalcLegLengths(Geometry(), P), previous);
    ASSERT_EQ(r.status, FkStatus::kOk);
    EXPECT_LT((r.pose - P).cwiseAbs().maxCoeff(), 1e-10);
    EXPECT_LE(r.iterations, 3);
  }
}

// A sensing loop's solve: seeded each period with the previous solution's IK and J's factors
// (which share storage with the legs the new solution goes to) and a prediction of the pose.
// Every solution is Newton's to within the tolerance, its IK is the full IK of its pose bit
// for bit, and the chord step lands within tolerance in one iteration nearly every period.
TEST(ForwardKinematicsTest, AChordStepFromThePreviousSolutionGivesNewtonsSolution) {
  std::mt19937 rng(23);
  const double dt = 0.001;
  int one_iteration = 0, steps = 0;
  for (int trial = 0; trial < 8; ++trial) {
    // Motion about a random pose: up to ~0.5 m/s and ~1 rad/s, at 0.5-3 rad/s.
    const Vector6d centre = testing::RandomPoseInStroke(rng, Geometry(), 0.15, 0.15);
    const Vector6d amplitude = testing::RandomVector(rng, 0.1).cwiseAbs();
    std::uniform_real_distribution<double> w(0.5, 3.0);
    Vector6d omega;
    for (int i = 0; i < 6; ++i) omega[i] = w(rng);
    auto pose_at = [&](double t) {
      return Vector6d(centre + amplitude.cwiseProduct((omega * t).array().sin().matrix()));
    };
    auto rate_at = [&](double t) {
      return Vector6d(
          amplitude.cwiseProduct(omega).cwiseProduct((omega * t).array().cos().matrix()));
    };
    PoseKinematics k;  // empty at first: the first solve is Newton's
    for (int n = 0; n < 300; ++n) {
      const double t = n * dt;
      const Vector6d guess =
          n == 0 ? centre
                 : Vector6d(pose_at(t - dt) +
                            0.5 * dt * (3.0 * rate_at(t - dt) - rate_at(t - 2 * dt)));
      const Vector6d L = CalcLegLengths(Geometry(), pose_at(t));
      const FkResult r = SolveForwardKinematics(Geometry(), L, guess, {}, &k.legs, &k);
      const FkResult newton = SolveForwardKinematics(Geometry(), L, guess);
      ASSERT_EQ(r.status, FkStatus::kOk) << trial << " " << n;
      ASSERT_EQ(newton.status, FkStatus::kOk);
      EXPECT_LE(r.residual, FkOptions{}.tolerance);
      EXPECT_LT((r.pose - newton.pose).cwiseAbs().maxCoeff(), 1e-10) << trial << " " << n;
      LegKinematics fresh;
      CalcLegKinematics(Geometry(), r.pose, &fresh);
      ASSERT_EQ(k.legs.length, fresh.length);
      ASSERT_EQ(k.legs.n_B, fresh.n_B);
      ASSERT_EQ(k.legs.R_BP, fresh.R_BP);
      EXPECT_LE(r.iterations, 2);
      if (n > 1) {
        ++steps;
        one_iteration += r.iterations == 1;
      }
      FactorPoseJacobian(&k);
    }
  }
  std::printf("chord step within tolerance at once: %d of %d periods\n", one_iteration, steps);
  EXPECT_GE(one_iteration, 0.95 * steps);
}

// A seed from far away, or a singular one, cannot make the solve fail: the chord step is kept
// only when it reduces the residual, otherwise the solve is Newton's from the guess (a kept
// step from a far seed may cost an iteration or two more than Newton's).
TEST(ForwardKinematicsTest, AFarOrSingularSeedFallsBackToNewton) {
  std::mt19937 rng(24);
  for (int n = 0; n < 300; ++n) {
    const Vector6d P = testing::RandomPoseInStroke(rng, Geometry());
    const Vector6d guess = P - testing::RandomVector(rng, 1e-3);
    const Vector6d L = CalcLegLengths(Geometry(), P);
    const FkResult newton = SolveForwardKinematics(Geometry(), L, guess);
    ASSERT_EQ(newton.status, FkStatus::kOk);

    PoseKinematics far;
    CalcPoseKinematics(Geometry(), testing::RandomPoseInStroke(rng, Geometry()), &far);
    const FkResult r = SolveForwardKinematics(Geometry(), L, guess, {}, nullptr, &far);
    ASSERT_EQ(r.status, FkStatus::kOk) << n;
    EXPECT_LT((r.pose - P).cwiseAbs().maxCoeff(), 1e-10);
    EXPECT_LE(r.residual, FkOptions{}.tolerance);

    PoseKinematics singular;  // pivot_ratio 0: not used at all
    const FkResult s = SolveForwardKinematics(Geometry(), L, guess, {}, nullptr, &singular);
    ASSERT_EQ(s.status, FkStatus::kOk);
    EXPECT_EQ(s.pose, newton.pose);
    EXPECT_EQ(s.iterations, newton.iterations);
  }
}

TEST(ForwardKinematicsTest, ReportsInvalidInput) {
  Vector6d L = CalcLegLengths(Geometry(), Geometry().neutral_pose);
  L[2] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(SolveForwardKinematics(Geometry(), L, Geometry().neutral_pose).status,
            FkStatus::kInvalidInput);
  L = CalcLegLengths(Geometry(), Geometry().neutral_pose);
  L[0] = 2.5;  // far beyond the 1.30 m stroke
  EXPECT_EQ(SolveForwardKinematics(Geometry(), L, Geometry().neutral_pose).status,
            FkStatus::kInvalidInput);
}

TEST(ForwardKinematicsTest, ReportsUnreachableLengthsInsteadOfAWrongPose) {
  // Inside the stroke, but no assembly exists: one leg much longer than its neighbours.
  Vector6d L = Vector6d::Constant(0.55);
  L[0] = 1.3;
  L[1] = 1.3;
  const FkResult r = SolveForwardKinematics(Geometry(), L, Geometry().neutral_pose);
  if (r.status == FkStatus::kOk) {
    // If a pose is returned it must really have these leg lengths.
    EXPECT_LT((CalcLegLengths(Geometry(), r.pose) - L).cwiseAbs().maxCoeff(), 1e-10);
  } else {
    EXPECT_TRUE(r.status == FkStatus::kNotConverged || r.status == FkStatus::kLeftWorkspace ||
                r.status == FkStatus::kSingularJacobian)
        << ToString(r.status);
  }
}

TEST(ForwardKinematicsTest, ReportsSingularJacobian) {
  // Platform joints all at the centre: the Jacobian has no rotational rank.
  PlatformGeometry g = Geometry();
  g.p_PoPi_P.setZero();
  Vector6d P = g.neutral_pose;
  P[kX] = 0.01;
  const FkResult r = SolveForwardKinematics(g, CalcLegLengths(g, P), g.neutral_pose);
  EXPECT_EQ(r.status, FkStatus::kSingularJacobian);
}

TEST(ForwardKinematicsTest, WarmStartDoesNotAllocate) {
  const Vector6d P = Geometry().neutral_pose + Vector6d::Constant(0.01);
  const Vector6d L = CalcLegLengths(Geometry(), P);
  Eigen::internal::set_is_malloc_allowed(false);
  const FkResult r = SolveForwardKinematics(Geometry(), L, Geometry().neutral_pose);
  Eigen::internal::set_is_malloc_allowed(true);
  EXPECT_EQ(r.status, FkStatus::kOk);
}

}  // namespace
}  // namespace stewart
