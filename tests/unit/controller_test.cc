#include "common/control/sliding_mode_controller.h"

#include <random>

#include <gtest/gtest.h>

#include "common/plant/platform_plant.h"
#include "tests/unit/test_util.h"

namespace stewart {
namespace {

ControllerModel Model(SwitchingFunction sw = SwitchingFunction::kSaturation) {
  ControllerModel m;
  m.geometry = MakeSixThreeGeometry(SixThreeLayout{});
  m.gains.switching = sw;
  m.gains.leg_force_limit = 1e9;  // no clamping unless a test asks for it
  return m;
}

SmcInput RandomInput(std::mt19937& rng) {
  SmcInput in;
  in.pose = testing::RandomPoseInStroke(rng, MakeSixThreeGeometry(SixThreeLayout{}));
  in.pose_dot = testing::RandomVector(rng, 0.5);
  in.pose_ref = in.pose + testing::RandomVector(rng, 0.01);
  in.pose_dot_ref = in.pose_dot + testing::RandomVector(rng, 0.05);
  in.pose_ddot_ref = testing::RandomVector(rng, 1.0);
  return in;
}

// With the controller's model equal to the plant, the closed loop obeys ṡ = −K·sw(s) (eq. 19):
// apply Γ to the plant's forward dynamics and compare ṡ = Λ·ė + P̈ − P̈_d.
TEST(ControllerTest, PerfectModelGivesReachingLaw) {
  std::mt19937 rng(50);
  for (auto sw :
       {SwitchingFunction::kSign, SwitchingFunction::kSaturation, SwitchingFunction::kSmooth}) {
    const ControllerModel c = Model(sw);
    PlantModel plant;
    plant.geometry = c.geometry;
    plant.inertia = c.nominal;
    plant.leg_force_limit = 1e9;
    for (int n = 0; n < 100; ++n) {
      const SmcInput in = RandomInput(rng);
      const SmcOutput out = CalcSlidingModeControl(c, in);
      ASSERT_EQ(out.status, SmcStatus::kOk);
      const Vector6d acc = CalcPoseAcceleration(plant, PlantState{in.pose, in.pose_dot},
                                                out.leg_forces, ExternalWrench{});
      const Vector6d s_dot =
          c.gains.lambda.cwiseProduct(in.pose_dot - in.pose_dot_ref) + acc - in.pose_ddot_ref;
      const Vector6d expected = -c.gains.k.cwiseProduct(CalcSwitching(c.gains, out.sliding));
      EXPECT_LT((s_dot - expected).norm(), 1e-9) << ToString(sw);
      EXPECT_LT(
          (out.sliding - (c.gains.lambda.cwiseProduct(out.error) + in.pose_dot - in.pose_dot_ref))
              .norm(),
          1e-15);
    }
  }
}

TEST(ControllerTest, SwitchingFunctions) {
  SmcGains g;
  Vector6d s;
  s << 0.1, -0.01, 0.0, 0.025, -0.2, 0.05;
  g.switching = SwitchingFunction::kSign;
  EXPECT_EQ(CalcSwitching(g, s), (Vector6d() << 1, -1, 0, 1, -1, 1).finished());
  g.switching = SwitchingFunction::kSaturation;
  EXPECT_LT((CalcSwitching(g, s) - (Vector6d() << 1, -0.2, 0, 0.5, -1, 1).finished()).norm(),
            1e-15);
  g.switching = SwitchingFunction::kSmooth;
  const Vector6d sm = CalcSwitching(g, s);
  EXPECT_LT((sm - s / (s.norm() + g.smooth_delta)).norm(), 1e-15);
  EXPECT_LT(sm.norm(), 1.0);
}

TEST(ControllerTest, ClampsAndReportsSaturatedLegs) {
  std::mt19937 rng(51);
  ControllerModel c = Model();
  c.gains.leg_force_limit = 500.0;  // below the holding force (≈ 330 N... per leg at rest)
  c.gains.k.setConstant(1000.0);
  SmcInput in = RandomInput(rng);
  in.pose_ref = in.pose + Vector6d::Constant(0.05);
  const SmcOutput out = CalcSlidingModeControl(c, in);
  ASSERT_EQ(out.status, SmcStatus::kOk);
  EXPECT_NE(out.saturated_mask, 0);
  for (int i = 0; i < 6; ++i) {
    EXPECT_LE(std::abs(out.leg_forces[i]), 500.0);
    if (out.saturated_mask & (1u << i)) {
      EXPECT_EQ(std::abs(out.leg_forces[i]), 500.0);
    }
  }
}

TEST(ControllerTest, NonFiniteInputNeverReachesALegForce) {
  std::mt19937 rng(52);
  const ControllerModel c = Model();
  for (int field = 0; field < 5; ++field) {
    for (double bad : {std::nan(""), double{INFINITY}, -double{INFINITY}}) {
      SmcInput in = RandomInput(rng);
      Vector6d* fields[] = {&in.pose, &in.pose_dot, &in.pose_ref, &in.pose_dot_ref,
                            &in.pose_ddot_ref};
      (*fields[field])[field] = bad;
      const SmcOutput out = CalcSlidingModeControl(c, in);
      EXPECT_EQ(out.status, SmcStatus::kNonFiniteInput);
      EXPECT_EQ(out.leg_forces, Vector6d::Zero());
    }
  }
}

TEST(ControllerTest, SingularJacobianGivesZeroForces) {
  ControllerModel c = Model();
  c.geometry.p_PoPi_P.setZero();
  SmcInput in{};
  in.pose = c.geometry.neutral_pose;
  in.pose_dot.setZero();
  in.pose_ref = in.pose;
  in.pose_dot_ref.setZero();
  in.pose_ddot_ref.setZero();
  const SmcOutput out = CalcSlidingModeControl(c, in);
  EXPECT_EQ(out.status, SmcStatus::kSingularJacobian);
  EXPECT_EQ(out.leg_forces, Vector6d::Zero());
}

TEST(ControllerTest, RejectsBadGains) {
  SmcGains g;
  EXPECT_NO_THROW(ValidateGains(g));
  g.lambda[2] = 0.0;
  EXPECT_THROW(ValidateGains(g), std::invalid_argument);
  g = SmcGains{};
  g.phi[0] = std::nan("");
  EXPECT_THROW(ValidateGains(g), std::invalid_argument);
  g = SmcGains{};
  g.leg_force_limit = -1.0;
  EXPECT_THROW(ValidateGains(g), std::invalid_argument);
}

TEST(ControllerTest, StepDoesNotAllocate) {
  std::mt19937 rng(53);
  const ControllerModel c = Model();
  const SmcInput in = RandomInput(rng);
  Eigen::internal::set_is_malloc_allowed(false);
  const SmcOutput out = CalcSlidingModeControl(c, in);
  Eigen::internal::set_is_malloc_allowed(true);
  EXPECT_EQ(out.status, SmcStatus::kOk);
}

}  // namespace
}  // namespace stewart
