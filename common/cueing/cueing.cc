#include "common/cueing/cueing.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace stewart {

Vector6d ClampDemand(const DemandFollowerParams& p, const Vector6d& demand,
                     const Vector6d& previous_target) {
  Vector6d out;
  for (int i = 0; i < 6; ++i) {
    const double lo = p.envelope.min[i] + p.envelope_margin;
    const double hi = p.envelope.max[i] - p.envelope_margin;
    out[i] = std::isfinite(demand[i]) ? std::clamp(demand[i], lo, hi) : previous_target[i];
  }
  return out;
}

void ValidateDemandFollowerParams(const DemandFollowerParams& p) {
  auto fail = [](const std::string& what) { throw std::invalid_argument(what); };
  if (!(std::isfinite(p.dt) && p.dt > 0.0)) fail("demand follower: dt must be > 0 s");
  if (!(std::isfinite(p.bandwidth) && p.bandwidth > 0.0)) fail("demand follower: bandwidth > 0");
  for (int i = 0; i < 6; ++i) {
    if (!(p.max_velocity[i] > 0.0 && p.max_acceleration[i] > 0.0 && p.max_jerk[i] > 0.0 &&
          std::isfinite(p.max_velocity[i]) && std::isfinite(p.max_acceleration[i]) &&
          std::isfinite(p.max_jerk[i]))) {
      fail("demand follower: velocity, acceleration and jerk limits must be finite and > 0 (axis " +
           std::to_string(i) + ")");
    }
    if (!(p.envelope.max[i] - p.envelope_margin > p.envelope.min[i] + p.envelope_margin)) {
      fail("demand follower: envelope_margin leaves no room on axis " + std::to_string(i));
    }
  }
}

namespace {

// One step of constant jerk j, integrated exactly.
AxisState Integrate(const AxisState& s, double j, double dt) {
  return {s.x + s.v * dt + 0.5 * s.a * dt * dt + j * dt * dt * dt / 6.0,
          s.v + s.a * dt + 0.5 * j * dt * dt, s.a + j * dt};
}

bool WithinLimits(const AxisState& s, const AxisLimits& l) {
  return s.x >= l.lo && s.x <= l.hi && std::abs(s.v) <= l.v_max && std::abs(s.a) <= l.a_max;
}

// At rest for the braking policy: velocity and acceleration below what one step of full jerk
// changes; what is left moves the axis by less than v·dt per step, and the next braking brings
// it back.
bool AtRest(const AxisState& s, const AxisLimits& l) {
  return std::abs(s.v) <= l.j_max * l.dt * l.dt && std::abs(s.a) <= l.j_max * l.dt;
}

}  // namespace

// A sufficient condition for Recoverable, in closed form: under the braking policy the speed
// never exceeds S = |v| + a²/(2j) (the acceleration is ramped toward the braking one at full
// jerk; while it has the velocity's sign the speed grows by at most a²/(2j)), and the stop
// takes at most T = (|a| + a_max)/j + S/a_max + a_max/j, so the axis stays within S·T of x.
// Margins cover the discrete steps (a few j·dt² of speed, a few S·dt of travel; steps with
// j·dt ≤ a_max/10 only). When it
// holds, SimulatedRecoverable finds the axis recoverable too (the property test
// DemandFollowerTest.SurelyRecoverableImpliesSimulatedRecoverable checks it on random states); when
// it does not, the simulation decides.
bool SurelyRecoverable(const AxisState& s, const AxisLimits& l) {
  // Only for fine steps (a step of full jerk changes the acceleration by at most a tenth of
  // its limit): coarser ones chatter, and the simulation decides.
  if (!(l.j_max * l.dt <= 0.1 * l.a_max)) return false;
  const double speed = std::abs(s.v) + s.a * s.a / (2.0 * l.j_max);
  if (!(std::abs(s.a) <= l.a_max && speed + 4.0 * l.j_max * l.dt * l.dt <= l.v_max)) return false;
  const double t_stop =
      (std::abs(s.a) + l.a_max) / l.j_max + speed / l.a_max + l.a_max / l.j_max + 8.0 * l.dt;
  const double reach = 1.25 * speed * t_stop + 8.0 * l.j_max * l.dt * l.dt * l.dt;
  return s.x - reach >= l.lo && s.x + reach <= l.hi;
}

// The braking policy simulated from s with the follower's own steps. Bounded: a stop takes at most
// about v/a + 2a/j; beyond kMaxSteps the state is treated as not recoverable.
bool SimulatedRecoverable(AxisState s, const AxisLimits& l) {
  constexpr int kMaxSteps = 20000;
  for (int n = 0; n < kMaxSteps; ++n) {
    if (!WithinLimits(s, l)) return false;
    if (AtRest(s, l)) return true;
    s = Integrate(s, CalcBrakingJerk(s.v, s.a, l.a_max, l.j_max, l.dt), l.dt);
  }
  return false;
}

bool Recoverable(const AxisState& s, const AxisLimits& l) {
  return SurelyRecoverable(s, l) || SimulatedRecoverable(s, l);
}

double CalcBrakingJerk(double v, double a, double a_max, double j_max, double dt) {
  // The velocity reached if the acceleration were ramped to zero now at full jerk.
  const double v_end = v + a * std::abs(a) / (2.0 * j_max);
  const double dead_band = j_max * dt * dt;
  double a_goal = 0.0;
  if (v_end > dead_band) {
    a_goal = -a_max;
  } else if (v_end < -dead_band) {
    a_goal = a_max;
  }
  return std::clamp((a_goal - a) / dt, -j_max, j_max);
}

const PoseReference& StepDemandFollower(const DemandFollowerParams& p, DemandFollowerState* s) {
  PoseReference& r = s->output;
  const double dt = p.dt, w = p.bandwidth;
  for (int i = 0; i < 6; ++i) {
    const AxisLimits l{p.envelope.min[i] + p.envelope_margin,
                       p.envelope.max[i] - p.envelope_margin,
                       p.max_velocity[i],
                       p.max_acceleration[i],
                       p.max_jerk[i],
                       dt};
    const AxisState now{r.pose[i], r.pose_dot[i], r.pose_ddot[i]};
    // Critically damped demand, limited in acceleration and by the velocity governor.
    double a_goal = w * w * (s->target[i] - now.x) - 2.0 * w * now.v;
    a_goal = std::clamp(a_goal, -l.a_max, l.a_max);
    a_goal = std::min(a_goal, std::sqrt(2.0 * l.j_max * std::max(l.v_max - now.v, 0.0)));
    a_goal = std::max(a_goal, -std::sqrt(2.0 * l.j_max * std::max(l.v_max + now.v, 0.0)));
    const double j_track = std::clamp((a_goal - now.a) / dt, -l.j_max, l.j_max);
    AxisState next = Integrate(now, j_track, dt);
    if (!Recoverable(next, l)) {
      ++s->braking_steps;
      next = Integrate(now, CalcBrakingJerk(now.v, now.a, l.a_max, l.j_max, dt), dt);
    }
    // The guard: the limits hold whatever happened above.
    if (!WithinLimits(next, l)) {
      ++s->limit_overrides;
      next.a = std::clamp(next.a, -l.a_max, l.a_max);
      next.v = std::clamp(next.v, -l.v_max, l.v_max);
      if (next.x < l.lo || next.x > l.hi) next = AxisState{std::clamp(next.x, l.lo, l.hi), 0, 0};
    }
    r.pose[i] = next.x;
    r.pose_dot[i] = next.v;
    r.pose_ddot[i] = next.a;
  }
  return r;
}

}  // namespace stewart
