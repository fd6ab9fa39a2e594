// The demand follower before and after issue 10, in closed loop: a host publishes a 1 Hz,
// 0.05 m heave sine at `--host-rate` Hz with ±`--jitter` of its period; the follower (stepped
// at the control period) turns it into the reference; the sliding-mode controller tracks it on
// the simulated plant (RK4 dynamics, force limits, FK from the leg lengths). It runs once with
// the follower of git 8e9891f (rebuilt below, the algorithm the issue measured) and once with
// the jerk-limited follower of common/cueing, and writes
//   OUT/follower_<rate>hz.csv  t, z̈_d and the six leg forces of both runs, one row per step
// and prints, per run: max |z̈_d|, steps over the acceleration limit, max jerk, peak leg force
// and the largest one-step change of a leg force. deploy/follower-figure.sh plots the CSV.
//
// Not a test: a figure maker (docs/cueing.md).

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "common/config/stewart_config.h"
#include "common/cueing/cueing.h"
#include "common/sim/closed_loop.h"

namespace stewart {
namespace {

// The follower as of git 8e9891f: critically damped, acceleration clamped, then a braking-
// distance velocity clamp that re-derives the acceleration from the clamped velocity (and so
// can exceed the acceleration limit: the bug issue 10 reported). Kept only for this figure.
void StepFollowerBefore(const DemandFollowerParams& p, const Vector6d& target, double dt,
                        PoseReference* r) {
  for (int i = 0; i < 6; ++i) {
    const double vmax = p.max_velocity[i], amax = p.max_acceleration[i];
    const double delta = target[i] - r->pose[i];
    double a = std::clamp(p.bandwidth * p.bandwidth * delta - 2.0 * p.bandwidth * r->pose_dot[i],
                          -amax, amax);
    double v = r->pose_dot[i] + a * dt;
    const double v_stop = std::sqrt(2.0 * amax * std::abs(delta)) + amax * dt;
    v = std::clamp(v, -std::min(vmax, v_stop), std::min(vmax, v_stop));
    a = (v - r->pose_dot[i]) / dt;
    double x = r->pose[i] + 0.5 * (r->pose_dot[i] + v) * dt;
    const double lo = p.envelope.min[i] + p.envelope_margin;
    const double hi = p.envelope.max[i] - p.envelope_margin;
    if (x < lo || x > hi) {
      x = std::clamp(x, lo, hi);
      v = 0.0;
      a = 0.0;
    }
    r->pose[i] = x;
    r->pose_dot[i] = v;
    r->pose_ddot[i] = a;
  }
}

struct Row {
  double z_ddot = 0.0;
  Vector6d force = Vector6d::Zero();
};

struct RunFigures {
  double max_z_ddot = 0.0, max_jerk = 0.0, peak_force = 0.0, max_force_step = 0.0;
  long long over_limit = 0;
  bool ok = true;
  std::string failure;
};

// The closed loop of common/sim/closed_loop.cc with the reference from `reference(k)`.
template <typename ReferenceOf>
RunFigures RunLoop(const ScenarioConfig& sc, double max_acceleration, std::int64_t steps,
                   double figures_from, ReferenceOf reference, std::vector<Row>* rows) {
  RunFigures f;
  PlantState state;
  state.pose = sc.plant.geometry.neutral_pose;
  SensedState sensed;
  sensed.pose = state.pose;
  LegKinematics legs;
  PoseKinematics at_sensed;
  Vector6d pose_dot_before = Vector6d::Zero();
  double last_z_ddot = 0.0;
  Vector6d last_force = Vector6d::Zero();
  rows->assign(static_cast<size_t>(steps), Row{});
  for (std::int64_t k = 0; k < steps; ++k) {
    const double t = static_cast<double>(k) * sc.dt;
    CalcLegKinematics(sc.plant.geometry, state.pose, &legs);
    const Vector6d guess = PredictPose(sensed, pose_dot_before, sc.dt);
    pose_dot_before = sensed.pose_dot;
    sensed = SensePlatform(sc.plant.geometry, MeasureLegs(legs, state), guess, sc.fk, &at_sensed);
    if (!sensed.valid) {
      f.ok = false;
      f.failure = "forward kinematics failed at t = " + std::to_string(t);
      return f;
    }
    const PoseReference& ref = reference(k);
    const SmcInput input{sensed.pose, sensed.pose_dot, ref.pose, ref.pose_dot, ref.pose_ddot};
    const SmcOutput control = CalcSlidingModeControl(sc.controller, input);
    unsigned saturated = 0;
    const Vector6d applied = ApplyLegForceLimits(sc.plant, control.leg_forces, &saturated);
    Row& row = (*rows)[static_cast<size_t>(k)];
    row.z_ddot = ref.pose_ddot[2];
    row.force = applied;
    if (t >= figures_from) {
      f.max_z_ddot = std::max(f.max_z_ddot, std::abs(ref.pose_ddot[2]));
      f.max_jerk = std::max(f.max_jerk, std::abs(ref.pose_ddot[2] - last_z_ddot) / sc.dt);
      if (std::abs(ref.pose_ddot[2]) > max_acceleration * (1 + 1e-9)) ++f.over_limit;
      f.peak_force = std::max(f.peak_force, applied.cwiseAbs().maxCoeff());
      f.max_force_step = std::max(f.max_force_step, (applied - last_force).cwiseAbs().maxCoeff());
    }
    last_z_ddot = ref.pose_ddot[2];
    last_force = applied;
    state = StepPlantRk4(sc.plant, state, legs, applied, sc.disturbance, sc.dt);
  }
  return f;
}

void Print(const char* name, const RunFigures& f) {
  if (!f.ok) {
    std::printf("%-7s FAILED: %s\n", name, f.failure.c_str());
    return;
  }
  std::printf(
      "%-7s max|z_ddot| %7.2f m/s^2 (%lld steps over the limit), max jerk %9.1f m/s^3, "
      "peak leg force %7.1f N, largest one-step force change %7.1f N\n",
      name, f.max_z_ddot, f.over_limit, f.max_jerk, f.peak_force, f.max_force_step);
}

}  // namespace
}  // namespace stewart

int main(int argc, char** argv) {
  using namespace stewart;
  CLI::App app{"The demand follower before and after, in closed loop (docs/cueing.md)"};
  double host_rate = 60.0, jitter = 0.4, duration = 6.0, amplitude = 0.05, frequency = 1.0;
  unsigned seed = 1;
  std::string out = ".", config_path;
  app.add_option("--host-rate", host_rate, "host demand rate, Hz")->check(CLI::Range(1.0, 1e4));
  app.add_option("--jitter", jitter, "host timing jitter, fraction of its period")
      ->check(CLI::Range(0.0, 0.9));
  app.add_option("--duration", duration, "s")->check(CLI::Range(1.5, 600.0));
  app.add_option("--amplitude", amplitude, "heave amplitude, m")->check(CLI::Range(0.0, 0.2));
  app.add_option("--frequency", frequency, "heave frequency, Hz")->check(CLI::Range(0.01, 10.0));
  app.add_option("--seed", seed, "jitter seed");
  app.add_option("--out", out, "directory of the CSV");
  app.add_option("--config", config_path, "TOML config (default: the built-in defaults)");
  CLI11_PARSE(app, argc, argv);

  const StewartConfig config = config_path.empty() ? DefaultConfig() : LoadConfigFile(config_path);
  const ScenarioConfig sc = MakeScenarioConfig(config);
  const DemandFollowerParams fp = MakeDemandFollowerParams(config);
  ValidateDemandFollowerParams(fp);

  // The host's demand times (jittered) and values, shared by both runs.
  const std::int64_t steps = StepCount(duration, sc.dt);
  const Vector6d neutral = config.geometry.neutral_pose;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-jitter, jitter);
  std::vector<Vector6d> target_at(static_cast<size_t>(steps));
  double next = 0.0;
  Vector6d target = neutral;
  for (std::int64_t k = 0; k < steps; ++k) {
    const double t = static_cast<double>(k) * sc.dt;
    while (t >= next) {
      const double sent = next;
      target = neutral;
      target[2] += amplitude * std::sin(2.0 * M_PI * frequency * sent);
      next += (1.0 + u(rng)) / host_rate;
    }
    target_at[static_cast<size_t>(k)] = ClampDemand(fp, target, neutral);
  }
  auto at_rest = [&] {
    PoseReference r;
    r.pose = neutral;
    r.pose_dot.setZero();
    r.pose_ddot.setZero();
    return r;
  };
  const double figures_from = 1.0;
  const double amax = fp.max_acceleration[2];

  PoseReference before = at_rest();
  std::vector<Row> rows_before, rows_after;
  const RunFigures fb = RunLoop(
      sc, amax, steps, figures_from,
      [&](std::int64_t k) -> const PoseReference& {
        StepFollowerBefore(fp, target_at[static_cast<size_t>(k)], sc.dt, &before);
        return before;
      },
      &rows_before);
  DemandFollowerState after;
  after.output = at_rest();
  after.target = neutral;
  const RunFigures fa = RunLoop(
      sc, amax, steps, figures_from,
      [&](std::int64_t k) -> const PoseReference& {
        after.target = target_at[static_cast<size_t>(k)];
        return StepDemandFollower(fp, &after);
      },
      &rows_after);

  std::printf(
      "1 Hz heave sine of %.3f m from a %.0f Hz host (jitter ±%.0f %%, seed %u), "
      "figures from t = %.1f s, acceleration limit %.1f m/s^2:\n",
      amplitude, host_rate, jitter * 100, seed, figures_from, amax);
  Print("before", fb);
  Print("after", fa);
  const std::string path =
      out + "/follower_" + std::to_string(static_cast<int>(host_rate)) + "hz.csv";
  FILE* csv = std::fopen(path.c_str(), "w");
  if (csv == nullptr) {
    std::fprintf(stderr, "follower_figure: cannot write %s\n", path.c_str());
    return 1;
  }
  std::fprintf(csv, "t,z_ddot_before,z_ddot_after");
  for (int i = 1; i <= 6; ++i) std::fprintf(csv, ",f%d_before", i);
  for (int i = 1; i <= 6; ++i) std::fprintf(csv, ",f%d_after", i);
  std::fprintf(csv, "\n");
  for (size_t k = 0; k < rows_before.size() && k < rows_after.size(); ++k) {
    std::fprintf(csv, "%.4f,%.6g,%.6g", static_cast<double>(k) * sc.dt, rows_before[k].z_ddot,
                 rows_after[k].z_ddot);
    for (int i = 0; i < 6; ++i) std::fprintf(csv, ",%.6g", rows_before[k].force[i]);
    for (int i = 0; i < 6; ++i) std::fprintf(csv, ",%.6g", rows_after[k].force[i]);
    std::fprintf(csv, "\n");
  }
  std::fclose(csv);
  std::printf("wrote %s\n", path.c_str());
  return fb.ok && fa.ok ? 0 : 1;
}
