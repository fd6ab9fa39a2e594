// The telemetry analysis on hand-built recordings: sequence accounting, the tracking summary
// rebuilt from status + command + state exactly as TrackingMetrics computes it, modes and
// faults, the joined table and run comparison.

#include <algorithm>
#include <random>

#include <gtest/gtest.h>

#include "common/sim/tracking_metrics.h"
#include "common/telemetry/analysis.h"
#include "common/telemetry/cue_fidelity.h"
#include "common/util/sequence_tracker.h"

namespace stewart::telemetry {
namespace {

TEST(SequenceTrackerTest, CountsGapsDuplicatesLateSamplesAndRestarts) {
  SequenceTracker t;
  // 3, 4, 7, 8 skipped; 5 again; 0 and 1 sent again out of order (a re-published answer);
  // 8 arrives late and fills its gap.
  for (uint64_t s : {0, 1, 2, 5, 5, 6, 9, 0, 1, 8}) t.Add(s);
  const SequenceCounts& c = t.counts();
  EXPECT_EQ(c.samples, 10);
  EXPECT_EQ(c.lost, 3);  // 3, 4, 7
  EXPECT_EQ(c.gaps, 2);
  EXPECT_EQ(c.duplicates, 3);  // 5, 0, 1
  EXPECT_EQ(c.restarts, 0);
  // A publisher that restarts from 0 after 200 samples.
  SequenceTracker r;
  for (uint64_t s = 0; s < 200; ++s) r.Add(s);
  for (uint64_t s = 0; s < 10; ++s) r.Add(s);
  EXPECT_EQ(r.counts().restarts, 1);
  EXPECT_EQ(r.counts().duplicates, 0);
  EXPECT_EQ(r.counts().lost, 0);
}

Vector6d Axis(double base, int k) {
  Vector6d v;
  for (int i = 0; i < 6; ++i) v[i] = base * (i + 1) + 1e-3 * k;
  return v;
}

template <typename Repeated>
void Fill(Repeated* r, const Vector6d& v) {
  for (int i = 0; i < 6; ++i) r->Add(v[i]);
}

// n states at 1 kHz, each answered (status + command), one state re-published (a lockstep
// retry), a fault raised at step 30 with the forward-kinematics bit.
PlatformData MakeRun(int n, double error_scale) {
  PlatformData d;
  for (int k = 0; k < n; ++k) {
    Stamped<msg::PlatformState> s;
    s.log_time_ns = static_cast<uint64_t>(k) * 1000000;
    s.msg.set_seq(static_cast<uint64_t>(k));
    s.msg.set_platform_time(k * 1e-3);
    Fill(s.msg.mutable_pose(), Axis(0.01, k));
    Fill(s.msg.mutable_leg_length(), Axis(0.1, k));
    Fill(s.msg.mutable_leg_force(), Axis(100.0, k));
    s.msg.set_fk_iterations(static_cast<uint32_t>(1 + k % 3));
    s.msg.set_mode(k < 30 ? msg::MODE_ENGAGED : msg::MODE_FAULT);
    s.msg.set_fault_bits(k < 30 ? 0 : 4);
    d.states.push_back(s);
    if (k == 10) d.states.push_back(s);  // re-published
    Stamped<msg::ControllerStatus> st;
    st.msg.set_state_seq(static_cast<uint64_t>(k));
    Fill(st.msg.mutable_error(), error_scale * Axis(1e-6, k));
    Fill(st.msg.mutable_sliding(), Axis(1e-5, k));
    st.msg.set_saturated_mask(k == 5 ? 1 : 0);
    d.statuses.push_back(st);
    Stamped<msg::ActuatorCommand> c;
    c.msg.set_state_seq(static_cast<uint64_t>(k));
    Fill(c.msg.mutable_leg_force(), Axis(50.0, k * k));
    d.commands.push_back(c);
    if (k == 10) d.commands.push_back(c);  // the repeated answer
  }
  return d;
}

TEST(TelemetryAnalysisTest, TrackingIsRebuiltExactlyAsTheControllerComputesIt) {
  const PlatformData d = MakeRun(50, 1.0);
  const PlatformAnalysis a = AnalysePlatform(0, d, 0.010);
  TrackingMetrics expected(0.010);
  for (int k = 0; k < 50; ++k) {
    expected.Add(k * 1e-3, Axis(1e-6, k), Axis(1e-5, k), Axis(50.0, k * k), Axis(0.1, k), k == 5);
  }
  const TrackingSummary e = expected.Summary();
  const TrackingSummary& s = a.tracking.summary;
  EXPECT_EQ(s.rms_error, e.rms_error);
  EXPECT_EQ(s.max_error, e.max_error);
  EXPECT_EQ(s.force_total_variation, e.force_total_variation);
  EXPECT_EQ(s.peak_leg_force, e.peak_leg_force);
  EXPECT_EQ(s.saturated_steps, 1);
  EXPECT_EQ(s.steps, 50);  // the repeated answer counted once
  EXPECT_EQ(a.states, 50);
  EXPECT_EQ(a.states_without_command, 0);
  EXPECT_EQ(a.tracking.fk_max_iterations, 3);
  // Modes: the initial one, then the fault with its bits; one forward-kinematics failure.
  ASSERT_EQ(a.mode_changes.size(), 2u);
  EXPECT_EQ(a.mode_changes[1].mode, msg::MODE_FAULT);
  EXPECT_DOUBLE_EQ(a.mode_changes[1].platform_time, 0.030);
  EXPECT_EQ(a.fk_failures, 1);
  EXPECT_EQ(a.final_fault_bits, 4u);
  EXPECT_DOUBLE_EQ(a.peak_applied_force, 600.0 + 49e-3);  // leg 6 at the last state
  // A window end leaves later states out of the tracking figures.
  const PlatformAnalysis w = AnalysePlatform(0, d, 0.010, 0.019);
  EXPECT_EQ(w.tracking.summary.window_samples, 10);
}

TEST(TelemetryAnalysisTest, JoinAndCompare) {
  const PlatformData a = MakeRun(40, 1.0), b = MakeRun(40, 1.0), c = MakeRun(40, 2.0);
  const auto rows = JoinByState(a);
  ASSERT_EQ(rows.size(), 40u);
  EXPECT_TRUE(rows[7].has_status && rows[7].has_command && !rows[7].has_reference);
  EXPECT_EQ(rows[7].command, Axis(50.0, 49));
  const RunComparison same = CompareRuns(a, b);
  EXPECT_TRUE(same.identical);
  EXPECT_EQ(same.matched, 40);
  const RunComparison differ = CompareRuns(a, c);
  EXPECT_FALSE(differ.identical);
  // |e_c − e_a| = e_a, largest at the last state: 1e-6·(i+1) + 1e-3·39.
  EXPECT_DOUBLE_EQ(differ.error_diff_max[0], 1e-6 + 39e-3);
  PlatformData shorter = MakeRun(30, 1.0);
  const RunComparison cut = CompareRuns(a, shorter);
  EXPECT_EQ(cut.only_a, 10);
  EXPECT_FALSE(cut.identical);
}

}  // namespace
}  // namespace stewart::telemetry

namespace stewart::telemetry {
namespace {

// A platform's samples as a recorder writes them, for the one-pass tests: 3000-5000 states at
// 1 kHz (one in 50 re-published, as a lockstep retry), the cueing's reference for each state
// sent a state early, statuses and commands for most states (one in 60 answered twice, the
// second answer different: a standby's), each stream lagging the others by up to 300 states.
struct Interleaved {
  struct Item {
    double at;  // when the recorder "wrote" it
    int kind;   // 0 state, 1 reference, 2 status, 3 command
    size_t index;
  };
  PlatformData samples;     // each stream in the order made
  std::vector<Item> items;  // all of them, in the file's order
  PlatformData ordered;     // each stream in the file's order (what a whole-recording load sees)
};
Interleaved MakeInterleavedRun(std::mt19937& rng) {
  Interleaved run;
  PlatformData& d = run.samples;
  auto& items = run.items;
  const int n = 3000 + static_cast<int>(rng() % 2000);
  std::uniform_real_distribution<double> lag(0.0, 300.0);
  for (int k = 0; k < n; ++k) {
    Stamped<msg::PlatformState> s;
    s.msg.set_seq(static_cast<uint64_t>(k));
    s.msg.set_platform_time(k * 1e-3);
    Fill(s.msg.mutable_pose(), Axis(0.01, k));
    Fill(s.msg.mutable_leg_length(), Axis(0.1, k % 97));
    Fill(s.msg.mutable_leg_force(), Axis(100.0, (k * 7) % 113));
    s.msg.set_fk_iterations(static_cast<uint32_t>(1 + rng() % 4));
    s.msg.set_fk_residual(1e-12 * static_cast<double>(rng() % 1000));
    s.msg.set_mode(k % 700 < 650 ? msg::MODE_ENGAGED : msg::MODE_PARKING);
    s.msg.set_fault_bits(k % 1500 < 1400 ? 0u : 4u);
    s.msg.set_force_source(msg::FORCE_CONTROLLER);
    s.msg.add_controller_guid(k < n / 2 ? 1 : 2);
    s.msg.add_controller_guid(7);
    const int copies = rng() % 50 == 0 ? 2 : 1;
    for (int c = 0; c < copies; ++c) {
      items.push_back({k + lag(rng), 0, d.states.size()});
      d.states.push_back(s);
    }
    if (rng() % 25 != 0) {  // the cueing answers state k - 1 with this one's reference
      Stamped<msg::Reference> r;
      r.msg.set_state_seq(static_cast<uint64_t>(k));
      Fill(r.msg.mutable_pose(), Axis(0.02, k));
      items.push_back({k - 1 + lag(rng), 1, d.references.size()});
      d.references.push_back(r);
    }
    if (rng() % 40 != 0) {  // sometimes no status
      Stamped<msg::ControllerStatus> st;
      st.msg.set_state_seq(static_cast<uint64_t>(k));
      Fill(st.msg.mutable_error(), Axis(1e-6 * static_cast<double>(1 + rng() % 5), k));
      Fill(st.msg.mutable_sliding(), Axis(1e-5, k));
      st.msg.set_saturated_mask(rng() % 100 == 0 ? 1 : 0);
      items.push_back({k + lag(rng), 2, d.statuses.size()});
      d.statuses.push_back(st);
    }
    if (rng() % 30 != 0) {  // sometimes unanswered
      const int answers = rng() % 60 == 0 ? 2 : 1;
      for (int a = 0; a < answers; ++a) {
        Stamped<msg::ActuatorCommand> c;
        c.msg.set_state_seq(static_cast<uint64_t>(k));
        Fill(c.msg.mutable_leg_force(), Axis(50.0 + a, (k * 13) % 101));
        items.push_back({k + lag(rng) + a, 3, d.commands.size()});
        d.commands.push_back(c);
      }
    }
  }
  std::stable_sort(
      items.begin(), items.end(),
      [](const Interleaved::Item& a, const Interleaved::Item& b) { return a.at < b.at; });
  for (const auto& it : items) {
    if (it.kind == 0) run.ordered.states.push_back(d.states[it.index]);
    if (it.kind == 1) run.ordered.references.push_back(d.references[it.index]);
    if (it.kind == 2) run.ordered.statuses.push_back(d.statuses[it.index]);
    if (it.kind == 3) run.ordered.commands.push_back(d.commands[it.index]);
  }
  return run;
}

// Must show (issue 17): the one-pass analyser in bounded memory gives AnalysePlatform's result
// exactly when the samples arrive interleaved as a recorder writes them (each stream in its own
// order, the streams lagging each other by up to a few hundred states, repeats, states no
// command answered, statuses missing), and it holds at most a few windows of samples.
TEST(PlatformAnalyserTest, OnePassInBoundedMemoryEqualsTheWholeRecordingAnalysis) {
  std::mt19937 rng(23);
  for (int trial = 0; trial < 20; ++trial) {
    const Interleaved run = MakeInterleavedRun(rng);
    const PlatformData& d = run.samples;
    const PlatformAnalysis want = AnalysePlatform(0, run.ordered, 0.5, 3.5);
    PlatformAnalyser one_pass(0, 0.5, 3.5, /*window=*/1024);
    std::size_t most_held = 0;
    for (const auto& it : run.items) {
      if (it.kind == 0) one_pass.AddState(d.states[it.index].msg);
      if (it.kind == 2) one_pass.AddStatus(d.statuses[it.index].msg);
      if (it.kind == 3) one_pass.AddCommand(d.commands[it.index].msg);
      most_held = std::max(most_held, one_pass.held());
    }
    const PlatformAnalysis got = one_pass.Finish();
    EXPECT_LT(most_held, 5u * 1024u) << trial;  // states, statuses, waiting commands
    EXPECT_EQ(got.states, want.states) << trial;
    EXPECT_EQ(got.commands, want.commands) << trial;
    EXPECT_EQ(got.states_without_command, want.states_without_command) << trial;
    EXPECT_EQ(got.tracking.summary.rms_error, want.tracking.summary.rms_error) << trial;
    EXPECT_EQ(got.tracking.summary.max_error, want.tracking.summary.max_error) << trial;
    EXPECT_EQ(got.tracking.summary.force_total_variation,
              want.tracking.summary.force_total_variation)
        << trial;
    EXPECT_EQ(got.tracking.summary.window_samples, want.tracking.summary.window_samples) << trial;
    EXPECT_EQ(got.tracking.summary.saturated_steps, want.tracking.summary.saturated_steps);
    EXPECT_EQ(got.tracking.fk_max_iterations, want.tracking.fk_max_iterations) << trial;
    EXPECT_EQ(got.tracking.fk_max_residual, want.tracking.fk_max_residual) << trial;
    EXPECT_EQ(got.peak_leg_force, want.peak_leg_force) << trial;
    EXPECT_EQ(got.leg_length_min, want.leg_length_min) << trial;
    EXPECT_EQ(got.leg_length_max, want.leg_length_max) << trial;
    EXPECT_EQ(got.fk_failures, want.fk_failures) << trial;
    EXPECT_EQ(got.final_fault_bits, want.final_fault_bits) << trial;
    ASSERT_EQ(got.mode_changes.size(), want.mode_changes.size()) << trial;
    for (size_t i = 0; i < got.mode_changes.size(); ++i) {
      EXPECT_EQ(got.mode_changes[i].platform_time, want.mode_changes[i].platform_time);
      EXPECT_EQ(got.mode_changes[i].mode, want.mode_changes[i].mode);
    }
    EXPECT_EQ(got.controller_steps, want.controller_steps) << trial;
    EXPECT_EQ(got.controller_handovers, want.controller_handovers) << trial;
    EXPECT_GT(got.tracking.summary.window_samples, 2000) << trial;
  }
}

// Must show (issue 17): the streaming join (export --joined in bounded memory) gives
// JoinByState's rows exactly when the samples arrive as a recorder writes them: each stream
// in its own order, lagging each other by up to a few hundred states, a reference for the
// next state before its state, repeated states and answers, parts missing; it holds about a
// window of rows; a part later than the window is missing from its row, and a plant counting
// from 0 again gives both runs' rows, in the order they came.
TEST(StateJoinerTest, OnePassInBoundedMemoryEqualsJoinByState) {
  std::mt19937 rng(29);
  for (int trial = 0; trial < 20; ++trial) {
    const Interleaved run = MakeInterleavedRun(rng);
    const PlatformData& d = run.samples;
    const std::vector<JoinedRow> want = JoinByState(run.ordered);
    std::vector<JoinedRow> got;
    StateJoiner joiner([&](const JoinedRow& r) { got.push_back(r); }, /*window=*/1024);
    std::size_t most_held = 0;
    for (const auto& it : run.items) {
      if (it.kind == 0) joiner.AddState(d.states[it.index].msg);
      if (it.kind == 1) joiner.AddReference(d.references[it.index].msg);
      if (it.kind == 2) joiner.AddStatus(d.statuses[it.index].msg);
      if (it.kind == 3) joiner.AddCommand(d.commands[it.index].msg);
      most_held = std::max(most_held, joiner.held());
    }
    joiner.Finish();
    EXPECT_LT(most_held, 1024u + 400u) << trial;
    ASSERT_EQ(got.size(), want.size()) << trial;
    ASSERT_EQ(got.size(), static_cast<size_t>(d.states.back().msg.seq() + 1)) << trial;
    for (size_t i = 0; i < got.size(); ++i) {
      const JoinedRow &x = got[i], &y = want[i];
      ASSERT_EQ(x.seq, y.seq) << trial << " row " << i;
      EXPECT_EQ(x.t, y.t);
      EXPECT_EQ(x.pose, y.pose);
      EXPECT_EQ(x.pose_ref, y.pose_ref);
      EXPECT_EQ(x.error, y.error);
      EXPECT_EQ(x.sliding, y.sliding);
      EXPECT_EQ(x.command, y.command) << trial << " row " << i;
      EXPECT_EQ(x.applied, y.applied);
      EXPECT_EQ(x.leg_length, y.leg_length);
      EXPECT_EQ(x.has_reference, y.has_reference);
      EXPECT_EQ(x.has_status, y.has_status);
      EXPECT_EQ(x.has_command, y.has_command);
      EXPECT_EQ(x.mode, y.mode);
      EXPECT_EQ(x.fault_bits, y.fault_bits);
    }
  }

  // Out of the window: a command 200 states late with a window of 100 is missing; a status
  // with a wild seq far ahead is not held; a plant starting again from 0 gives its rows after.
  std::vector<JoinedRow> got;
  StateJoiner joiner([&](const JoinedRow& r) { got.push_back(r); }, /*window=*/100);
  auto state = [](uint64_t k) {
    msg::PlatformState s;
    s.set_seq(k);
    s.set_platform_time(static_cast<double>(k) * 1e-3);
    return s;
  };
  for (uint64_t k = 0; k < 300; ++k) joiner.AddState(state(k));
  msg::ActuatorCommand late;
  late.set_state_seq(50);
  joiner.AddCommand(late);
  msg::ControllerStatus wild;
  wild.set_state_seq(uint64_t{1} << 40);
  joiner.AddStatus(wild);
  EXPECT_LE(joiner.held(), 101u);
  for (uint64_t k = 0; k < 10; ++k) joiner.AddState(state(k));  // the plant restarted
  joiner.Finish();
  ASSERT_EQ(got.size(), 310u);
  EXPECT_FALSE(got[50].has_command);
  EXPECT_EQ(got[299].seq, 299u);
  EXPECT_EQ(got[300].seq, 0u);
  EXPECT_EQ(got[309].seq, 9u);
}

// Must show (issue 17, compare in bounded memory): the merge of two row streams on platform time
// gives what matching every row of A against B's rows by time gives, on runs that each miss
// random states, differ in some rows and agree bit for bit in others.
TEST(CompareRowStreamsTest, MergeEqualsMatchingByTime) {
  std::mt19937 rng(1218);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int trial = 0; trial < 30; ++trial) {
    std::vector<JoinedRow> a, b;
    const int n = 500 + static_cast<int>(rng() % 3000);
    const double keep = trial % 3 == 0 ? 1.0 : 0.9;
    const bool same_values = trial % 5 == 0;
    for (int k = 0; k < n; ++k) {
      JoinedRow r;
      r.seq = static_cast<std::uint64_t>(k);
      r.t = static_cast<double>(k) * 1e-3;
      r.error = Axis(1e-6 * unit(rng), k);
      r.pose = Axis(0.01, k);
      r.command = Axis(50.0 * unit(rng), k);
      r.has_command = unit(rng) < 0.95;
      r.mode = unit(rng) < 0.99 ? 3 : 5;
      JoinedRow other = r;
      if (!same_values && unit(rng) < 0.3) {
        other.error[static_cast<int>(rng() % 6)] += 1e-7 * unit(rng);
        other.command[static_cast<int>(rng() % 6)] += unit(rng);
      }
      if (unit(rng) < keep) a.push_back(r);
      if (unit(rng) < keep) b.push_back(other);
    }
    // The definition: each row of A looked up by time among B's.
    RunComparison want;
    std::map<double, const JoinedRow*> by_time;
    for (const auto& r : b) by_time.emplace(r.t, &r);
    Vector6d sum_sq = Vector6d::Zero();
    double force_sq = 0.0;
    bool identical = true;
    for (const auto& x : a) {
      const auto it = by_time.find(x.t);
      if (it == by_time.end()) {
        ++want.only_a;
        continue;
      }
      const JoinedRow& y = *it->second;
      ++want.matched;
      const Vector6d de = (y.error - x.error).cwiseAbs();
      sum_sq += de.cwiseProduct(de);
      want.error_diff_max = want.error_diff_max.cwiseMax(de);
      want.pose_diff_max = want.pose_diff_max.cwiseMax((y.pose - x.pose).cwiseAbs());
      const Vector6d df = (y.command - x.command).cwiseAbs();
      force_sq += df.squaredNorm();
      want.command_diff_max = std::max(want.command_diff_max, df.maxCoeff());
      identical = identical && x.error == y.error && x.pose == y.pose && x.command == y.command &&
                  x.has_command == y.has_command && x.mode == y.mode;
    }
    want.only_b = static_cast<long long>(b.size()) - want.matched;
    const auto m = static_cast<double>(want.matched);
    want.error_diff_rms = (sum_sq / m).cwiseSqrt();
    want.command_diff_rms = std::sqrt(force_sq / (6.0 * m));
    want.identical = identical && want.only_a == 0 && want.only_b == 0;

    std::size_t ia = 0, ib = 0;
    const RunComparison got = CompareRowStreams(
        [&](JoinedRow* r) { return ia < a.size() ? (*r = a[ia++], true) : false; },
        [&](JoinedRow* r) { return ib < b.size() ? (*r = b[ib++], true) : false; });
    SCOPED_TRACE("trial " + std::to_string(trial));
    EXPECT_EQ(ia, a.size());  // both streams read to their end
    EXPECT_EQ(ib, b.size());
    EXPECT_EQ(got.matched, want.matched);
    EXPECT_EQ(got.only_a, want.only_a);
    EXPECT_EQ(got.only_b, want.only_b);
    EXPECT_EQ(got.error_diff_rms, want.error_diff_rms);
    EXPECT_EQ(got.error_diff_max, want.error_diff_max);
    EXPECT_EQ(got.pose_diff_max, want.pose_diff_max);
    EXPECT_EQ(got.command_diff_rms, want.command_diff_rms);
    EXPECT_EQ(got.command_diff_max, want.command_diff_max);
    EXPECT_EQ(got.identical, want.identical);
    if (same_values && keep == 1.0) {
      EXPECT_TRUE(got.identical);
    }
  }
}

// Must show (issue 17, fidelity in bounded memory): the one-pass fidelity of a platform, fed its
// states and the host's vehicle motion interleaved as a recorder writes them (states up to 300
// late, one in 50 recorded twice with a different pose the second time, the host starting late),
// is exactly that of the definition: the states sorted by seq (the first recorded of a seq),
// each held with the newest motion published before it, CalcFeltMotion and CompareCues.
TEST(FidelityAnalyserTest, OnePassEqualsSortedDefinition) {
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::normal_distribution<double> step(0.0, 2e-4);
  FidelitySetup setup;
  setup.dt = 1e-3;
  setup.pilot_P = Eigen::Vector3d(0.2, 0.0, 0.9);
  for (int trial = 0; trial < 6; ++trial) {
    struct Item {
      double at;
      bool state;
      msg::PlatformState s;
      msg::VehicleMotion m;
      std::uint64_t publish_ns;
    };
    std::vector<Item> items;
    const int n = 3000 + static_cast<int>(rng() % 2000);
    Vector6d pose = Vector6d::Zero();
    pose[2] = 0.5;
    for (int k = 0; k < n; ++k) {
      for (int i = 0; i < 6; ++i) pose[i] += step(rng);
      Item it{};
      it.state = true;
      it.s.set_seq(static_cast<std::uint64_t>(k));
      Fill(it.s.mutable_pose(), pose);
      it.publish_ns = static_cast<std::uint64_t>(k) * 1000000 + rng() % 500000;
      it.at = k + 300.0 * unit(rng);
      items.push_back(it);
      if (rng() % 50 == 0) {  // recorded again, later, with another pose: the first counts
        Item again = it;
        Fill(again.s.mutable_pose(), pose + Vector6d::Constant(1e-3));
        again.at += 1.0 + 100.0 * unit(rng);
        items.push_back(again);
      }
      if (k % 10 == 0 && k >= 400) {  // the host at 100 Hz, from 0.4 s on
        Item m{};
        m.state = false;
        m.m.add_specific_force(std::sin(0.01 * k));
        m.m.add_specific_force(0.1 * unit(rng));
        m.m.add_specific_force(-9.80665 + 0.5 * std::cos(0.003 * k));
        for (int i = 0; i < 3; ++i) m.m.add_angular_velocity(0.05 * std::sin(0.002 * k + i));
        m.publish_ns = static_cast<std::uint64_t>(k) * 1000000 + 200000;
        m.at = k + 0.2 + 300.0 * unit(rng);
        items.push_back(m);
      }
    }
    std::stable_sort(items.begin(), items.end(),
                     [](const Item& x, const Item& y) { return x.at < y.at; });

    FidelityAnalyser one_pass(setup, /*window=*/1024);
    std::size_t most_held = 0;
    for (const Item& it : items) {
      if (it.state) {
        one_pass.AddState(it.s, it.publish_ns);
      } else {
        one_pass.AddVehicleMotion(it.m, it.publish_ns);
      }
      most_held = std::max(most_held, one_pass.held());
    }
    const FidelityRun got = one_pass.Finish();

    // The definition.
    std::map<std::uint64_t, const Item*> states;
    std::vector<const Item*> motion;
    for (const Item& it : items) {
      if (it.state) states.emplace(it.s.seq(), &it);
      if (!it.state) motion.push_back(&it);
    }
    std::vector<Vector6d> poses;
    std::vector<VehicleMotionSample> demanded;
    VehicleMotionSample held;
    held.specific_force = Eigen::Vector3d(0.0, 0.0, -setup.params.gravity);
    bool started = false;
    std::size_t next = 0;
    for (const auto& [seq, s] : states) {
      for (; next < motion.size() && motion[next]->publish_ns <= s->publish_ns; ++next) {
        held.specific_force = FixedVector<3>(motion[next]->m.specific_force());
        held.angular_velocity = FixedVector<3>(motion[next]->m.angular_velocity());
        started = true;
      }
      if (!started) continue;
      poses.push_back(FixedVector<6>(s->s.pose()));
      demanded.push_back(held);
    }
    const FidelityReport want =
        CompareCues(demanded, CalcFeltMotion(poses, setup.dt, setup.pilot_P, setup.params.gravity),
                    setup.dt, setup.params);

    SCOPED_TRACE("trial " + std::to_string(trial));
    ASSERT_TRUE(got.ok) << got.error;
    EXPECT_EQ(got.report.samples, want.samples);
    EXPECT_EQ(got.duration, static_cast<double>(poses.size()) * setup.dt);
    for (std::size_t k = 0; k < 6; ++k) {
      const FidelityAxis& x =
          k < 3 ? got.report.specific_force[k] : got.report.angular_velocity[k - 3];
      const FidelityAxis& y = k < 3 ? want.specific_force[k] : want.angular_velocity[k - 3];
      EXPECT_EQ(x.demanded_rms, y.demanded_rms) << k;
      EXPECT_EQ(x.felt_rms, y.felt_rms) << k;
      EXPECT_EQ(x.rms_error, y.rms_error) << k;
      EXPECT_EQ(x.correlation, y.correlation) << k;
      EXPECT_EQ(x.delay, y.delay) << k;
      EXPECT_EQ(x.best_correlation, y.best_correlation) << k;
      EXPECT_EQ(x.false_cue_samples, y.false_cue_samples) << k;
      EXPECT_EQ(x.false_cues, y.false_cues) << k;
    }
    EXPECT_LE(most_held, 1024u + 400u);  // the window of states and the motion ahead of them
  }

  // What cannot be compared says why.
  FidelityAnalyser no_host(setup);
  msg::PlatformState s;
  Fill(s.mutable_pose(), Vector6d::Zero());
  for (std::uint64_t k = 0; k < 10; ++k) {
    s.set_seq(k);
    no_host.AddState(s, k * 1000000);
  }
  EXPECT_EQ(no_host.Finish().error, "the recording needs platform states and vehicle motion");
  FidelityAnalyser short_pose(setup);
  msg::VehicleMotion m;
  short_pose.AddVehicleMotion(m, 0);
  for (std::uint64_t k = 0; k < 10; ++k) {
    s.set_seq(k);
    if (k == 5) s.mutable_pose()->RemoveLast();
    short_pose.AddState(s, k * 1000000 + 1);
  }
  EXPECT_EQ(short_pose.Finish().error, "platform state 5 does not hold a 6-value pose");
}

}  // namespace
}  // namespace stewart::telemetry
