// stewart-sim sweep's pure part (common/sim/sweep.h): parsing the axes, the cases in order and
// reproducible from their seed, their values applied and validated, and the rows the same
// whatever the number of threads.

#include "common/sim/sweep.h"

#include <gtest/gtest.h>

namespace stewart {
namespace {

TEST(SweepTest, ParsesListsRangesAndDraws) {
  const SweepGridAxis list = ParseSweepGridAxis("mass_scale=0.5,1,1.5");
  EXPECT_EQ(list.name, "mass_scale");
  EXPECT_EQ(list.values, (std::vector<double>{0.5, 1.0, 1.5}));
  const SweepGridAxis range = ParseSweepGridAxis("phi=0.01:0.05:5");
  ASSERT_EQ(range.values.size(), 5u);
  EXPECT_DOUBLE_EQ(range.values.front(), 0.01);
  EXPECT_DOUBLE_EQ(range.values.back(), 0.05);
  EXPECT_DOUBLE_EQ(range.values[2], 0.03);
  const SweepRandomAxis r = ParseSweepRandomAxis("payload_mass=0:150");
  EXPECT_EQ(r.name, "payload_mass");
  EXPECT_EQ(r.lo, 0.0);
  EXPECT_EQ(r.hi, 150.0);
}

TEST(SweepTest, RejectsBadAxesNamingTheText) {
  for (const char* bad : {"mass_scale", "=1,2", "nonsense=1", "mass_scale=", "mass_scale=1,x",
                          "mass_scale=1:2:1", "mass_scale=2:1:3", "mass_scale=1:2:2.5",
                          "mass_scale=nan", "mass_scale=inf,1", "mass_scale=1:2:3:4"}) {
    try {
      ParseSweepGridAxis(bad);
      ADD_FAILURE() << bad << " was accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(bad), std::string::npos) << e.what();
    }
  }
  for (const char* bad : {"mass_scale=1", "mass_scale=2:1", "delay_periods=0:3", "k=a:b"}) {
    EXPECT_THROW(ParseSweepRandomAxis(bad), std::invalid_argument) << bad;
  }
}

TEST(SweepTest, CasesComeLawFirstThenGridThenSamples) {
  SweepSpec spec;
  spec.laws = {ControlLaw::kPaper, ControlLaw::kIntegral};
  spec.grid = {ParseSweepGridAxis("mass_scale=0.5,1.5"), ParseSweepGridAxis("delay_periods=0,1,2")};
  spec.random = {ParseSweepRandomAxis("payload_mass=0:100")};
  spec.samples = 4;
  spec.seed = 7;
  const std::vector<SweepCase> cases = MakeSweepCases(spec, ControlLaw::kPaper);
  ASSERT_EQ(cases.size(), 2u * 2u * 3u * 4u);
  for (std::size_t i = 0; i < cases.size(); ++i) EXPECT_EQ(cases[i].index, static_cast<int>(i));
  EXPECT_EQ(cases[0].law, ControlLaw::kPaper);
  EXPECT_EQ(cases[24].law, ControlLaw::kIntegral);
  // First axis slowest: cases 0-11 have mass_scale 0.5; delay steps every 4 samples.
  EXPECT_EQ(cases[11].values[0].second, 0.5);
  EXPECT_EQ(cases[12].values[0].second, 1.5);
  EXPECT_EQ(cases[3].values[1].second, 0.0);
  EXPECT_EQ(cases[4].values[1].second, 1.0);
  for (const SweepCase& c : cases) {
    ASSERT_EQ(c.values.size(), 3u);
    EXPECT_EQ(c.values[2].first, "payload_mass");
    EXPECT_GE(c.values[2].second, 0.0);
    EXPECT_LE(c.values[2].second, 100.0);
  }
  // Seeded: the same draws again, other draws with another seed.
  EXPECT_EQ(MakeSweepCases(spec, ControlLaw::kPaper)[5].values[2], cases[5].values[2]);
  spec.seed = 8;
  EXPECT_NE(MakeSweepCases(spec, ControlLaw::kPaper)[5].values[2].second,
            cases[5].values[2].second);
}

TEST(SweepTest, RejectsBadSpecs) {
  SweepSpec spec;
  spec.grid = {ParseSweepGridAxis("k=1,2"), ParseSweepGridAxis("k=3")};
  EXPECT_THROW(MakeSweepCases(spec, ControlLaw::kPaper), std::invalid_argument);  // twice
  spec.grid = {ParseSweepGridAxis("delay_periods=0,1.5")};
  EXPECT_THROW(MakeSweepCases(spec, ControlLaw::kPaper), std::invalid_argument);  // integer
  for (const char* out_of_range :
       {"delay_periods=1e10", "delay_periods=-1", "noise_seed=-1", "noise_seed=1e300"}) {
    spec.grid = {ParseSweepGridAxis(out_of_range)};
    EXPECT_THROW(MakeSweepCases(spec, ControlLaw::kPaper), std::invalid_argument) << out_of_range;
  }
  spec.grid = {ParseSweepGridAxis("k=1,2")};
  spec.samples = 3;  // samples without random axes
  EXPECT_THROW(MakeSweepCases(spec, ControlLaw::kPaper), std::invalid_argument);
  spec.samples = 1;
  spec.grid = {};
  spec.random = {ParseSweepRandomAxis("k=1:2")};
  spec.samples = 0;
  EXPECT_THROW(MakeSweepCases(spec, ControlLaw::kPaper), std::invalid_argument);
  spec.samples = 1;
  spec.random = {};
  for (int i = 0; i < 8; ++i)
    spec.grid.push_back(ParseSweepGridAxis(std::string(SweepParameters()[i].name) + "=1:2:10"));
  EXPECT_THROW(MakeSweepCases(spec, ControlLaw::kPaper), std::invalid_argument);  // 10^8
}

TEST(SweepTest, AppliesEveryParameterAndValidatesTheCase) {
  const StewartConfig base = DefaultConfig();
  for (const SweepParameter& p : SweepParameters()) {
    StewartConfig c = base;
    p.apply(&c, 3.0);
    // Each parameter changes something of the config (the scenario it makes differs).
    const ScenarioConfig a = MakeScenarioConfig(base), b = MakeScenarioConfig(c);
    const bool changed = a.plant.inertia.mass != b.plant.inertia.mass ||
                         a.plant.inertia.inertia_P != b.plant.inertia.inertia_P ||
                         a.plant.payload.mass != b.plant.payload.mass ||
                         a.plant.payload.p_PoPc_P != b.plant.payload.p_PoPc_P ||
                         a.plant.friction.coulomb != b.plant.friction.coulomb ||
                         a.plant.friction.viscous != b.plant.friction.viscous ||
                         a.effects.actuator_bandwidth != b.effects.actuator_bandwidth ||
                         a.effects.delay_periods != b.effects.delay_periods ||
                         a.effects.encoder_resolution != b.effects.encoder_resolution ||
                         a.effects.encoder_noise != b.effects.encoder_noise ||
                         a.effects.encoder_rate_noise != b.effects.encoder_rate_noise ||
                         a.effects.noise_seed != b.effects.noise_seed ||
                         a.disturbance.force_B != b.disturbance.force_B ||
                         a.trajectory.omega != b.trajectory.omega ||
                         a.controller.gains.lambda != b.controller.gains.lambda ||
                         a.controller.gains.k != b.controller.gains.k ||
                         a.controller.gains.phi != b.controller.gains.phi ||
                         a.controller.gains.integral_rate != b.controller.gains.integral_rate ||
                         a.controller.gains.twisting_k1 != b.controller.gains.twisting_k1 ||
                         a.controller.gains.twisting_k2 != b.controller.gains.twisting_k2 ||
                         a.controller.gains.adaptive_rate != b.controller.gains.adaptive_rate ||
                         a.controller.gains.adaptive_k_max != b.controller.gains.adaptive_k_max ||
                         a.controller.gains.kp != b.controller.gains.kp ||
                         a.controller.gains.kd != b.controller.gains.kd;
    EXPECT_TRUE(changed) << p.name;
  }
  SweepCase bad;
  bad.index = 3;
  bad.values = {{"mass_scale", -1.0}};
  try {
    ApplySweepCase(base, bad);
    ADD_FAILURE() << "a negative mass scale was accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("sweep case 3"), std::string::npos) << e.what();
  }
}

// One case per thread, no shared state: one thread or three give the same rows, in order.
TEST(SweepTest, RowsDoNotDependOnTheThreadCount) {
  StewartConfig base = DefaultConfig();
  base.duration = 0.5;
  base.metrics_start = 0.1;
  SweepSpec spec;
  spec.laws = {ControlLaw::kPaper, ControlLaw::kIntegral, ControlLaw::kSuperTwisting};
  spec.grid = {ParseSweepGridAxis("mass_inertia_scale=0.5,1.5")};
  spec.random = {ParseSweepRandomAxis("encoder_noise=0:1e-6")};
  spec.samples = 2;
  const std::vector<SweepCase> cases = MakeSweepCases(spec, base.gains.law);
  ValidateSweepCases(base, cases);
  auto run = [&](int threads) {
    std::vector<std::string> rows;
    RunSweep(base, cases, threads, [&](const SweepRow& row) {
      EXPECT_EQ(row.sweep_case.index, static_cast<std::int64_t>(rows.size()));
      rows.push_back(FormatSweepRowJson(row));
    });
    return rows;
  };
  const std::vector<std::string> one = run(1);
  ASSERT_EQ(one.size(), cases.size());
  EXPECT_EQ(run(3), one);
  EXPECT_NE(one[0], one[1]);  // the noise draw differs between samples
}

// A failing output stops the sweep cleanly (workers joined, the exception out); a case whose
// config cannot be built becomes a failed row, not a crash.
TEST(SweepTest, AThrowingOutputStopsTheWorkersAndAFailingCaseIsARow) {
  StewartConfig base = DefaultConfig();
  base.duration = 0.2;
  base.metrics_start = 0.0;
  SweepSpec spec;
  spec.grid = {ParseSweepGridAxis("k=1:20:40")};
  const std::vector<SweepCase> cases = MakeSweepCases(spec, base.gains.law);
  int seen = 0;
  EXPECT_THROW(RunSweep(base, cases, 2,
                        [&](const SweepRow&) {
                          if (++seen == 3) throw std::runtime_error("disk full");
                        }),
               std::runtime_error);
  EXPECT_EQ(seen, 3);
  std::vector<SweepCase> bad = {cases[0]};
  bad[0].values = {{"mass_scale", -1.0}};
  std::vector<SweepRow> rows;
  RunSweep(base, bad, 1, [&](const SweepRow& row) { rows.push_back(row); });
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_FALSE(rows[0].result.ok);
  EXPECT_NE(rows[0].result.failure.find("mass_scale"), std::string::npos);
}

}  // namespace
}  // namespace stewart
