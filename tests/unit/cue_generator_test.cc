// The cueing service's decisions (common/cueing/cue_generator.h), driven without DDS: source
// selection and its blend, a silent host's fade to neutral, the mode blends, the lockstep
// host's demands applied by platform time whatever their arrival, and hostile input.

#include "common/cueing/cue_generator.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "common/config/stewart_config.h"

namespace stewart {
namespace {

CueGeneratorParams Params(CueSource source) {
  StewartConfig c = DefaultConfig();
  c.cueing.source = source;
  c.modes.start_engaged = true;  // the follower starts at the neutral pose
  return MakeCueGeneratorParams(c);
}

Vector6d Offset(const CueGeneratorParams& p, double dx, double droll) {
  Vector6d pose = p.washout.neutral_pose;
  pose[0] += dx;
  pose[3] += droll;
  return pose;
}

VehicleMotionSample Surge(double ax) {
  VehicleMotionSample m;
  m.specific_force.x() = ax;
  return m;
}

const Eigen::Vector3d kLevel = Eigen::Vector3d::Zero();

// The largest pose change in one period over a run (m or rad per step): a jump between the
// sources or modes would be a step far beyond what the follower's or the washout's rates allow.
double Step(CueGenerator* g, double t, PlatformMode mode, double host_time, Vector6d* last,
            bool* first, CueEvents* events) {
  const PoseReference r = g->Step(t, mode, host_time, events);
  EXPECT_TRUE(r.pose.allFinite() && r.pose_dot.allFinite() && r.pose_ddot.allFinite()) << t;
  const double jump = *first ? 0.0 : (r.pose - *last).cwiseAbs().maxCoeff();
  *last = r.pose;
  *first = false;
  return jump;
}

// Source host on random interleavings of demands and vehicle motion: every switch is counted
// and blended, never a jump (the largest per-period change stays what 1 m/s allows), and the
// source cued is always the kind taken last.
TEST(CueGeneratorTest, HostSourceSwitchesToTheKindTakenLastWithoutAJump) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    const CueGeneratorParams p = Params(CueSource::kHost);
    CueGenerator g(p);
    Vector6d last;
    bool first = true;
    double worst = 0.0;
    bool motion_last = false;
    long long switches = 0;
    for (int k = 0; k < 6000; ++k) {
      const double t = k * p.dt;
      if (k % 20 == 0) {
        // A burst of one kind now and then, jittery values.
        const bool send_motion = (k / 1000) % 2 == 1 ? u(rng) > -0.8 : u(rng) > 0.8;
        if (send_motion) {
          ASSERT_TRUE(g.OfferMotion(Surge(3.0 * u(rng)), kLevel, t));
        } else {
          ASSERT_TRUE(g.OfferDemand(Offset(p, 0.2 * u(rng), 0.1 * u(rng)), Vector6d::Zero(),
                                    Vector6d::Zero(), k, t));
        }
        motion_last = send_motion;
      }
      CueEvents e;
      worst = std::max(worst, Step(&g, t, PlatformMode::kEngaged, t, &last, &first, &e));
      if (e.source_switched) ++switches;
      if (g.counters().source_switches > 0) {
        EXPECT_EQ(e.washout_active, motion_last) << k;
      }
    }
    EXPECT_GT(switches, 2) << trial;
    EXPECT_EQ(switches, g.counters().source_switches);
    EXPECT_LT(worst, 1.0 * p.dt) << trial;  // < 1 m/s (or rad/s) in every period
  }
}

// A host that stops fades to neutral once demand_timeout of host time has passed, counted
// once; the next demand takes over again.
TEST(CueGeneratorTest, ASilentHostFadesToNeutralAndIsCountedOnce) {
  const CueGeneratorParams p = Params(CueSource::kDemand);
  CueGenerator g(p);
  const Vector6d target = Offset(p, 0.15, 0.0);
  ASSERT_TRUE(g.OfferDemand(target, Vector6d::Zero(), Vector6d::Zero(), 1, 0.0));
  CueEvents e;
  PoseReference r;
  int timed_out_at = -1;
  for (int k = 0; k < 8000; ++k) {
    const double t = k * p.dt;
    r = g.Step(t, PlatformMode::kEngaged, t, &e);
    if (e.demand_timed_out) {
      EXPECT_EQ(timed_out_at, -1);
      timed_out_at = k;
    }
    if (k == 450) {
      EXPECT_GT(r.pose[0], 0.5 * target[0]);  // on its way to the demand
    }
  }
  // The first step past demand_timeout after the demand (taken at host time 0).
  EXPECT_EQ(timed_out_at, static_cast<int>(std::floor(p.demand_timeout / p.dt)) + 1);
  EXPECT_EQ(g.counters().demand_timeouts, 1);
  EXPECT_NEAR(r.pose[0], p.washout.neutral_pose[0], 1e-6);  // faded to neutral
  EXPECT_NEAR(r.pose_dot[0], 0.0, 1e-6);
  // Host time stands still while the host is judged: a stalled cueing is not a silent host.
  CueGenerator h(p);
  ASSERT_TRUE(h.OfferDemand(target, Vector6d::Zero(), Vector6d::Zero(), 1, 0.0));
  for (int k = 0; k < 3000; ++k) h.Step(k * p.dt, PlatformMode::kEngaged, 0.0, &e);
  EXPECT_EQ(h.counters().demand_timeouts, 0);
}

// The washout, its vehicle motion stopping, is fed level flight and returns to neutral.
TEST(CueGeneratorTest, SilentVehicleMotionWashesOutToNeutral) {
  const CueGeneratorParams p = Params(CueSource::kWashout);
  CueGenerator g(p);
  ASSERT_TRUE(g.OfferMotion(Surge(2.0), kLevel, 0.0));
  CueEvents e;
  PoseReference r;
  for (int k = 0; k < 30000; ++k) r = g.Step(k * p.dt, PlatformMode::kEngaged, k * p.dt, &e);
  EXPECT_EQ(g.counters().motion_timeouts, 1);
  EXPECT_LT((r.pose - p.washout.neutral_pose).cwiseAbs().maxCoeff(), 1e-3);
}

// ENGAGING blends from the parked pose to the cue over engage_duration, PARKING from where the
// platform was to the parked pose over park_duration; every other mode is the parked pose.
TEST(CueGeneratorTest, ModeBlendsStartWhereThePlatformIsAndEndOnTheirTarget) {
  const CueGeneratorParams p = Params(CueSource::kPaper);
  CueGenerator g(p);
  CueEvents e;
  EXPECT_EQ(g.Step(0.0, PlatformMode::kIdle, 0.0, &e).pose, p.park_pose);
  const double t0 = 0.5;
  EXPECT_NEAR((g.Step(t0, PlatformMode::kEngaging, 0.0, &e).pose - p.park_pose).norm(), 0.0, 1e-12);
  const double t1 = t0 + p.engage_duration;
  const PoseReference engaged = g.Step(t1, PlatformMode::kEngaging, 0.0, &e);
  EXPECT_NEAR((engaged.pose - CalcPaperReference(p.trajectory, t1).pose).norm(), 0.0, 1e-12);
  const PoseReference at_park = g.Step(t1 + 0.5, PlatformMode::kEngaged, 0.0, &e);
  const PoseReference parking = g.Step(t1 + 0.501, PlatformMode::kParking, 0.0, &e);
  EXPECT_NEAR((parking.pose - at_park.pose).norm(), 0.0, 1e-12);  // from where it was
  const PoseReference parked =
      g.Step(t1 + 0.501 + p.park_duration, PlatformMode::kParking, 0.0, &e);
  EXPECT_NEAR((parked.pose - p.park_pose).norm(), 0.0, 1e-12);
  for (const PlatformMode m :
       {PlatformMode::kFault, PlatformMode::kEStop, PlatformMode::kPowerUp}) {
    EXPECT_EQ(g.Step(t1 + 10.0, m, 0.0, &e).pose, p.park_pose);
  }
}

// A lockstep host's stream, in platform time, cut into random batches that arrive between the
// steps: stepping only once the host has reached each step's time, every cut gives the same
// references bit for bit, and each demand is applied once.
TEST(CueGeneratorTest, LockstepHostDemandsApplyByPlatformTimeWhateverTheirArrival) {
  CueGeneratorParams p = Params(CueSource::kDemand);
  p.host_lockstep = true;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  struct Demand {
    Vector6d pose;
    double t;
  };
  std::vector<Demand> stream;
  for (int i = 0; i < 200; ++i) stream.push_back({Offset(p, 0.3 * u(rng), 0.2 * u(rng)), i * 0.02});
  stream.push_back({p.washout.neutral_pose, std::numeric_limits<double>::infinity()});  // the end
  const int steps = 4200;
  auto run = [&](unsigned seed) {
    std::mt19937 cut(seed);
    CueGenerator g(p);
    std::vector<PoseReference> out;
    size_t next = 0;
    for (int k = 0; k < steps; ++k) {
      const double t = k * p.dt;
      while (!g.HostReached(t)) {  // the host sends a batch of 1..30
        const size_t n = std::uniform_int_distribution<size_t>(1, 30)(cut);
        for (size_t i = 0; i < n && next < stream.size(); ++i, ++next) {
          EXPECT_TRUE(g.QueueHostDemand(stream[next].pose, Vector6d::Zero(), Vector6d::Zero(),
                                        static_cast<std::int64_t>(next), stream[next].t));
        }
      }
      CueEvents e;
      out.push_back(g.Step(t, PlatformMode::kEngaged, 0.0, &e));
      std::int64_t due = -1;  // the newest demand whose time has come
      while (due + 1 < 200 && stream[static_cast<size_t>(due + 1)].t <= t) ++due;
      EXPECT_EQ(g.demand_seq(), due) << k;
    }
    EXPECT_EQ(g.counters().demands, 200);  // each once; the end marker never applies
    return out;
  };
  const std::vector<PoseReference> a = run(1);
  for (unsigned seed = 2; seed < 8; ++seed) {
    const std::vector<PoseReference> b = run(seed);
    ASSERT_EQ(a.size(), b.size());
    for (size_t k = 0; k < a.size(); ++k) {
      ASSERT_EQ(a[k].pose, b[k].pose) << seed << " step " << k;
      ASSERT_EQ(a[k].pose_dot, b[k].pose_dot) << seed << " step " << k;
      ASSERT_EQ(a[k].pose_ddot, b[k].pose_ddot) << seed << " step " << k;
    }
  }
}

// Hostile samples: a non-finite field anywhere is refused and counted, changes nothing, and
// never reaches the reference; huge values are clamped into the envelope, so the reference stays
// inside it (shrunk by the margin) within the follower's rate limits.
TEST(CueGeneratorTest, HostileSamplesNeverReachTheReference) {
  const CueGeneratorParams p = Params(CueSource::kHost);
  CueGenerator g(p);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double bad[] = {std::nan(""), std::numeric_limits<double>::infinity(),
                        -std::numeric_limits<double>::infinity()};
  long long refused_demands = 0, refused_motions = 0;
  for (int k = 0; k < 20000; ++k) {
    const double t = k * p.dt;
    if (k % 7 == 0) {
      Vector6d pose = Offset(p, 5.0 * u(rng), 3.0 * u(rng)), rate = Vector6d::Zero();
      const bool hostile = u(rng) > 0.3;
      if (hostile) (u(rng) > 0 ? pose : rate)[k % 6] = bad[k % 3];
      EXPECT_EQ(g.OfferDemand(pose, rate, Vector6d::Zero(), k, t), !hostile);
      refused_demands += hostile;
    }
    if (k % 11 == 0) {
      VehicleMotionSample m = Surge(50.0 * u(rng));
      Eigen::Vector3d attitude = kLevel;
      const bool hostile = u(rng) > 0.3;
      if (hostile) (k % 2 == 0 ? m.angular_velocity : attitude)[k % 3] = bad[k % 3];
      EXPECT_EQ(g.OfferMotion(m, attitude, t), !hostile);
      refused_motions += hostile;
    }
    CueEvents e;
    const PoseReference r = g.Step(t, PlatformMode::kEngaged, t, &e);
    ASSERT_TRUE(r.pose.allFinite() && r.pose_dot.allFinite() && r.pose_ddot.allFinite()) << k;
    for (int i = 0; i < 6; ++i) {
      ASSERT_GE(r.pose[i], p.follower.envelope.min[i] - 1e-9) << k;
      ASSERT_LE(r.pose[i], p.follower.envelope.max[i] + 1e-9) << k;
    }
  }
  EXPECT_EQ(g.counters().rejected_demands, refused_demands);
  EXPECT_EQ(g.counters().rejected_motions, refused_motions);
  // A lockstep host's NaN time is refused; +inf (the stream's end) is taken.
  CueGeneratorParams q = p;
  q.host_lockstep = true;
  CueGenerator h(q);
  EXPECT_FALSE(h.QueueHostDemand(q.park_pose, Vector6d::Zero(), Vector6d::Zero(), 0, std::nan("")));
  EXPECT_FALSE(h.HostReached(0.0));
  EXPECT_TRUE(h.QueueHostDemand(q.park_pose, Vector6d::Zero(), Vector6d::Zero(), 1,
                                std::numeric_limits<double>::infinity()));
  EXPECT_TRUE(h.HostReached(1e9));
}

}  // namespace
}  // namespace stewart
