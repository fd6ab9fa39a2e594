#pragma once

// The cueing service's decisions, as pure code: which source cues the platform, the blends
// between sources and between the platform's modes, what a silent host fades to, and (with a
// lockstep host) which demand applies at which platform time. The stewart-cueing node takes
// the samples from DDS, offers them here with the time it read, and writes what Step returns:
// one reference per platform step. No clock is read here: `host_time` is the node's watcher
// clock (s; common/util/watcher_clock.h), `t` the platform time (s) of the step cued.
//
//   source paper:   the paper's trajectory (common/trajectory/paper_trajectory.h)
//   source demand:  host PoseDemands through the demand follower (common/cueing/cueing.h)
//   source washout: host VehicleMotion through the washout (common/cueing/washout.h)
//   source host:    whichever of the two the host sent last; a switch blends from the other
//                   live reference over switch_duration (smoothstep, no jump)
// A host that stops for demand_timeout of host time fades to neutral: the follower is sent to
// the neutral pose, the washout is fed level flight (its filters wash out).
// Modes (the platform's, from its state): ENGAGING blends from the parked pose to the cue over
// engage_duration; ENGAGED is the cue; PARKING blends from where the platform was to the
// parked pose over park_duration; every other mode holds the parked pose.

#include <cstdint>
#include <deque>
#include <limits>

#include "common/cueing/cueing.h"
#include "common/cueing/washout.h"
#include "common/plant/mode_machine.h"
#include "common/trajectory/blend.h"
#include "common/trajectory/paper_trajectory.h"
#include "common/trajectory/reference.h"

namespace stewart {

enum class CueSource { kPaper, kDemand, kWashout, kHost };
const char* ToString(CueSource source);

struct CueGeneratorParams {
  CueSource source = CueSource::kPaper;
  double dt = 0.001;  // s, the platform's period: the follower and the washout step at it
  PaperTrajectory trajectory;
  DemandFollowerParams follower;             // its dt is dt
  WashoutParams washout;                     // neutral pose and envelope included
  Vector6d initial_pose = Vector6d::Zero();  // where the follower starts
  Vector6d park_pose = Vector6d::Zero();
  double demand_timeout = 0.5;   // s of host time without a sample: fade to neutral
  double switch_duration = 1.0;  // s, source host: the blend between demand and washout
  double engage_duration = 3.0;  // s, the blend from the parked pose to the cue
  double park_duration = 3.0;    // s, the blend from where the platform was to the parked pose
  bool host_lockstep = false;    // demands apply from their platform time (QueueHostDemand)
};

// What a Step did besides its reference: for the node's log.
struct CueEvents {
  bool demand_timed_out = false;  // the demands stopped: fading to neutral
  bool motion_timed_out = false;  // the vehicle motion stopped: fading to neutral
  bool source_switched = false;   // source host: now cueing from washout_active
  bool washout_active = false;
};

struct CueCounters {
  long long demands = 0;           // taken (lockstep host: applied)
  long long rejected_demands = 0;  // a non-finite field anywhere in the sample
  long long vehicle_motions = 0;
  long long rejected_motions = 0;  // a non-finite field anywhere in the sample
  long long demand_timeouts = 0;
  long long motion_timeouts = 0;
  long long source_switches = 0;
};

class CueGenerator {
 public:
  // Throws std::invalid_argument naming a bad follower or washout parameter.
  explicit CueGenerator(const CueGeneratorParams& params);

  // A host pose demand taken at host_time: it becomes the follower's target (clamped into the
  // shrunk envelope). False, and nothing changes, when any field is not finite.
  bool OfferDemand(const Vector6d& pose, const Vector6d& pose_dot, const Vector6d& pose_ddot,
                   std::int64_t seq, double host_time);
  // Host vehicle motion taken at host_time (the attitude is only checked). False, and nothing
  // changes, when any field is not finite.
  bool OfferMotion(const VehicleMotionSample& motion, const Eigen::Vector3d& attitude,
                   double host_time);
  // Lockstep host: a demand that applies from its platform_time (the stream is ordered in
  // platform time). False when a field, or the time, is not finite.
  bool QueueHostDemand(const Vector6d& pose, const Vector6d& pose_dot, const Vector6d& pose_ddot,
                       std::int64_t seq, double platform_time);
  // Lockstep host: the host has published up to platform time t, so every demand that applies
  // by t has arrived and the reference for t does not depend on when samples came.
  bool HostReached(double t) const { return host_horizon_ >= t; }

  // The reference for platform time t with the platform in `mode`. host_time is read once per
  // step for the timeouts (not with a lockstep host, whose demands are timed by platform time).
  PoseReference Step(double t, PlatformMode mode, double host_time, CueEvents* events);

  // The demand in effect (its seq; −1: none yet).
  std::int64_t demand_seq() const { return demand_seq_; }
  const CueCounters& counters() const { return counters_; }
  const DemandFollowerState& follower() const { return follower_; }
  const WashoutState& washout() const { return washout_; }

 private:
  PoseReference HostCue(double t, double host_time, CueEvents* events);
  // Source host: the washout's weight in the cue at t (0: the demands', 1: the washout's), with
  // its rates.
  Smoothstep WashoutWeight(double t) const;
  void ApplyHostDemands(double t);

  CueGeneratorParams p_;
  CueCounters counters_;
  DemandFollowerState follower_;
  WashoutState washout_;
  VehicleMotionSample motion_;
  PoseReference demand_ref_, washout_ref_;
  std::int64_t demand_seq_ = -1;
  // The order in which the host's samples were taken (0: none yet): source host cues from
  // the kind taken last.
  std::uint64_t offers_ = 0, last_demand_offer_ = 0, last_motion_offer_ = 0;
  double last_demand_host_time_ = 0.0, last_motion_host_time_ = 0.0;
  bool demand_timed_out_ = false, motion_timed_out_ = false;
  bool washout_active_ = false;
  double switch_since_ = 0.0;
  double switch_from_ = 0.0;  // the washout's weight when the last switch began
  double last_time_ = 0.0;
  bool have_time_ = false;
  PlatformMode mode_ = PlatformMode::kPowerUp;
  double mode_since_ = 0.0;
  PoseReference mode_from_, last_ref_;
  struct HostDemand {
    Vector6d pose;
    std::int64_t seq;
    double platform_time;
  };
  std::deque<HostDemand> host_queue_;
  double host_horizon_ = -std::numeric_limits<double>::infinity();
};

}  // namespace stewart
