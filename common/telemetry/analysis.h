#pragma once

// What a simulator engineer asks of a recording, computed from the decoded messages (no I/O):
// the tracking summary rebuilt exactly as the controller computes it (so a recording of a
// lockstep run gives stewart-sim's numbers), leg extremes, mode changes and faults, forward
// kinematics failures; one joined table per platform on its own clock; and the differences
// between two runs of the same input.

#include <cstdint>
#include <deque>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "common/math/types.h"
#include "common/sim/closed_loop.h"
#include "common/sim/tracking_metrics.h"
#include "common/telemetry/recording.h"

namespace stewart::telemetry {

struct ModeChange {
  double platform_time = 0.0;  // s, of the first state in the new mode or fault set
  int mode = 0;                // PlatformModeKind
  std::uint32_t fault_bits = 0;
};

struct PlatformAnalysis {
  std::uint32_t platform_id = 0;
  // The controller's tracking summary: its errors, sliding variables and commanded forces for
  // every state it answered with a command, over the window.
  ScenarioResult tracking;
  bool has_tracking = false;
  double window_start = 0.0, window_end = 0.0;  // s of platform time
  long long states = 0, commands = 0;
  long long states_without_command = 0;  // states no command answered
  double platform_time_start = 0.0, platform_time_end = 0.0;
  double peak_applied_force = 0.0;                    // N, max |applied leg force| in the states
  Vector6d peak_leg_force = Vector6d::Zero();         // N, per leg
  double leg_length_min = 0.0, leg_length_max = 0.0;  // m, sensed
  std::vector<ModeChange> mode_changes;
  std::uint32_t final_fault_bits = 0;
  long long fk_failures = 0;  // times the forward-kinematics fault bit was raised
  // Whose commands drove the legs (PlatformState.controller_guid, 32 hex digits): steps per
  // controller, and the hand-overs between them, in the order the states were recorded.
  std::map<std::string, long long> controller_steps;
  long long controller_handovers = 0;
};

// The analysis in one pass over a platform's samples in the order they were recorded, in
// bounded memory: states, controller statuses and commands are joined by state seq within
// `window` states of the newest (a sample that arrives further out of order than that is
// treated as missing, or as a repeat when its state has left the window). With an unbounded
// window it is AnalysePlatform exactly.
class PlatformAnalyser {
 public:
  static constexpr std::uint64_t kUnbounded = std::numeric_limits<std::uint64_t>::max();
  PlatformAnalyser(std::uint32_t platform_id, double window_start, double window_end,
                   std::uint64_t window = kUnbounded);
  void AddState(const msg::PlatformState& s);
  void AddStatus(const msg::ControllerStatus& s);
  void AddCommand(const msg::ActuatorCommand& c);
  PlatformAnalysis Finish();
  // Samples held now (states + statuses + commands waiting for their partners).
  std::size_t held() const { return states_.size() + statuses_.size() + commands_.size(); }

 private:
  struct State {
    double t = 0.0;
    Vector6d legs = Vector6d::Zero(), force = Vector6d::Zero();
    int mode = 0;
    std::uint32_t faults = 0;
    int fk_iterations = 0;
    double fk_residual = 0.0;
  };
  struct Status {
    Vector6d error = Vector6d::Zero(), sliding = Vector6d::Zero();
    bool saturated = false;
  };
  struct Command {
    std::uint64_t k = 0;
    Vector6d force = Vector6d::Zero();
  };
  void Advance(bool finishing);
  void Flush(std::uint64_t seq, const State& s);  // a state leaving the window, in seq order
  bool Old(std::uint64_t seq) const {
    return window_ != kUnbounded && newest_ >= window_ && seq < newest_ - window_;
  }

  PlatformAnalysis a_;
  TrackingMetrics metrics_;
  std::uint64_t window_;
  std::uint64_t newest_ = 0;      // the newest state seq seen
  std::uint64_t flushed_to_ = 0;  // states below this have left the window
  bool any_flushed_ = false;
  std::map<std::uint64_t, State> states_;
  std::map<std::uint64_t, Status> statuses_;  // by state_seq, the first
  std::deque<Command> commands_;              // in the order recorded, waiting for partners
  std::multiset<std::uint64_t> waiting_;      // their state seqs: what may not leave yet
  std::set<std::uint64_t> answered_;          // state seqs a command answered (in the window)
  bool first_ = true;
  int mode_ = -1;
  std::uint32_t faults_ = 0;
  std::string last_controller_;
};

// The analyses of a recording as its samples stream by (LoadRecording with this sink): one
// PlatformAnalyser per platform, made at the platform's first sample with the tracking window
// that window_of gives for the run's recorded config text (the stewart_run metadata, read
// before any sample; "" when the recording has none).
class AnalysisSink final : public SampleSink {
 public:
  using WindowOf = std::function<std::pair<double, double>(const std::string& config_toml)>;
  // only_platform >= 0: the other platforms are skipped.
  AnalysisSink(WindowOf window_of, long long only_platform,
               std::uint64_t join_window = std::uint64_t{1} << 16);
  void Metadata(const std::string& name,
                const std::map<std::string, std::string>& entries) override;
  void State(const msg::PlatformState& s, const SampleTime& when) override;
  void Status(const msg::ControllerStatus& s) override;
  void Command(const msg::ActuatorCommand& c) override;
  // By platform id.
  std::vector<PlatformAnalysis> Finish();
  std::size_t held() const;  // samples the analysers hold now

 private:
  PerPlatform<PlatformAnalyser> platforms_;
};

// window_end = +inf: to the end of the run.
PlatformAnalysis AnalysePlatform(std::uint32_t platform_id, const PlatformData& data,
                                 double window_start,
                                 double window_end = std::numeric_limits<double>::infinity());

// One row per platform state (distinct seq, in order), with what answered it.
struct JoinedRow {
  std::uint64_t seq = 0;
  double t = 0.0;  // platform time, s
  Vector6d pose = Vector6d::Zero(), pose_ref = Vector6d::Zero();
  Vector6d error = Vector6d::Zero(), sliding = Vector6d::Zero();
  Vector6d command = Vector6d::Zero();  // N, the controller's leg forces for this state
  Vector6d applied = Vector6d::Zero();  // N, the forces the plant applied to reach it
  Vector6d leg_length = Vector6d::Zero();
  bool has_reference = false, has_status = false, has_command = false;
  int mode = 0;
  std::uint32_t fault_bits = 0;
};
std::vector<JoinedRow> JoinByState(const PlatformData& data);

// JoinByState in one pass over the samples in the order they were recorded, in bounded
// memory: a row is given out, in seq order, once its state is `window` seqs older than the
// newest state (or at Finish); a part (reference, status, command) that comes later than that,
// or further than `window` ahead of the newest state, is missing from its row. Of the parts
// for one state seq the last recorded wins, as in JoinByState. A state older than the rows
// already given out starts over (a restarted plant counting from 0 again): the rows held go
// out first. With an unbounded window, fed every state, reference, status and command, Finish
// gives exactly JoinByState's rows (which is how JoinByState is made).
class StateJoiner {
 public:
  using RowOut = std::function<void(const JoinedRow&)>;
  explicit StateJoiner(RowOut out, std::uint64_t window = PlatformAnalyser::kUnbounded);
  void AddState(const msg::PlatformState& s);
  void AddReference(const msg::Reference& r);
  void AddStatus(const msg::ControllerStatus& s);
  void AddCommand(const msg::ActuatorCommand& c);
  void Finish();                                     // gives out every row still held
  std::size_t held() const { return rows_.size(); }  // rows waiting, with a state or not yet

 private:
  struct Pending {
    JoinedRow row;
    bool has_state = false;
  };
  Pending* PartOf(std::uint64_t state_seq);  // nullptr: out of the window
  void GiveOut(std::uint64_t below);         // the rows below this seq, in order
  RowOut out_;
  std::uint64_t window_;
  bool any_state_ = false;
  std::uint64_t newest_ = 0;        // the newest state seq seen
  std::uint64_t given_out_to_ = 0;  // rows below this seq have been given out
  std::map<std::uint64_t, Pending> rows_;
};

// StateJoiners per platform as the samples stream by (LoadRecording with this sink): rows out
// with their platform id. 1 << 16 states: beyond a restarted recorder's catch-up (10 s at
// 1 kHz), whose samples come again in the next file of the set.
class JoinSink final : public SampleSink {
 public:
  using RowOut = std::function<void(std::uint32_t platform_id, const JoinedRow&)>;
  explicit JoinSink(RowOut out, std::uint64_t window = std::uint64_t{1} << 16)
      : out_(std::move(out)), window_(window) {}
  void Metadata(const std::string&, const std::map<std::string, std::string>&) override {}
  void State(const msg::PlatformState& s, const SampleTime&) override {
    Of(s.platform_id()).AddState(s);
  }
  void Reference(const msg::Reference& r) override { Of(r.platform_id()).AddReference(r); }
  void Status(const msg::ControllerStatus& s) override { Of(s.platform_id()).AddStatus(s); }
  void Command(const msg::ActuatorCommand& c) override { Of(c.platform_id()).AddCommand(c); }
  void Finish();
  std::size_t held() const;

 private:
  StateJoiner& Of(std::uint32_t platform_id);
  RowOut out_;
  std::uint64_t window_;
  std::map<std::uint32_t, std::unique_ptr<StateJoiner>> joiners_;
};

// B against A, state by state (matched by platform time).
struct RunComparison {
  long long matched = 0, only_a = 0, only_b = 0;
  Vector6d error_diff_rms = Vector6d::Zero(), error_diff_max = Vector6d::Zero();
  Vector6d pose_diff_max = Vector6d::Zero();
  double command_diff_rms = 0.0, command_diff_max = 0.0;  // N, over legs and states
  bool identical = false;  // every matched row bit-identical and none unmatched
};
RunComparison CompareRuns(const PlatformData& a, const PlatformData& b);
// The same for two streams of rows in the order the joins give them out (StateJoiner): a
// merge on platform time, in constant memory. next_a / next_b give the next row, false at the
// end of their run. A row matches the other run's row of the same time; one the other run
// passed over is only in its own. (The times of a run increase; a run whose plant restarted,
// its time from 0 again, is matched in its order, not as a set.) CompareRuns is this.
RunComparison CompareRowStreams(const std::function<bool(JoinedRow*)>& next_a,
                                const std::function<bool(JoinedRow*)>& next_b);

}  // namespace stewart::telemetry
