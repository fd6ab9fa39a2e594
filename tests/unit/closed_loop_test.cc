#include "common/sim/closed_loop.h"

#include <gtest/gtest.h>

#include "common/config/stewart_config.h"

namespace stewart {
namespace {

ScenarioResult RunPaper(double mass_scale, double inertia_scale,
                        SwitchingFunction sw = SwitchingFunction::kSaturation) {
  StewartConfig c = DefaultConfig();
  c.scaling.mass_scale = mass_scale;
  c.scaling.inertia_scale = inertia_scale;
  c.gains.switching = sw;
  return RunScenario(MakeScenarioConfig(c));
}

// Must show: nominal model, RMS position error ≤ 0.01 mm per axis after 5 s.
TEST(ClosedLoopTest, NominalTrackingWithinTenMicrometres) {
  const ScenarioResult r = RunPaper(1.0, 1.0);
  ASSERT_TRUE(r.ok) << r.failure;
  EXPECT_EQ(r.summary.steps, 20000);
  for (int i = 0; i < 3; ++i) EXPECT_LE(r.summary.rms_error[i], 1e-5) << "axis " << i;
  for (int i = 3; i < 6; ++i) EXPECT_LE(r.summary.rms_error[i], 1e-5) << "axis " << i;
  EXPECT_LE(r.summary.peak_leg_force, 5000.0);
  EXPECT_GE(r.summary.leg_length_min, 0.50);
  EXPECT_LE(r.summary.leg_length_max, 1.30);
}

// Must show: plant mass and inertia ×1.5 and ×0.5 against the nominal model: every error
// stays inside φ/λ = 2.5 mm after 5 s, and no leg force exceeds its limit.
class RobustnessTest : public ::testing::TestWithParam<double> {};

TEST_P(RobustnessTest, ErrorStaysInsideBoundaryLayerBound) {
  const ScenarioResult r = RunPaper(GetParam(), GetParam());
  ASSERT_TRUE(r.ok) << r.failure;
  const double bound = 0.05 / 20.0;
  for (int i = 0; i < 6; ++i) EXPECT_LT(r.summary.max_error[i], bound) << "axis " << i;
  // The error really is nonzero: the mismatch is felt (guards against a plant that ignores
  // the scale).
  EXPECT_GT(r.summary.max_error[kZ], 1e-4);
  EXPECT_LE(r.summary.peak_leg_force, 5000.0);
  EXPECT_LE(r.summary.max_abs_sliding.maxCoeff(), 0.05);
}

INSTANTIATE_TEST_SUITE_P(MassAndInertia, RobustnessTest, ::testing::Values(1.5, 0.5));

// Chattering: sign switching makes the leg forces vary far more than the boundary layer.
TEST(ClosedLoopTest, SignSwitchingChattersMoreThanSaturation) {
  const ScenarioResult sat = RunPaper(1.5, 1.5, SwitchingFunction::kSaturation);
  const ScenarioResult sign = RunPaper(1.5, 1.5, SwitchingFunction::kSign);
  ASSERT_TRUE(sat.ok && sign.ok);
  EXPECT_GT(sign.summary.force_total_variation, 10.0 * sat.summary.force_total_variation);
}

TEST(ClosedLoopTest, SamplesMatchSummary) {
  StewartConfig c = DefaultConfig();
  c.duration = 6.0;
  std::int64_t n = 0;
  double max_ex = 0.0;
  const ScenarioResult r = RunScenario(MakeScenarioConfig(c), [&](const SimSample& s) {
    ++n;
    if (s.t >= 5.0) max_ex = std::max(max_ex, std::abs(s.control.error[kX]));
    EXPECT_TRUE(s.applied_forces.allFinite());
  });
  EXPECT_EQ(n, r.summary.steps);
  EXPECT_EQ(max_ex, r.summary.max_error[kX]);
}

}  // namespace
}  // namespace stewart
