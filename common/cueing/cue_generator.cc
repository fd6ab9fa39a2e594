#include "common/cueing/cue_generator.h"

#include <cmath>

#include "common/trajectory/blend.h"

namespace stewart {

const char* ToString(CueSource source) {
  switch (source) {
    case CueSource::kPaper:
      return "paper";
    case CueSource::kDemand:
      return "demand";
    case CueSource::kWashout:
      return "washout";
    case CueSource::kHost:
      return "host";
  }
  return "?";
}

namespace {

bool AllFinite(const Vector6d& pose, const Vector6d& pose_dot, const Vector6d& pose_ddot) {
  return pose.allFinite() && pose_dot.allFinite() && pose_ddot.allFinite();
}

// from + w·(to − from), w a weight with its first and second time derivatives (the product
// rule gives the reference's).
PoseReference Mix(const PoseReference& from, const PoseReference& to, const Smoothstep& w) {
  const Vector6d diff = to.pose - from.pose;
  const Vector6d diff_dot = to.pose_dot - from.pose_dot;
  const Vector6d diff_ddot = to.pose_ddot - from.pose_ddot;
  PoseReference r;
  r.pose = from.pose + w.value * diff;
  r.pose_dot = from.pose_dot + w.d1 * diff + w.value * diff_dot;
  r.pose_ddot = from.pose_ddot + w.d2 * diff + 2.0 * w.d1 * diff_dot + w.value * diff_ddot;
  return r;
}

}  // namespace

CueGenerator::CueGenerator(const CueGeneratorParams& params) : p_(params) {
  ValidateDemandFollowerParams(p_.follower);
  washout_ = MakeWashoutState(p_.washout, p_.dt);
  follower_.output = StillReference(p_.initial_pose);
  follower_.target = p_.initial_pose;
  demand_ref_ = follower_.output;
  washout_ref_ = StillReference(p_.washout.neutral_pose);
}

bool CueGenerator::OfferDemand(const Vector6d& pose, const Vector6d& pose_dot,
                               const Vector6d& pose_ddot, std::int64_t seq, double host_time) {
  if (!AllFinite(pose, pose_dot, pose_ddot)) {
    ++counters_.rejected_demands;
    return false;
  }
  ++counters_.demands;
  follower_.target = ClampDemand(p_.follower, pose, follower_.target);
  demand_seq_ = seq;
  last_demand_offer_ = ++offers_;
  last_demand_host_time_ = host_time;
  demand_timed_out_ = false;
  return true;
}

bool CueGenerator::OfferMotion(const VehicleMotionSample& motion, const Eigen::Vector3d& attitude,
                               double host_time) {
  if (!motion.specific_force.allFinite() || !motion.angular_velocity.allFinite() ||
      !attitude.allFinite()) {
    ++counters_.rejected_motions;
    return false;
  }
  ++counters_.vehicle_motions;
  motion_ = motion;
  last_motion_offer_ = ++offers_;
  last_motion_host_time_ = host_time;
  motion_timed_out_ = false;
  return true;
}

bool CueGenerator::QueueHostDemand(const Vector6d& pose, const Vector6d& pose_dot,
                                   const Vector6d& pose_ddot, std::int64_t seq,
                                   double platform_time) {
  // +inf is a stream's end (replay's last demand): everything after it has arrived.
  if (!AllFinite(pose, pose_dot, pose_ddot) || std::isnan(platform_time)) {
    ++counters_.rejected_demands;
    return false;
  }
  host_queue_.push_back({pose, seq, platform_time});
  host_horizon_ = std::max(host_horizon_, platform_time);
  return true;
}

void CueGenerator::ApplyHostDemands(double t) {
  // The newest demand due by platform time t becomes the target.
  bool any = false;
  HostDemand due{};
  while (!host_queue_.empty() && host_queue_.front().platform_time <= t) {
    due = host_queue_.front();
    any = true;
    host_queue_.pop_front();
    ++counters_.demands;
  }
  if (!any) return;
  follower_.target = ClampDemand(p_.follower, due.pose, follower_.target);
  demand_seq_ = due.seq;
}

PoseReference CueGenerator::HostCue(double t, double host_time, CueEvents* events) {
  const double dt = have_time_ ? t - last_time_ : 0.0;
  const CueSource source = p_.source;
  const bool uses_demand = source == CueSource::kDemand || source == CueSource::kHost;
  const bool uses_washout = source == CueSource::kWashout || source == CueSource::kHost;
  // A lockstep host's demands are timed by platform time, never by the host's clock.
  if (!p_.host_lockstep) {
    if (uses_demand && last_demand_offer_ != 0 && !demand_timed_out_ &&
        host_time - last_demand_host_time_ > p_.demand_timeout) {
      demand_timed_out_ = true;
      events->demand_timed_out = true;
      ++counters_.demand_timeouts;
      follower_.target = ClampDemand(p_.follower, p_.washout.neutral_pose, follower_.target);
    }
    if (uses_washout && last_motion_offer_ != 0 && !motion_timed_out_ &&
        host_time - last_motion_host_time_ > p_.demand_timeout) {
      motion_timed_out_ = true;
      events->motion_timed_out = true;
      ++counters_.motion_timeouts;
      motion_ = VehicleMotionSample{};  // level flight: the washout returns to neutral
      motion_.specific_force.z() = -p_.washout.gravity;
    }
  }
  // The follower and the washout step at dt: one step per period (several if states were
  // skipped, none for a repeated time).
  const auto steps = static_cast<int>(std::lround(dt / p_.dt));
  if (uses_demand) {
    for (int i = 0; i < steps; ++i) demand_ref_ = StepDemandFollower(p_.follower, &follower_);
  }
  if (uses_washout) {
    for (int i = 0; i < steps; ++i) washout_ref_ = StepWashout(p_.washout, motion_, &washout_);
  }
  if (source == CueSource::kDemand) return demand_ref_;
  if (source == CueSource::kWashout) return washout_ref_;
  const bool washout_active = last_motion_offer_ != 0 && last_motion_offer_ > last_demand_offer_;
  if (washout_active != washout_active_) {
    // From wherever the blend is now: a switch back before the last one ended turns it round
    // where it stands (starting again from the other source would jump).
    switch_from_ = WashoutWeight(t).value;
    washout_active_ = washout_active;
    switch_since_ = t;
    ++counters_.source_switches;
    events->source_switched = true;
  }
  events->washout_active = washout_active_;
  if (counters_.source_switches == 0) return washout_active_ ? washout_ref_ : demand_ref_;
  return Mix(demand_ref_, washout_ref_, WashoutWeight(t));
}

Smoothstep CueGenerator::WashoutWeight(double t) const {
  // Smoothstep from switch_from_ to the target over its share of switch_duration.
  const double delta = (washout_active_ ? 1.0 : 0.0) - switch_from_;
  const double span = p_.switch_duration * std::abs(delta);
  const double u = span > 0.0 ? (t - switch_since_) / span : 1.0;
  const Smoothstep s = CalcSmoothstep(u);
  const double rate = u > 0.0 && u < 1.0 ? 1.0 / span : 0.0;
  return {switch_from_ + delta * s.value, delta * s.d1 * rate, delta * s.d2 * rate * rate};
}

PoseReference CueGenerator::Step(double t, PlatformMode mode, double host_time, CueEvents* events) {
  *events = CueEvents{};
  if (p_.host_lockstep) ApplyHostDemands(t);
  const PoseReference cue = p_.source == CueSource::kPaper ? CalcPaperReference(p_.trajectory, t)
                                                           : HostCue(t, host_time, events);
  last_time_ = t;
  have_time_ = true;
  if (mode != mode_) {
    mode_ = mode;
    mode_since_ = t;
    mode_from_ = last_ref_;
  }
  const PoseReference park = StillReference(p_.park_pose);
  PoseReference ref;
  switch (mode) {
    case PlatformMode::kEngaging:
      ref = BlendReferences(park, cue, t, mode_since_, p_.engage_duration);
      break;
    case PlatformMode::kEngaged:
      ref = cue;
      break;
    case PlatformMode::kParking:
      ref = BlendReferences(mode_from_, park, t, mode_since_, p_.park_duration);
      break;
    default:
      ref = park;
      break;
  }
  last_ref_ = StillReference(ref.pose);
  return ref;
}

}  // namespace stewart
