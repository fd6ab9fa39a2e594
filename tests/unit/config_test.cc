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

TEST(ConfigTest, ServiceSections) {
  const StewartConfig c = ParseConfig(R"(
[service]
loop = "lockstep"
domain = 12
platform_id = 3
[modes]
start_engaged = true
park_pose = [0, 0, 0.45, 0, 0, 0]
[cueing]
source = "demand"
max_velocity = 0.3
[recorder]
path = "x.mcap"
)",
                                      "s.toml");
  EXPECT_EQ(c.service.loop, LoopMode::kLockstep);
  EXPECT_EQ(c.service.domain, 12u);
  EXPECT_EQ(c.service.platform_id, 3u);
  EXPECT_TRUE(c.modes.start_engaged);
  EXPECT_EQ(c.modes.park_pose[kZ], 0.45);
  EXPECT_EQ(c.cueing.source, CueSource::kDemand);
  EXPECT_EQ(c.cueing.max_velocity, Vector6d::Constant(0.3));
  EXPECT_EQ(c.recorder.path, "x.mcap");
  EXPECT_NE(c.text.find("lockstep"), std::string::npos);
  EXPECT_EQ(ErrorOf("[service]\nloop = \"fast\"\n"),
            "test.toml:2: service.loop: \"fast\" is not one of \"realtime\", \"lockstep\"");
  EXPECT_EQ(ErrorOf("[service]\ndomain = 300\n"),
            "test.toml:2: service.domain: value 300 is outside [0, 230]");
  EXPECT_EQ(ErrorOf("[modes]\nstart_engaged = 1\n"),
            "test.toml:2: modes.start_engaged: expected true or false");
  EXPECT_NE(
      ErrorOf("[modes]\npark_pose = [0, 0, 2.0, 0, 0, 0]\n").find("park_pose must lie inside"),
      std::string::npos);
  EXPECT_NE(ErrorOf("[service]\ncommand_deadline = 0.0005\n").find("must be in [plant.dt"),
            std::string::npos);
  // What the hardware cannot do (the safety issue): integers that are not, forces beyond the
  // actuators' rating, a command deadline that lets the platform run open loop.
  EXPECT_EQ(ErrorOf("[service]\nplatform_id = 0.7\n"),
            "test.toml:2: service.platform_id: expected an integer");
  EXPECT_EQ(ErrorOf("[service]\nrealtime_priority = 20.5\n"),
            "test.toml:2: service.realtime_priority: expected an integer");
  EXPECT_EQ(ErrorOf("[service]\nwait_for_readers = -1\n"),
            "test.toml:2: service.wait_for_readers: value -1 is outside [0, 100]");
  EXPECT_EQ(ErrorOf("[service]\nengage_answers = 0\n"),
            "test.toml:2: service.engage_answers: value 0 is outside [1, 10000]");
  // Hot standby: a count, an integer strength, a lease the standby can take over within.
  EXPECT_EQ(ErrorOf("[service]\nstandby_controllers = 4\n"),
            "test.toml:2: service.standby_controllers: value 4 is outside [0, 3]");
  EXPECT_EQ(ErrorOf("[controller]\nownership_strength = 1.5\n"),
            "test.toml:2: controller.ownership_strength: expected an integer");
  EXPECT_NE(ErrorOf("[service]\nstandby_controllers = 1\ncommand_deadline = 0.01\n")
                .find("liveliness_lease = 0.01 s must be at least two periods"),
            std::string::npos);
  EXPECT_EQ(ErrorOf("[service]\ncommand_deadline = 0.01\n").size(), 0u);  // no standby: no lease
  EXPECT_NE(ErrorOf("[service]\nstandby_controllers = 2\n[controller]\nownership_strength = 1\n")
                .find("ownership_strength must be at least service.standby_controllers"),
            std::string::npos);
  EXPECT_EQ(ErrorOf("[service]\nstandby_controllers = 2\n[controller]\nliveliness_lease = 0.005\n"
                    "ownership_strength = 7\n")
                .size(),
            0u);
  EXPECT_EQ(ErrorOf("[service]\ncommand_deadline = 10\n"),
            "test.toml:2: service.command_deadline: value 10 is outside (0, 0.1]");
  EXPECT_EQ(ErrorOf("\n[limits]\nleg_force = 1e7\n"),
            "test.toml:3: limits.leg_force: value 1e+07 N is above actuator.rated_force = 5000 N");
  EXPECT_EQ(ErrorOf("[actuator]\nrated_force = 8000\n[limits]\nleg_force = 7000\n").size(), 0u);
  EXPECT_EQ(ErrorOf("[actuator]\nrated_force = 4000\n"),
            "test.toml:2: actuator.rated_force: value 4000 N is below limits.leg_force = 5000 N");
  EXPECT_NE(ErrorOf("[service]\nspin_margin = 0.001\n").find("shorter than one period"),
            std::string::npos);
  EXPECT_EQ(ErrorOf("[service]\nspin_margin = -0.1\n"),
            "test.toml:2: service.spin_margin: value -0.1 is outside [0, 0.01]");
  EXPECT_EQ(ErrorOf("[service]\n\ntelemetry_interval = 0\n"),
            "test.toml:3: service.telemetry_interval: value 0 is outside (0, 1]");
  EXPECT_EQ(ErrorOf("[service]\ntelemetry_interval = nan\n"),
            "test.toml:2: service.telemetry_interval: value nan is outside (0, 1]");
  // The shipped config parses and has every section.
  const StewartConfig paper =
      LoadConfigFile(std::string(STEWART_SOURCE_DIR) + "/deploy/config/paper.toml");
  EXPECT_EQ(paper.modes.park_pose, c.geometry.neutral_pose - 0.15 * Vector6d::Unit(kZ));
}

TEST(ConfigTest, SecuritySection) {
  const StewartConfig c = ParseConfig(
      "[security]\nenabled = true\ndir = \"/etc/stewart/pki\"\nidentity = \"host-3\"\n", "t");
  EXPECT_TRUE(c.security.enabled);
  EXPECT_EQ(c.security.dir, "/etc/stewart/pki");
  EXPECT_EQ(c.security.identity, "host-3");
  EXPECT_FALSE(DefaultConfig().security.enabled);
  EXPECT_EQ(ErrorOf("[security]\nenabled = true\n"),
            "test.toml:2: security.enabled: security on needs dir (the site PKI directory)");
  EXPECT_EQ(ErrorOf("[security]\nenabled = \"yes\"\n"),
            "test.toml:2: security.enabled: expected true or false");
  EXPECT_NE(ErrorOf("[security]\ndir = \"/p\"\nidentity = \"../plant-0\"\n")
                .find("test.toml:3: security.identity:"),
            std::string::npos);
  EXPECT_EQ(ErrorOf("[security]\nidentiy = \"x\"\n"), "test.toml:2: security.identiy: unknown key");
  EXPECT_TRUE(IsIdentityName("controller-0-standby-1"));
  EXPECT_FALSE(IsIdentityName(""));
  EXPECT_FALSE(IsIdentityName("a/b"));
  EXPECT_FALSE(IsIdentityName(std::string(65, 'a')));
}

// Must show: [plant] backend and [drives] (docs/drives.md) are read with their ranges, and
// bad values name file:line and the key.
TEST(ConfigTest, DrivesSection) {
  const StewartConfig d = ParseConfig("", "d.toml");
  EXPECT_EQ(d.plant_backend, PlantBackend::kSim);
  EXPECT_EQ(d.drives.address, "127.0.0.1:7710");
  EXPECT_EQ(d.drives.watchdog_timeout, 0.005);
  const StewartConfig c = ParseConfig(R"(
[plant]
backend = "udp"
[drives]
address = "10.77.0.9:9000"
bridge_address = "10.77.0.2:0"
watchdog_timeout = 0.004
feedback_timeout = 0.03
reset_timeout = 0.5
force_bandwidth = 50
brake_deceleration = 3
encoder_resolution = 1e-6
continuous_force = 3000
thermal_time_constant = 10
)",
                                      "d.toml");
  EXPECT_EQ(c.plant_backend, PlantBackend::kUdp);
  EXPECT_EQ(c.drives.address, "10.77.0.9:9000");
  EXPECT_EQ(c.drives.bridge_address, "10.77.0.2:0");
  EXPECT_EQ(c.drives.watchdog_timeout, 0.004);
  EXPECT_EQ(c.drives.feedback_timeout, 0.03);
  EXPECT_EQ(c.drives.reset_timeout, 0.5);
  EXPECT_EQ(c.drives.force_bandwidth, 50.0);
  EXPECT_EQ(c.drives.brake_deceleration, 3.0);
  EXPECT_EQ(c.drives.encoder_resolution, 1e-6);
  EXPECT_EQ(c.drives.continuous_force, 3000.0);
  EXPECT_EQ(c.drives.thermal_time_constant, 10.0);
  EXPECT_EQ(MakeSupervisorParams(c).drive_reset_ticks, 500);
  // Real drives hold their force through a stall of the plant: none is excused.
  EXPECT_EQ(MakeSupervisorParams(c).own_stall_threshold, 0.0);
  EXPECT_EQ(ErrorOf("[plant]\nbackend = \"can\"\n"),
            "test.toml:2: plant.backend: \"can\" is not one of \"sim\", \"udp\"");
  EXPECT_EQ(ErrorOf("[drives]\naddress = \"localhost:1\"\n"),
            "test.toml:2: drives.address: expected IPv4-ADDRESS:PORT, e.g. \"127.0.0.1:7710\"");
  EXPECT_EQ(ErrorOf("[drives]\naddress = \"1.2.3.4:65536\"\n").substr(0, 27),
            "test.toml:2: drives.address");
  EXPECT_EQ(ErrorOf("[drives]\nwatchdog_timeout = 0.0005\n"),
            "test.toml:2: drives.watchdog_timeout: must be at least one period (dt)");
  EXPECT_EQ(ErrorOf("[drives]\nbrake_deceleration = 0\n").substr(0, 38),
            "test.toml:2: drives.brake_deceleration");
  EXPECT_EQ(ErrorOf("[drives]\nfeedback_timeout = nan\n").substr(0, 36),
            "test.toml:2: drives.feedback_timeout");
  EXPECT_EQ(ErrorOf("[drives]\nport = 1\n"), "test.toml:2: drives.port: unknown key");
  EXPECT_TRUE(IsHostPort("127.0.0.1:0"));
  EXPECT_FALSE(IsHostPort("127.0.0.1:"));
  EXPECT_FALSE(IsHostPort(":80"));
  EXPECT_FALSE(IsHostPort("127.0.0.1:80x"));
  EXPECT_FALSE(IsHostPort("::1:80"));
}

// Must show: the true plant's effects ([plant] friction_*, payload_*, actuator, delay and
// encoder keys) are off by default, parse with their ranges into StewartConfig and
// ScenarioConfig, and a bad value names file:line and the key.
TEST(ConfigTest, ControlLawKeys) {
  EXPECT_EQ(ParseConfig("", "d.toml").gains.law, ControlLaw::kPaper);
  const StewartConfig c = ParseConfig(R"(
[controller]
law = "integral"
integral_rate = 40
integral_limit = [0.01, 0.01, 0.02, 0.001, 0.001, 0.001]
twisting_k1 = 5
twisting_k2 = 15
twisting_w_limit = 30
adaptive_rate = 100
adaptive_decay = 2
adaptive_k_max = 20
kp = 900
kd = 60
)",
                                      "c.toml");
  EXPECT_EQ(c.gains.law, ControlLaw::kIntegral);
  EXPECT_EQ(c.gains.integral_rate, Vector6d::Constant(40.0));
  EXPECT_EQ(c.gains.integral_limit[2], 0.02);
  EXPECT_EQ(c.gains.twisting_k1, Vector6d::Constant(5.0));
  EXPECT_EQ(c.gains.twisting_k2, Vector6d::Constant(15.0));
  EXPECT_EQ(c.gains.twisting_w_limit, Vector6d::Constant(30.0));
  EXPECT_EQ(c.gains.adaptive_rate, Vector6d::Constant(100.0));
  EXPECT_EQ(c.gains.adaptive_decay, Vector6d::Constant(2.0));
  EXPECT_EQ(c.gains.adaptive_k_max, Vector6d::Constant(20.0));
  EXPECT_EQ(c.gains.kp, Vector6d::Constant(900.0));
  EXPECT_EQ(c.gains.kd, Vector6d::Constant(60.0));
  // The controller and the plant's local law get the same selection.
  EXPECT_EQ(MakeScenarioConfig(c).controller.gains.law, ControlLaw::kIntegral);
  EXPECT_EQ(MakeSupervisorParams(c).local_law.gains.law, ControlLaw::kIntegral);
  EXPECT_EQ(ErrorOf("[controller]\nlaw = \"pid\"\n"),
            "test.toml:2: controller.law: \"pid\" is not one of \"paper\", \"integral\", "
            "\"super_twisting\", \"adaptive\", \"computed_torque\"");
  EXPECT_EQ(ErrorOf("\n[controller]\nkd = 0\n"),
            "test.toml:3: controller.kd: value 0 is outside (0, 10000]");
  EXPECT_NE(ErrorOf("[controller]\nadaptive_k_max = 5\n").find("adaptive_k_max"),
            std::string::npos);
  // Friction stiff enough to make the plant's RK4 step unstable is refused, named.
  EXPECT_NE(ErrorOf("[plant]\nfriction_viscous = 500000\n").find("RK4 step unstable"),
            std::string::npos);
  EXPECT_EQ(ErrorOf("[plant]\nfriction_coulomb = 50\nfriction_viscous = 200\n"), "");
}

TEST(ConfigTest, PlantEffectsKeys) {
  const StewartConfig d = ParseConfig("", "d.toml");
  EXPECT_FALSE(AnyEffect(d.effects));
  EXPECT_EQ(d.friction.coulomb, 0.0);
  EXPECT_EQ(d.friction.viscous, 0.0);
  EXPECT_EQ(d.payload.mass, 0.0);
  const ScenarioConfig ds = MakeScenarioConfig(d);
  EXPECT_FALSE(AnyEffect(ds.effects));
  EXPECT_EQ(ds.plant.friction.coulomb, 0.0);
  EXPECT_EQ(ds.plant.payload.mass, 0.0);
  const StewartConfig c = ParseConfig(R"(
[plant]
mass_scale = 2.0
friction_coulomb = 120
friction_viscous = 300.5
friction_velocity = 0.002
payload_mass = 90
payload_com = [0.1, -0.05, 0.4]
payload_inertia = [12, 10, 6]
actuator_bandwidth = 25
delay_periods = 3
encoder_resolution = 1e-6
encoder_noise = 2e-6
encoder_rate_noise = 1e-4
noise_seed = 12345678901
)",
                                      "e.toml");
  EXPECT_EQ(c.friction.coulomb, 120.0);
  EXPECT_EQ(c.friction.viscous, 300.5);
  EXPECT_EQ(c.friction.velocity_scale, 0.002);
  EXPECT_EQ(c.payload.mass, 90.0);
  EXPECT_EQ(c.payload.p_PoPc_P, Eigen::Vector3d(0.1, -0.05, 0.4));
  EXPECT_EQ(c.payload.inertia_Pc, Eigen::Vector3d(12, 10, 6));
  EXPECT_EQ(c.effects.actuator_bandwidth, 25.0);
  EXPECT_EQ(c.effects.delay_periods, 3);
  EXPECT_EQ(c.effects.encoder_resolution, 1e-6);
  EXPECT_EQ(c.effects.encoder_noise, 2e-6);
  EXPECT_EQ(c.effects.encoder_rate_noise, 1e-4);
  EXPECT_EQ(c.effects.noise_seed, 12345678901u);
  const ScenarioConfig s = MakeScenarioConfig(c);
  EXPECT_EQ(s.plant.friction.coulomb, 120.0);
  EXPECT_EQ(s.plant.friction.velocity_scale, 0.002);
  EXPECT_EQ(s.plant.payload.mass, 90.0);  // not scaled by mass_scale
  EXPECT_EQ(s.plant.inertia.mass, 400.0);
  EXPECT_EQ(s.plant.payload.p_PoPc_P.z(), 0.4);
  EXPECT_EQ(s.effects.delay_periods, 3);
  EXPECT_EQ(s.effects.noise_seed, 12345678901u);
  EXPECT_NO_THROW(ValidatePlantModel(s.plant));
  EXPECT_TRUE(AnyEffect(s.effects));

  EXPECT_EQ(ErrorOf("[plant]\nfriction_coulomb = -1\n"),
            "test.toml:2: plant.friction_coulomb: value -1 is outside [0, 100000]");
  EXPECT_EQ(ErrorOf("[plant]\n\nfriction_viscous = 2e6\n"),
            "test.toml:3: plant.friction_viscous: value 2e+06 is outside [0, 1e+06]");
  EXPECT_EQ(ErrorOf("[plant]\nfriction_velocity = 0\n"),
            "test.toml:2: plant.friction_velocity: value 0 is outside (0, 1]");
  EXPECT_EQ(ErrorOf("[plant]\npayload_mass = nan\n"),
            "test.toml:2: plant.payload_mass: value nan is outside [0, 10000]");
  EXPECT_EQ(ErrorOf("[plant]\npayload_com = [0, 0]\n"),
            "test.toml:2: plant.payload_com: expected [x, y, z]");
  EXPECT_EQ(ErrorOf("[plant]\npayload_inertia = [1, -1, 1]\n"),
            "test.toml:2: plant.payload_inertia: value -1 is outside [0, 100000]");
  EXPECT_EQ(ErrorOf("[plant]\nactuator_bandwidth = 2e4\n"),
            "test.toml:2: plant.actuator_bandwidth: value 20000 is outside [0, 10000]");
  EXPECT_EQ(ErrorOf("[plant]\ndelay_periods = 1001\n"),
            "test.toml:2: plant.delay_periods: value 1001 is outside [0, 1000]");
  EXPECT_EQ(ErrorOf("[plant]\ndelay_periods = 2.0\n"),
            "test.toml:2: plant.delay_periods: expected an integer");
  EXPECT_EQ(ErrorOf("[plant]\nencoder_resolution = 0.02\n"),
            "test.toml:2: plant.encoder_resolution: value 0.02 is outside [0, 0.01]");
  EXPECT_EQ(ErrorOf("[plant]\nencoder_noise = -1e-6\n"),
            "test.toml:2: plant.encoder_noise: value -1e-06 is outside [0, 0.01]");
  EXPECT_EQ(ErrorOf("[plant]\nencoder_rate_noise = 2\n"),
            "test.toml:2: plant.encoder_rate_noise: value 2 is outside [0, 1]");
  EXPECT_EQ(ErrorOf("[plant]\nnoise_seed = -1\n"),
            "test.toml:2: plant.noise_seed: value -1 is outside [0, 9223372036854775807]");
  EXPECT_EQ(ErrorOf("[plant]\nnoise_seed = \"x\"\n"),
            "test.toml:2: plant.noise_seed: expected an integer");
  // The shipped paper config lists them all, off.
  const StewartConfig paper =
      LoadConfigFile(std::string(STEWART_SOURCE_DIR) + "/deploy/config/paper.toml");
  EXPECT_FALSE(AnyEffect(paper.effects));
  EXPECT_EQ(paper.friction.coulomb, 0.0);
  EXPECT_EQ(paper.friction.viscous, 0.0);
  EXPECT_EQ(paper.payload.mass, 0.0);
  // Overrides after parsing are validated too.
  StewartConfig bad = d;
  bad.effects.delay_periods = -2;
  EXPECT_THROW(ValidateConfig(bad, "override"), ConfigError);
  bad = d;
  bad.payload.mass = -1.0;
  EXPECT_THROW(ValidateConfig(bad, "override"), ConfigError);
}

// The plant's own stalls are excused (own_stall_threshold) only for the simulated platform in
// real time: min(command_deadline / 2, 10 periods).
TEST(ConfigTest, OwnStallThresholdOnlyForTheSimulatedPlatformInRealTime) {
  EXPECT_EQ(MakeSupervisorParams(ParseConfig("[service]\nloop = \"realtime\"\n", "t"))
                .own_stall_threshold,
            0.01);
  EXPECT_EQ(MakeSupervisorParams(
                ParseConfig("[service]\nloop = \"realtime\"\ncommand_deadline = 0.012\n", "t"))
                .own_stall_threshold,
            0.006);
  EXPECT_EQ(MakeSupervisorParams(ParseConfig("[service]\nloop = \"lockstep\"\n", "t"))
                .own_stall_threshold,
            0.0);
}

// Issue 17: rotation limits and the catch-up history of the telemetry writers.
TEST(ConfigTest, RecorderSection) {
  const StewartConfig d = ParseConfig("", "test.toml");
  EXPECT_EQ(d.recorder.max_file_bytes, 0);
  EXPECT_EQ(d.recorder.max_file_seconds, 0.0);
  EXPECT_EQ(d.recorder.catch_up, 10.0);
  // 10 s of batches every 2 ms, each of two 1 ms periods (one batch per interval).
  EXPECT_EQ(TelemetryHistoryDepth(d), 5000);
  const StewartConfig c = ParseConfig(
      "[recorder]\nmax_file_bytes = 1000000\nmax_file_seconds = 5.0\ncatch_up = 0.5\n"
      "[service]\ntelemetry_interval = 0.1\n",
      "test.toml");
  EXPECT_EQ(c.recorder.max_file_bytes, 1000000);
  EXPECT_EQ(c.recorder.max_file_seconds, 5.0);
  // 0.5 s of batches every 100 ms, each interval 100 periods: four batches of at most 32.
  EXPECT_EQ(TelemetryHistoryDepth(c), 5 * 4);
  EXPECT_EQ(TelemetryHistoryDepth(ParseConfig("[recorder]\ncatch_up = 0\n", "t")), 1);
  // A host's history: catch_up seconds at its rate, at least one sample.
  EXPECT_EQ(HostHistoryDepth(d, 100.0), 1000);
  EXPECT_EQ(HostHistoryDepth(c, 50.0), 25);
  EXPECT_EQ(HostHistoryDepth(ParseConfig("[recorder]\ncatch_up = 0\n", "t"), 1000.0), 1);
  EXPECT_EQ(ErrorOf("[recorder]\nmax_file_bytes = 4096\n"),
            "test.toml:2: recorder.max_file_bytes: value 4096 is below 65536 (0: no rotation)");
  EXPECT_EQ(ErrorOf("[recorder]\nmax_file_bytes = 1.5e9\n"),
            "test.toml:2: recorder.max_file_bytes: expected an integer");
  EXPECT_EQ(ErrorOf("[recorder]\ncatch_up = -1\n"),
            "test.toml:2: recorder.catch_up: value -1 is outside [0, 600]");
}

TEST(ConfigTest, MissingFileIsAnError) {
  EXPECT_THROW(LoadConfigFile("/nonexistent/stewart.toml"), ConfigError);
}

}  // namespace
}  // namespace stewart
