#include "common/config/stewart_config.h"

#include <gtest/gtest.h>

namespace stewart {
namespace {

std::string ErrorOf(std::string_view text) {
  try {
    ParseConfig(text, "test.toml");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(ConfigTest, EmptyFileGivesPaperDefaults) {
  const StewartConfig c = ParseConfig("", "empty.toml");
  EXPECT_EQ(c.nominal_inertia.mass, 200.0);
  EXPECT_EQ(c.nominal_inertia.inertia_P, Eigen::Vector3d(30, 30, 60));
  EXPECT_EQ(c.gains.lambda, Vector6d::Constant(20.0));
  EXPECT_EQ(c.gains.switching, SwitchingFunction::kSaturation);
  EXPECT_EQ(c.geometry.neutral_pose[kZ], 0.55);
  EXPECT_EQ(c.duration, 20.0);
}

TEST(ConfigTest, ReadsScalarsVectorsAndStrings) {
  const StewartConfig c = ParseConfig(R"(
[controller]
lambda = [10, 11, 12, 13, 14, 15]
k = 8
switching = "smooth"
[limits]
leg_force = 4000
[plant]
mass_scale = 1.5
disturbance_force = [0.0, 0.0, -100.0]
[scenario]
omega = 2.0
)",
                                      "t.toml");
  EXPECT_EQ(c.gains.lambda[5], 15.0);
  EXPECT_EQ(c.gains.k, Vector6d::Constant(8.0));
  EXPECT_EQ(c.gains.switching, SwitchingFunction::kSmooth);
  EXPECT_EQ(c.gains.leg_force_limit, 4000.0);
  EXPECT_EQ(c.scaling.mass_scale, 1.5);
  EXPECT_EQ(c.disturbance.force_B.z(), -100.0);
  EXPECT_EQ(c.trajectory.omega, 2.0);
  const ScenarioConfig s = MakeScenarioConfig(c);
  EXPECT_EQ(s.plant.inertia.mass, 300.0);
  EXPECT_EQ(s.controller.nominal.mass, 200.0);
  EXPECT_EQ(s.plant.leg_force_limit, 4000.0);
}

TEST(ConfigTest, ErrorsNameFileLineKeyAndRange) {
  EXPECT_EQ(ErrorOf("[controller]\nphi = -0.1\n"),
            "test.toml:2: controller.phi: value -0.1 is outside (0, 1000]");
  EXPECT_EQ(ErrorOf("\n[inertia]\nmass = \"heavy\"\n"),
            "test.toml:3: inertia.mass: expected a number");
  EXPECT_EQ(ErrorOf("[plant]\nmas_scale = 1.5\n"), "test.toml:2: plant.mas_scale: unknown key");
  EXPECT_EQ(ErrorOf("[plnt]\n"), "test.toml:1: plnt: unknown section");
  EXPECT_EQ(ErrorOf("[controller]\nswitching = \"bang\"\n"),
            "test.toml:2: controller.switching: \"bang\" is not one of \"sign\", \"sat\", "
            "\"smooth\"");
  EXPECT_EQ(ErrorOf("[controller]\nlambda = [1, 2, 3]\n"),
            "test.toml:2: controller.lambda: expected 6 values, got 3");
  EXPECT_NE(ErrorOf("[geometry\n").find("test.toml:1:"), std::string::npos);
  // Cross-field checks name the file.
  EXPECT_NE(ErrorOf("[geometry]\nleg_length_max = 0.6\n").find("test.toml: platform geometry"),
            std::string::npos);
  EXPECT_NE(ErrorOf("[inertia]\nixx = 100\n").find("triangle inequality"), std::string::npos);
  EXPECT_NE(ErrorOf("[scenario]\nmetrics_start = 30\n").find("metrics_start"), std::string::npos);
}

TEST(ConfigTest, MissingFileIsAnError) {
  EXPECT_THROW(LoadConfigFile("/nonexistent/stewart.toml"), ConfigError);
}

}  // namespace
}  // namespace stewart
