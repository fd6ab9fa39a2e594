// The laws beyond the paper (common/control/control_laws.h): convergence on the paper's
// scenario, Lyapunov-style reaching checks on random states, the super-twisting command's
// continuity, anti-windup at the force limit, the adaptive gain's bounds, and the contract
// that nothing non-finite leaves and nothing is allocated.

#include "common/control/control_laws.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "common/plant/platform_plant.h"
#include "common/sim/closed_loop.h"
#include "tests/unit/test_util.h"

namespace stewart {
namespace {

constexpr ControlLaw kBeyondThePaper[] = {ControlLaw::kIntegral, ControlLaw::kSuperTwisting,
                                          ControlLaw::kAdaptive, ControlLaw::kComputedTorque};
constexpr ControlLaw kAllLaws[] = {ControlLaw::kPaper, ControlLaw::kIntegral,
                                   ControlLaw::kSuperTwisting, ControlLaw::kAdaptive,
                                   ControlLaw::kComputedTorque};

ControllerModel Model(ControlLaw law) {
  ControllerModel m;
  m.geometry = MakeSixThreeGeometry(SixThreeLayout{});
  m.gains.law = law;
  m.gains.leg_force_limit = 1e9;  // no clamping unless a test asks for it
  return m;
}

SmcInput RandomInput(std::mt19937& rng, double error_scale = 0.01) {
  SmcInput in;
  in.pose = testing::RandomPoseInStroke(rng, MakeSixThreeGeometry(SixThreeLayout{}));
  in.pose_dot = testing::RandomVector(rng, 0.5);
  in.pose_ref = in.pose + testing::RandomVector(rng, error_scale);
  in.pose_dot_ref = in.pose_dot + testing::RandomVector(rng, 5.0 * error_scale);
  in.pose_ddot_ref = testing::RandomVector(rng, 1.0);
  return in;
}

// P̈ of a plant equal to the controller's model under the law's forces.
Vector6d PlantAcceleration(const ControllerModel& c, const SmcInput& in, const Vector6d& forces) {
  PlantModel plant;
  plant.geometry = c.geometry;
  plant.inertia = c.nominal;
  plant.leg_force_limit = 1e9;
  return CalcPoseAcceleration(plant, PlantState{in.pose, in.pose_dot}, forces, ExternalWrench{});
}

// stewart-sim hands the law the sensing's IK and J's LU (the at_pose overload); the controller
// service computes them itself: the two give the same forces bit for bit, for every law, and
// the paper's law is CalcSlidingModeControl.
TEST(ControlLawsTest, PrecomputedKinematicsGiveTheSameForcesBitForBit) {
  std::mt19937 rng(60);
  for (ControlLaw law : kAllLaws) {
    const ControllerModel c = Model(law);
    ControlLawState a_state, b_state;
    a_state.integral_armed = b_state.integral_armed = 0x3f;
    for (int n = 0; n < 200; ++n) {
      const SmcInput in = RandomInput(rng);
      PoseKinematics at_pose;
      CalcPoseKinematics(c.geometry, in.pose, &at_pose);
      const SmcOutput a = CalcControlLaw(c, in, at_pose, 1e-3, &a_state);
      const SmcOutput b = CalcControlLaw(c, in, 1e-3, &b_state);
      ASSERT_EQ(a.status, SmcStatus::kOk);
      EXPECT_EQ(a.leg_forces, b.leg_forces) << ToString(law);
      EXPECT_EQ(a.sliding, b.sliding) << ToString(law);
      if (law == ControlLaw::kPaper) {
        EXPECT_EQ(a.leg_forces, CalcSlidingModeControl(c, in).leg_forces);
      }
    }
    EXPECT_EQ(a_state.integral_e, b_state.integral_e);
    EXPECT_EQ(a_state.twisting_w, b_state.twisting_w);
  }
}

// Arming is bumpless: the step on which the integral law (or the twisting) takes over from
// the paper's law asks for the same forces as the paper's law would have, on the same input.
TEST(ControlLawsTest, TakingOverFromThePaperLawDoesNotJumpTheForces) {
  std::mt19937 rng(69);
  for (ControlLaw law : {ControlLaw::kIntegral, ControlLaw::kSuperTwisting}) {
    const ControllerModel c = Model(law);
    const ControllerModel paper = Model(ControlLaw::kPaper);
    int armed = 0;
    for (int n = 0; n < 200; ++n) {
      const SmcInput in = RandomInput(rng, 1e-4);  // inside the layer on most axes
      ControlLawState state;
      // Inside the layer long enough: this step arms every axis that is inside.
      state.twisting_inside.setConstant(1.0);
      CalcControlLaw(c, in, 1e-3, &state);
      const std::uint8_t mask =
          law == ControlLaw::kIntegral ? state.integral_armed : state.twisting_armed;
      if (mask != 0x3f) continue;  // an axis outside: not this test's case
      ++armed;
      // The next step, same input: the new law's forces equal the paper's.
      const SmcOutput next = CalcControlLaw(c, in, 1e-3, &state);
      const SmcOutput reference = CalcSlidingModeControl(paper, in);
      EXPECT_LT((next.leg_forces - reference.leg_forces).cwiseAbs().maxCoeff(), 1e-6)
          << ToString(law);
    }
    EXPECT_GT(armed, 50) << ToString(law);
  }
}

// Every law, on the nominal model, tracks the paper's reference after its transient.
TEST(ControlLawsTest, EachLawConvergesOnThePaperScenarioWithTheNominalModel) {
  for (ControlLaw law : kAllLaws) {
    ScenarioConfig sc;
    sc.plant.geometry = MakeSixThreeGeometry(SixThreeLayout{});
    sc.controller.geometry = sc.plant.geometry;
    sc.controller.gains.law = law;
    sc.duration = 4.0;
    sc.metrics_start = 2.0;
    const ScenarioResult r = RunScenario(sc);
    ASSERT_TRUE(r.ok) << ToString(law) << ": " << r.failure;
    EXPECT_LT(r.summary.max_error.head<3>().maxCoeff(), 5e-5) << ToString(law);  // 0.05 mm
    EXPECT_LT(r.summary.max_error.tail<3>().maxCoeff(), 5e-5) << ToString(law);
    // The PD baseline asks K_p·0.3 m = 120 m/s² of the first step's x error: it saturates.
    if (law != ControlLaw::kComputedTorque) {
      EXPECT_EQ(r.summary.saturated_steps, 0) << ToString(law);
    }
  }
}

// With a perfect model, outside the boundary layer the integral and adaptive laws obey
// ṡ = −K·sgn(s) per axis (K̂ for the adaptive one), so s·ṡ < 0: V = ½sᵀs decreases.
TEST(ControlLawsTest, OutsideTheLayerTheSlidingVariableDecreases) {
  std::mt19937 rng(61);
  for (ControlLaw law : {ControlLaw::kPaper, ControlLaw::kIntegral, ControlLaw::kAdaptive}) {
    const ControllerModel c = Model(law);
    const SmcGains& g = c.gains;
    for (int n = 0; n < 200; ++n) {
      const SmcInput in = RandomInput(rng, 0.1);  // |s| mostly ≫ φ
      ControlLawState state;
      state.integral_armed = 0x3f;  // the integral surface live on every axis
      state.integral_e = testing::RandomVector(rng, 0.0005);  // within integral_limit
      const ControlLawState before = state;
      const SmcOutput out = CalcControlLaw(c, in, 1e-3, &state);
      ASSERT_EQ(out.status, SmcStatus::kOk);
      const Vector6d e_dot = in.pose_dot - in.pose_dot_ref;
      const Vector6d acc = PlantAcceleration(c, in, out.leg_forces);
      const Vector6d e_ddot = acc - in.pose_ddot_ref;
      for (int i = 0; i < 6; ++i) {
        const double s = out.sliding[i];
        if (std::abs(s) <= g.phi[i]) continue;
        double s_dot = e_ddot[i] + g.lambda[i] * e_dot[i];
        double k = g.k[i];
        if (law == ControlLaw::kIntegral) {
          // s = (Λ+μ)e + ė + Λμ·z, z held outside the layer: ṡ = ë + (Λ+μ)ė.
          s_dot = e_ddot[i] + (g.lambda[i] + g.integral_rate[i]) * e_dot[i];
          EXPECT_EQ(state.integral_e[i], before.integral_e[i]) << "z moved outside the layer";
        }
        if (law == ControlLaw::kAdaptive) {
          k = g.k[i];  // K̂ started at K this step
          EXPECT_GT(state.adaptive_k[i], g.k[i]) << "K̂ must grow outside the layer";
        }
        EXPECT_LT(s * s_dot, 0.0) << ToString(law) << " axis " << i;
        EXPECT_NEAR(s_dot, -k * (s > 0 ? 1.0 : -1.0), 1e-6 * (1.0 + std::abs(s_dot)))
            << ToString(law) << " axis " << i;
      }
    }
  }
}

// Inside the layer the integral law's error obeys ë + (Λ+μ)ė + Λμ·e = ṡ: with a perfect
// model ṡ = −(K/φ)·s exactly, for random states and integrals.
TEST(ControlLawsTest, InsideTheLayerTheIntegralSurfaceObeysItsLinearLaw) {
  std::mt19937 rng(62);
  const ControllerModel c = Model(ControlLaw::kIntegral);
  const SmcGains& g = c.gains;
  int checked = 0;
  for (int n = 0; n < 400; ++n) {
    SmcInput in = RandomInput(rng, 1e-4);
    ControlLawState state;
    state.integral_armed = 0x3f;
    state.integral_e = testing::RandomVector(rng, 2e-5);
    const SmcOutput out = CalcControlLaw(c, in, 1e-3, &state);
    ASSERT_EQ(out.status, SmcStatus::kOk);
    const Vector6d e_dot = in.pose_dot - in.pose_dot_ref;
    const Vector6d e_ddot = PlantAcceleration(c, in, out.leg_forces) - in.pose_ddot_ref;
    for (int i = 0; i < 6; ++i) {
      if (std::abs(out.sliding[i]) > g.phi[i]) continue;
      const double s_dot = e_ddot[i] + (g.lambda[i] + g.integral_rate[i]) * e_dot[i] +
                           g.lambda[i] * g.integral_rate[i] * out.error[i];
      EXPECT_NEAR(s_dot, -g.k[i] * out.sliding[i] / g.phi[i], 1e-6);
      ++checked;
    }
  }
  EXPECT_GT(checked, 1000);
}

// The paper scenario with the plant's mass and inertia 1.5× the controller's model.
ScenarioConfig HeavyPlantScenario(ControlLaw law, double metrics_start) {
  ScenarioConfig sc;
  sc.plant.geometry = MakeSixThreeGeometry(SixThreeLayout{});
  sc.controller.geometry = sc.plant.geometry;
  sc.plant.inertia.mass *= 1.5;
  sc.plant.inertia.inertia_P *= 1.5;
  sc.controller.gains.law = law;
  sc.duration = 6.0;
  sc.metrics_start = metrics_start;
  return sc;
}

// The integral removes what the paper's law cannot: a constant model error (the plant 1.5×
// heavier than the model) leaves the paper's law ~1.2 mm off in heave, the integral law ≪ 0.01 mm.
TEST(ControlLawsTest, TheIntegralRemovesTheGravityMismatch) {
  const ScenarioResult paper = RunScenario(HeavyPlantScenario(ControlLaw::kPaper, 1.0));
  const ScenarioResult integral = RunScenario(HeavyPlantScenario(ControlLaw::kIntegral, 1.0));
  ASSERT_TRUE(paper.ok && integral.ok);
  EXPECT_GT(paper.summary.rms_error[kZ], 1e-3);
  EXPECT_LT(integral.summary.rms_error.maxCoeff(), 1e-5);
  EXPECT_LT(integral.summary.max_error.maxCoeff(), 5e-5);
  // No more chattering than the paper's boundary layer.
  EXPECT_LE(integral.summary.force_total_variation, 1.01 * paper.summary.force_total_variation);
}

// Super-twisting's command is continuous in s: across s = 0 the forces change by O(√|Δs|),
// where the sign law jumps by 2K·M̂.
TEST(ControlLawsTest, SuperTwistingCommandIsContinuousAcrossTheSurface) {
  std::mt19937 rng(63);
  ControllerModel st = Model(ControlLaw::kSuperTwisting);
  ControllerModel sign = Model(ControlLaw::kPaper);
  sign.gains.switching = SwitchingFunction::kSign;
  for (int n = 0; n < 50; ++n) {
    SmcInput in = RandomInput(rng);
    // Put s_z exactly on the surface, then just either side of it.
    const double s_z = st.gains.lambda[kZ] * (in.pose[kZ] - in.pose_ref[kZ]) +
                       (in.pose_dot[kZ] - in.pose_dot_ref[kZ]);
    in.pose_dot_ref[kZ] += s_z;
    for (double eps : {1e-4, 1e-6, 1e-8}) {
      SmcInput above = in, below = in;
      above.pose_dot_ref[kZ] -= eps;
      below.pose_dot_ref[kZ] += eps;
      ControlLawState armed;
      armed.twisting_armed = 0x3f;
      armed.twisting_w = testing::RandomVector(rng, 1.0);
      ControlLawState a = armed, b = armed, c, d;
      const double jump_st = (CalcControlLaw(st, above, 1e-3, &a).leg_forces -
                              CalcControlLaw(st, below, 1e-3, &b).leg_forces)
                                 .norm();
      const double jump_sign = (CalcControlLaw(sign, above, 1e-3, &c).leg_forces -
                                CalcControlLaw(sign, below, 1e-3, &d).leg_forces)
                                   .norm();
      // 2·k₁·√ε through M̂ (200 kg) and J⁻ᵀ (≤ ~1 per leg here): bounded by a few × that.
      EXPECT_LT(jump_st, 10.0 * 200.0 * 2.0 * st.gains.twisting_k1[kZ] * std::sqrt(eps));
      EXPECT_GT(jump_sign, 100.0);  // 2·K·m = 4000 N of heave, spread over the legs
    }
  }
}

// Super-twisting reaches s = 0 in finite time against a constant disturbance: the heavy plant
// leaves it at |s| ≪ the paper's φ·Δ/K.
TEST(ControlLawsTest, SuperTwistingRejectsAConstantDisturbance) {
  const ScenarioResult r = RunScenario(HeavyPlantScenario(ControlLaw::kSuperTwisting, 2.0));
  ASSERT_TRUE(r.ok);
  EXPECT_LT(r.summary.max_error.maxCoeff(), 5e-5);
  EXPECT_LT(r.summary.max_abs_sliding[kZ], 1e-3);  // the paper's law sits at φ·Δ/K ≈ 0.025
}

// Anti-windup: a step whose forces saturate leaves z and w where they were; both stay within
// their limits whatever the error.
TEST(ControlLawsTest, AntiWindupHoldsTheIntegralsAtSaturation) {
  std::mt19937 rng(64);
  for (ControlLaw law : {ControlLaw::kIntegral, ControlLaw::kSuperTwisting}) {
    ControllerModel c = Model(law);
    c.gains.leg_force_limit = 50.0;  // far below the holding force: every step saturates
    ControlLawState state;
    state.integral_armed = state.twisting_armed = 0x3f;
    // Small enough that every axis stays inside its layer (Λμ·z ≪ φ): held for saturation.
    state.integral_e = testing::RandomVector(rng, 1e-6);
    state.twisting_w = testing::RandomVector(rng, 1.0);
    const ControlLawState before = state;
    for (int n = 0; n < 100; ++n) {
      const SmcOutput out = CalcControlLaw(c, RandomInput(rng, 1e-6), 1e-3, &state);
      ASSERT_EQ(out.status, SmcStatus::kOk);
      ASSERT_NE(out.saturated_mask, 0);
      if (law == ControlLaw::kIntegral) {
        ASSERT_TRUE((out.sliding.cwiseAbs().array() <= c.gains.phi.array()).all());
      }
      EXPECT_LE(out.leg_forces.cwiseAbs().maxCoeff(), 50.0);
    }
    EXPECT_EQ(state.integral_e, before.integral_e) << ToString(law);
    EXPECT_EQ(state.twisting_w, before.twisting_w) << ToString(law);

    // Unsaturated, on hostile errors: the clamps hold.
    c.gains.leg_force_limit = 1e9;
    for (int n = 0; n < 2000; ++n) {
      CalcControlLaw(c, RandomInput(rng, 1e-4), 0.01, &state);
      ASSERT_TRUE((state.integral_e.cwiseAbs().array() <= c.gains.integral_limit.array()).all());
      ASSERT_TRUE((state.twisting_w.cwiseAbs().array() <= c.gains.twisting_w_limit.array()).all());
    }
  }
}

// The adaptive gain grows outside the layer, relaxes to K inside it, and stays in [K, K_max].
TEST(ControlLawsTest, AdaptiveGainGrowsOutsideDecaysInsideAndStaysBounded) {
  std::mt19937 rng(65);
  const ControllerModel c = Model(ControlLaw::kAdaptive);
  ControlLawState state;
  for (int n = 0; n < 500; ++n) CalcControlLaw(c, RandomInput(rng, 0.5), 1e-3, &state);
  EXPECT_EQ(state.adaptive_k, c.gains.adaptive_k_max);  // |s| ≫ φ for 0.5 s: at the bound
  const SmcInput on_target = [&] {
    SmcInput in = RandomInput(rng);
    in.pose_ref = in.pose;
    in.pose_dot_ref = in.pose_dot;
    return in;
  }();
  Vector6d last = state.adaptive_k;
  for (int n = 0; n < 5000; ++n) {
    CalcControlLaw(c, on_target, 1e-3, &state);
    ASSERT_TRUE((state.adaptive_k.array() <= last.array()).all());
    ASSERT_TRUE((state.adaptive_k.array() >= c.gains.k.array()).all());
    last = state.adaptive_k;
  }
  // σ = 1/s for 5 s: within e⁻⁵ of the way back to K.
  EXPECT_LT((state.adaptive_k - c.gains.k).maxCoeff(),
            0.01 * (c.gains.adaptive_k_max - c.gains.k).maxCoeff());
}

// The computed-torque baseline's closed loop is ë + K_d·ė + K_p·e = 0 with a perfect model.
TEST(ControlLawsTest, ComputedTorqueGivesItsLinearErrorDynamics) {
  std::mt19937 rng(66);
  const ControllerModel c = Model(ControlLaw::kComputedTorque);
  for (int n = 0; n < 100; ++n) {
    const SmcInput in = RandomInput(rng);
    ControlLawState state;
    const SmcOutput out = CalcControlLaw(c, in, 1e-3, &state);
    ASSERT_EQ(out.status, SmcStatus::kOk);
    const Vector6d e_ddot = PlantAcceleration(c, in, out.leg_forces) - in.pose_ddot_ref;
    const Vector6d residual = e_ddot + c.gains.kd.cwiseProduct(in.pose_dot - in.pose_dot_ref) +
                              c.gains.kp.cwiseProduct(out.error);
    EXPECT_LT(residual.norm(), 1e-8);
  }
}

TEST(ControlLawsTest, NonFiniteInputNeverReachesALegForceOrTheState) {
  std::mt19937 rng(67);
  for (ControlLaw law : kBeyondThePaper) {
    const ControllerModel c = Model(law);
    ControlLawState state;
    state.integral_armed = state.twisting_armed = 0x3f;
    for (int field = 0; field < 5; ++field) {
      for (double bad : {std::nan(""), double{INFINITY}, -double{INFINITY}}) {
        SmcInput in = RandomInput(rng);
        Vector6d* fields[] = {&in.pose, &in.pose_dot, &in.pose_ref, &in.pose_dot_ref,
                              &in.pose_ddot_ref};
        (*fields[field])[field] = bad;
        for (double dt : {1e-3, std::nan(""), -1.0, double{INFINITY}}) {
          const SmcOutput out = CalcControlLaw(c, in, dt, &state);
          EXPECT_EQ(out.status, SmcStatus::kNonFiniteInput) << ToString(law);
          EXPECT_EQ(out.leg_forces, Vector6d::Zero());
        }
      }
    }
    // A good input with a hostile dt: forces finite, state untouched.
    const ControlLawState before = state;
    for (double dt : {std::nan(""), -1.0, 0.0, double{INFINITY}}) {
      const SmcOutput out = CalcControlLaw(c, RandomInput(rng), dt, &state);
      EXPECT_TRUE(out.leg_forces.allFinite());
      EXPECT_EQ(state.integral_e, before.integral_e);
      EXPECT_EQ(state.twisting_w, before.twisting_w);
      EXPECT_EQ(state.twisting_inside, before.twisting_inside);
      EXPECT_EQ(state.adaptive_k, before.adaptive_k);
      EXPECT_EQ(state.adaptive_started, before.adaptive_started);
    }
    EXPECT_TRUE(state.integral_e.allFinite() && state.twisting_w.allFinite() &&
                state.adaptive_k.allFinite());
  }
}

TEST(ControlLawsTest, RejectsBadGains) {
  auto with = [](auto mutate) {
    SmcGains g;
    mutate(g);
    return g;
  };
  const SmcGains cases[] = {
      with([](SmcGains& g) { g.integral_rate[1] = 0.0; }),
      with([](SmcGains& g) { g.integral_limit[0] = std::nan(""); }),
      with([](SmcGains& g) { g.twisting_k1[3] = -1.0; }),
      with([](SmcGains& g) { g.twisting_k2[2] = double{INFINITY}; }),
      with([](SmcGains& g) { g.adaptive_k_max[0] = 5.0; }),  // below k = 10
      with([](SmcGains& g) { g.adaptive_rate[5] = 0.0; }),
      with([](SmcGains& g) { g.kp[4] = 0.0; }),
      with([](SmcGains& g) { g.kd[0] = -3.0; }),
  };
  EXPECT_NO_THROW(ValidateGains(SmcGains{}));
  for (const SmcGains& g : cases) EXPECT_THROW(ValidateGains(g), std::invalid_argument);
}

TEST(ControlLawsTest, ParsesEveryLawByName) {
  for (ControlLaw law : kAllLaws) {
    ControlLaw parsed = ControlLaw::kPaper;
    ASSERT_TRUE(ParseControlLaw(ToString(law), &parsed));
    EXPECT_EQ(parsed, law);
  }
  ControlLaw parsed;
  EXPECT_FALSE(ParseControlLaw("pid", &parsed));
}

TEST(ControlLawsTest, StepsDoNotAllocate) {
  std::mt19937 rng(68);
  for (ControlLaw law : kAllLaws) {
    const ControllerModel c = Model(law);
    const SmcInput in = RandomInput(rng);
    ControlLawState state;
    Eigen::internal::set_is_malloc_allowed(false);
    const SmcOutput out = CalcControlLaw(c, in, 1e-3, &state);
    Eigen::internal::set_is_malloc_allowed(true);
    EXPECT_EQ(out.status, SmcStatus::kOk);
  }
}

}  // namespace
}  // namespace stewart
