#include "common/dynamics/task_space_dynamics.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>
#include <Eigen/Eigenvalues>

#include "common/kinematics/kinematics.h"
#include "common/plant/platform_plant.h"
#include "tests/unit/test_util.h"

namespace stewart {
namespace {

RigidBodyInertia Asymmetric() {
  RigidBodyInertia b;
  b.mass = 200.0;
  b.inertia_P = {30.0, 42.0, 60.0};
  return b;
}

TaskSpaceDynamics At(const RigidBodyInertia& b, const Vector6d& P, const Vector6d& Pd) {
  TaskSpaceDynamics d;
  CalcTaskSpaceDynamics(b, P, Pd, &d);
  return d;
}

// A random platform and payload that ValidateInertia accepts: 500..3000 kg, the principal
// moments of a solid box with half-sides 0.2..1.5 m (so Ixx ≠ Iyy ≠ Izz, and the triangle
// inequality holds by construction), in one case in eight a thin plate whose thin axis is
// random, on the triangle inequality's edge (I_k = I_i + I_j exactly, which is still valid),
// and gravity 0..15 m/s². RigidBodyInertia holds principal moments only: there is no
// off-diagonal term to draw.
RigidBodyInertia RandomInertia(std::mt19937& rng) {
  std::uniform_real_distribution<double> mass(500.0, 3000.0), half(0.2, 1.5), g(0.0, 15.0);
  RigidBodyInertia b;
  b.mass = mass(rng);
  const double a2 = std::pow(half(rng), 2), b2 = std::pow(half(rng), 2),
               c2 = std::pow(half(rng), 2);
  b.inertia_P = b.mass / 3.0 * Eigen::Vector3d(b2 + c2, a2 + c2, a2 + b2);
  if (std::uniform_int_distribution<int>(0, 7)(rng) == 0) {
    const int k = std::uniform_int_distribution<int>(0, 2)(rng);
    b.inertia_P[k] = b.inertia_P[(k + 1) % 3] + b.inertia_P[(k + 2) % 3];
  }
  b.gravity = g(rng);
  return b;
}

TEST(DynamicsTest, MassMatrixIsSymmetricPositiveDefinite) {
  std::mt19937 rng(30);
  for (int n = 0; n < 200; ++n) {
    const Vector6d P = testing::RandomPose(rng, 0.55, 0.3, 0.2, 1.0);
    const Matrix6d M = At(Asymmetric(), P, Vector6d::Zero()).M;
    EXPECT_LT((M - M.transpose()).norm(), 1e-12);
    const Eigen::SelfAdjointEigenSolver<Matrix6d> eig(M);
    EXPECT_GT(eig.eigenvalues().minCoeff(), 0.0);
  }
}

// Property 2: Ṁ − 2C is skew-symmetric (Ṁ by central differences along Ṗ).
TEST(DynamicsTest, MdotMinusTwoCIsSkewSymmetric) {
  std::mt19937 rng(31);
  const double h = 1e-6;
  for (int n = 0; n < 200; ++n) {
    const Vector6d P = testing::RandomPose(rng, 0.55, 0.3, 0.2, 1.0);
    const Vector6d Pd = testing::RandomVector(rng, 2.0);
    const Matrix6d M_dot =
        (At(Asymmetric(), P + h * Pd, Pd).M - At(Asymmetric(), P - h * Pd, Pd).M) / (2 * h);
    const Matrix6d N = M_dot - 2.0 * At(Asymmetric(), P, Pd).C;
    EXPECT_LT((N + N.transpose()).norm(), 1e-6);
    // And xᵀ(Ṁ − 2C)x = 0 for any x.
    const Vector6d x = testing::RandomVector(rng, 1.0);
    EXPECT_NEAR(x.dot(N * x), 0.0, 1e-6);
  }
}

// Lagrange's equations: C·Ṗ must equal Ṁ·Ṗ − ∂K/∂P, the Coriolis/centrifugal terms of
// d/dt(∂K/∂Ṗ) − ∂K/∂P with K = ½ṖᵀM(P)Ṗ (both by central differences).
TEST(DynamicsTest, CoriolisMatchesLagrangeEquations) {
  std::mt19937 rng(32);
  const double h = 1e-6;
  for (int n = 0; n < 200; ++n) {
    const Vector6d P = testing::RandomPose(rng, 0.55, 0.3, 0.2, 1.0);
    const Vector6d Pd = testing::RandomVector(rng, 2.0);
    const RigidBodyInertia b = Asymmetric();
    const Matrix6d M_dot = (At(b, P + h * Pd, Pd).M - At(b, P - h * Pd, Pd).M) / (2 * h);
    Vector6d dK_dP;
    for (int j = 0; j < 6; ++j) {
      const Vector6d d = Vector6d::Unit(j) * h;
      dK_dP[j] = (CalcKineticEnergy(b, P + d, Pd) - CalcKineticEnergy(b, P - d, Pd)) / (2 * h);
    }
    const Vector6d expected = M_dot * Pd - dK_dP;
    EXPECT_LT((At(b, P, Pd).C * Pd - expected).norm(), 1e-6 * (1.0 + expected.norm()));
    EXPECT_NEAR(CalcKineticEnergy(b, P, Pd), 0.5 * Pd.dot(At(b, P, Pd).M * Pd), 1e-9);
  }
}

TEST(DynamicsTest, GravityActsOnHeaveOnly) {
  const Vector6d G = At(Asymmetric(), Vector6d::Constant(0.3), Vector6d::Zero()).G;
  EXPECT_EQ(G, (Vector6d() << 0, 0, 200.0 * 9.81, 0, 0, 0).finished());
}

// The controller's hot path CalcInverseDynamics (no 6×6 matrices: I ⊙ ω̇_b and ω_b × I·ω_b in
// body axes) must equal M(P)·a + C(P,Ṗ)·Ṗ + G(P) as CalcTaskSpaceDynamics forms them (Eᵀ·I_b·E,
// Eᵀ·I_b·Ė − Eᵀ·[(I_b·ω_b)×]·E), for random bodies, poses, rates and accelerations. The two are
// written separately, so a sign slip (ω × Iω against [(Iω)×]), a transpose, a dropped term, gravity
// on the wrong axis or the inertia's components mixed up (invisible with Ixx = Iyy) in either one
// fails here; hence asymmetric bodies, large rates (C·Ṗ comparable to M·a) and, in some cases, a
// zero rate or acceleration so that each term is also checked on its own. Not caught: an error in
// E or Ė, which both use (MdotMinusTwoCIsSkewSymmetric and CoriolisMatchesLagrangeEquations are
// the checks of those).
TEST(DynamicsTest, InverseDynamicsEqualsTheTaskSpaceModel) {
  std::mt19937 rng(35);
  const double rate_scales[] = {0.1, 1.0, 2.0, 6.0};
  const double acc_scales[] = {0.5, 5.0, 20.0};
  for (int n = 0; n < 20000; ++n) {
    const RigidBodyInertia b = RandomInertia(rng);
    ASSERT_NO_THROW(ValidateInertia(b)) << "case " << n << ": I = " << b.inertia_P.transpose();
    const Vector6d P = testing::RandomPose(rng, 0.55, 0.3, 0.2, 1.0);
    Vector6d Pd = testing::RandomVector(rng, rate_scales[n % 4]);
    Vector6d a = testing::RandomVector(rng, acc_scales[n % 3]);
    if (n % 7 == 0) Pd.setZero();  // M·a + G only
    if (n % 11 == 0) a.setZero();  // C·Ṗ + G only
    const TaskSpaceDynamics d = At(b, P, Pd);
    const Vector6d Ma = d.M * a;
    const Vector6d CPd = d.C * Pd;
    const Vector6d expected = Ma + CPd + d.G;
    const Vector6d q = CalcInverseDynamics(b, EulerTrig::Of(AnglesOf(P)), Pd, a);
    const double tolerance = 1e-9 * (Ma.norm() + CPd.norm() + d.G.norm() + 1.0);
    ASSERT_LT((q - expected).norm(), tolerance)
        << "case " << n << "\n  m = " << b.mass << " kg, I = [" << b.inertia_P.transpose()
        << "] kg·m², g = " << b.gravity << "\n  P = [" << P.transpose() << "]\n  Pd = ["
        << Pd.transpose() << "]\n  a = [" << a.transpose() << "]\n  inverse dynamics = ["
        << q.transpose() << "]\n  M·a + C·Pd + G = [" << expected.transpose() << "]";
  }
}

// The paper's M44 = Ix·Cβ²Cγ² + Ix·Cβ²Sγ² + Iy·Sβ² repeats I_x and depends on pitch. For
// R = Rz·Ry·Rx roll is the innermost rotation, E's first column is [1 0 0]ᵀ, and the roll-roll
// inertia is exactly I_x at every attitude; the yaw-yaw term is Ix·sin²β + Iz·cos²β (roll = 0).
TEST(DynamicsTest, RollRollInertiaIsNotThePapersM44) {
  const RigidBodyInertia b = Asymmetric();
  const double Ix = b.inertia_P.x(), Iy = b.inertia_P.y(), Iz = b.inertia_P.z();
  std::mt19937 rng(33);
  for (int n = 0; n < 50; ++n) {
    const Vector6d P = testing::RandomPose(rng, 0.55, 0.3, 0.2, 1.0);
    EXPECT_NEAR(At(b, P, Vector6d::Zero()).M(3, 3), Ix, 1e-12);
  }
  const double beta = 0.4, c = std::cos(beta), s = std::sin(beta);
  Vector6d P = Vector6d::Zero();
  P[kPitch] = beta;
  const Matrix6d M = At(b, P, Vector6d::Zero()).M;
  EXPECT_NEAR(M(5, 5), Ix * s * s + Iz * c * c, 1e-12);
  EXPECT_NEAR(M(3, 5), -Ix * s, 1e-12);
  const double paper_m44 = Ix * c * c + Iy * s * s;
  EXPECT_GT(std::abs(M(3, 3) - paper_m44), 1.0);
}

// Two derivations cross-checked: the plant integrates Newton-Euler directly; the controller
// uses the Lagrangian task-space form. P̈ must agree: M·P̈ + C·Ṗ + G = Jᵀ·Γ + [f; Tᵀτ].
TEST(DynamicsTest, NewtonEulerPlantMatchesLagrangianModel) {
  std::mt19937 rng(34);
  PlantModel model;
  model.geometry = MakeSixThreeGeometry(SixThreeLayout{});
  model.inertia = Asymmetric();
  for (int n = 0; n < 200; ++n) {
    PlantState x;
    x.pose = testing::RandomPoseInStroke(rng, model.geometry);
    x.pose_dot = testing::RandomVector(rng, 1.5);
    const Vector6d gamma = testing::RandomVector(rng, 2000.0);
    ExternalWrench w;
    w.force_B = testing::RandomVector(rng, 100.0).head<3>();
    w.torque_B = testing::RandomVector(rng, 50.0).head<3>();
    const Vector6d acc = CalcPoseAcceleration(model, x, gamma, w);

    LegKinematics legs;
    CalcLegKinematics(model.geometry, x.pose, &legs);
    const TaskSpaceDynamics d = At(model.inertia, x.pose, x.pose_dot);
    Vector6d q = CalcPoseJacobian(legs).transpose() * gamma;
    q.head<3>() += w.force_B;
    q.tail<3>() += legs.T.transpose() * w.torque_B;
    const Vector6d residual = d.M * acc + d.C * x.pose_dot + d.G - q;
    EXPECT_LT(residual.norm(), 1e-9 * (1.0 + q.norm()));
  }
}

// Torque-free motion without gravity conserves kinetic energy: 60 s of RK4 at 1 ms on a
// tumbling asymmetric body with massless, force-free legs.
TEST(DynamicsTest, TorqueFreeMotionConservesKineticEnergy) {
  PlantModel model;
  model.geometry = MakeSixThreeGeometry(SixThreeLayout{});
  model.inertia = Asymmetric();
  model.inertia.gravity = 0.0;
  model.end_stop_stiffness = 0.0;
  model.end_stop_damping = 0.0;
  PlantState x;
  x.pose = model.geometry.neutral_pose;
  x.pose_dot << 0.01, -0.02, 0.005, 0.15, -0.1, 0.8;
  const double K0 = CalcKineticEnergy(model.inertia, x.pose, x.pose_dot);
  double worst = 0.0;
  for (int k = 0; k < 60000; ++k) {
    x = StepPlantRk4(model, x, Vector6d::Zero(), ExternalWrench{}, 1e-3);
    if (k % 100 == 0) {
      worst = std::max(worst, std::abs(CalcKineticEnergy(model.inertia, x.pose, x.pose_dot) - K0));
    }
  }
  EXPECT_LT(worst / K0, 1e-9);
  // The body did tumble: yaw advanced by tens of radians' worth of rotation.
  EXPECT_GT(std::abs(x.pose[kYaw]), 1.0);
}

}  // namespace
}  // namespace stewart
