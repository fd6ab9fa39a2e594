#include "common/telemetry/analysis.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

#include "common/sim/tracking_metrics.h"

namespace stewart::telemetry {
namespace {

template <typename Repeated>
Vector6d Six(const Repeated& r) {
  return FixedVector<6>(r);
}

constexpr std::uint32_t kFaultForwardKinematics = 4;  // FAULT_* bit of the IDL

}  // namespace

PlatformAnalyser::PlatformAnalyser(std::uint32_t platform_id, double window_start,
                                   double window_end, std::uint64_t window)
    : metrics_(window_start), window_(window) {
  a_.platform_id = platform_id;
  a_.window_start = window_start;
  a_.window_end = window_end;
}

void PlatformAnalyser::AddState(const msg::PlatformState& s) {
  if (s.force_source() == msg::FORCE_CONTROLLER && s.controller_guid_size() == 2) {
    char g[33];
    std::snprintf(g, sizeof g, "%016llx%016llx",
                  static_cast<unsigned long long>(s.controller_guid(0)),
                  static_cast<unsigned long long>(s.controller_guid(1)));
    ++a_.controller_steps[g];
    if (!last_controller_.empty() && last_controller_ != g) ++a_.controller_handovers;
    last_controller_ = g;
  }
  const std::uint64_t seq = s.seq();
  // Each distinct seq once, the first recorded (lockstep re-publishes repeat a state).
  if ((any_flushed_ && seq < flushed_to_) || states_.count(seq)) return;
  State& st = states_[seq];
  st.t = s.platform_time();
  st.legs = Six(s.leg_length());
  st.force = Six(s.leg_force());
  st.mode = s.mode();
  st.faults = s.fault_bits();
  st.fk_iterations = static_cast<int>(s.fk_iterations());
  st.fk_residual = s.fk_residual();
  newest_ = std::max(newest_, seq);
  Advance(false);
}

void PlatformAnalyser::AddStatus(const msg::ControllerStatus& s) {
  const std::uint64_t k = s.state_seq();
  if (Old(k) || statuses_.count(k)) return;
  Status& st = statuses_[k];
  st.error = Six(s.error());
  st.sliding = Six(s.sliding());
  st.saturated = s.saturated_mask() != 0;
  Advance(false);
}

void PlatformAnalyser::AddCommand(const msg::ActuatorCommand& c) {
  const std::uint64_t k = c.state_seq();
  if (Old(k) || !answered_.insert(k).second) return;  // a repeated answer
  ++a_.commands;
  commands_.push_back({k, Six(c.leg_force())});
  waiting_.insert(k);
  Advance(false);
}

// Tracking, exactly as the controller accumulates it: per answered state, in the order the
// answers were recorded; then the states that left the window, in seq order.
void PlatformAnalyser::Advance(bool finishing) {
  while (!commands_.empty()) {
    const Command& c = commands_.front();
    const auto st = statuses_.find(c.k);
    const auto state = states_.find(c.k);
    const bool ready = st != statuses_.end() && state != states_.end();
    if (!ready && !finishing && !Old(c.k)) break;  // its partners may still come
    if (ready && state->second.t <= a_.window_end) {
      const State& s = state->second;
      metrics_.Add(s.t, st->second.error, st->second.sliding, c.force, s.legs,
                   st->second.saturated);
      a_.tracking.fk_max_iterations = std::max(a_.tracking.fk_max_iterations, s.fk_iterations);
      a_.tracking.fk_max_residual = std::max(a_.tracking.fk_max_residual, s.fk_residual);
      a_.has_tracking = true;
    }
    waiting_.erase(waiting_.find(c.k));
    commands_.pop_front();
  }
  // What no waiting command can need any more leaves the window.
  const bool all = finishing;
  const std::uint64_t needed = waiting_.empty() ? UINT64_MAX : *waiting_.begin();
  while (!states_.empty() &&
         (all || (Old(states_.begin()->first) && states_.begin()->first < needed))) {
    Flush(states_.begin()->first, states_.begin()->second);
    states_.erase(states_.begin());
  }
  while (!statuses_.empty() &&
         (all || (Old(statuses_.begin()->first) && statuses_.begin()->first < needed))) {
    statuses_.erase(statuses_.begin());
  }
  while (!answered_.empty() && !all && window_ != kUnbounded &&
         *answered_.begin() + 2 * window_ < newest_) {
    answered_.erase(answered_.begin());
  }
}

void PlatformAnalyser::Flush(std::uint64_t seq, const State& s) {
  ++a_.states;
  if (first_) {
    a_.platform_time_start = s.t;
    a_.leg_length_min = s.legs.minCoeff();
    a_.leg_length_max = s.legs.maxCoeff();
  }
  a_.platform_time_end = s.t;
  a_.leg_length_min = std::min(a_.leg_length_min, s.legs.minCoeff());
  a_.leg_length_max = std::max(a_.leg_length_max, s.legs.maxCoeff());
  a_.peak_leg_force = a_.peak_leg_force.cwiseMax(s.force.cwiseAbs());
  if (first_ || s.mode != mode_ || s.faults != faults_) {
    if ((s.faults & kFaultForwardKinematics) && !(faults_ & kFaultForwardKinematics)) {
      ++a_.fk_failures;
    }
    a_.mode_changes.push_back({s.t, s.mode, s.faults});
    mode_ = s.mode;
    faults_ = s.faults;
  }
  first_ = false;
  if (!answered_.count(seq)) ++a_.states_without_command;
  flushed_to_ = seq + 1;
  any_flushed_ = true;
}

PlatformAnalysis PlatformAnalyser::Finish() {
  Advance(true);
  a_.final_fault_bits = faults_;
  a_.peak_applied_force = a_.peak_leg_force.maxCoeff();
  a_.tracking.summary = metrics_.Summary();
  return a_;
}

AnalysisSink::AnalysisSink(WindowOf window_of, long long only_platform, std::uint64_t join_window)
    : platforms_(
          [window_of = std::move(window_of), join_window](std::uint32_t id,
                                                          const std::string& toml) {
            const auto [start, end] = window_of(toml);
            return std::make_unique<PlatformAnalyser>(id, start, end, join_window);
          },
          only_platform) {}

void AnalysisSink::Metadata(const std::string& name,
                            const std::map<std::string, std::string>& entries) {
  platforms_.Metadata(name, entries);
}

void AnalysisSink::State(const msg::PlatformState& s, const SampleTime&) {
  if (PlatformAnalyser* a = platforms_.Of(s.platform_id())) a->AddState(s);
}
void AnalysisSink::Status(const msg::ControllerStatus& s) {
  if (PlatformAnalyser* a = platforms_.Of(s.platform_id())) a->AddStatus(s);
}
void AnalysisSink::Command(const msg::ActuatorCommand& c) {
  if (PlatformAnalyser* a = platforms_.Of(c.platform_id())) a->AddCommand(c);
}

std::vector<PlatformAnalysis> AnalysisSink::Finish() {
  std::vector<PlatformAnalysis> out;
  for (const auto& [id, a] : platforms_.all()) out.push_back(a->Finish());
  return out;
}

std::size_t AnalysisSink::held() const {
  std::size_t n = 0;
  for (const auto& [id, a] : platforms_.all()) n += a->held();
  return n;
}

PlatformAnalysis AnalysePlatform(std::uint32_t platform_id, const PlatformData& data,
                                 double window_start, double window_end) {
  PlatformAnalyser analyser(platform_id, window_start, window_end);
  for (const auto& s : data.states) analyser.AddState(s.msg);
  for (const auto& s : data.statuses) analyser.AddStatus(s.msg);
  for (const auto& c : data.commands) analyser.AddCommand(c.msg);
  return analyser.Finish();
}

std::vector<JoinedRow> JoinByState(const PlatformData& data) {
  std::vector<JoinedRow> out;
  StateJoiner joiner([&](const JoinedRow& r) { out.push_back(r); });
  for (const auto& s : data.states) joiner.AddState(s.msg);
  for (const auto& x : data.references) joiner.AddReference(x.msg);
  for (const auto& x : data.statuses) joiner.AddStatus(x.msg);
  for (const auto& x : data.commands) joiner.AddCommand(x.msg);
  joiner.Finish();
  return out;
}

StateJoiner::StateJoiner(RowOut out, std::uint64_t window)
    : out_(std::move(out)), window_(window) {}

StateJoiner::Pending* StateJoiner::PartOf(std::uint64_t state_seq) {
  if (state_seq < given_out_to_) return nullptr;  // its row has gone
  if (window_ != PlatformAnalyser::kUnbounded) {
    // Not further ahead than the window: a part with a wild seq would otherwise be held
    // until the states reached it.
    if (any_state_ ? state_seq > newest_ && state_seq - newest_ > window_
                   : rows_.size() >= window_ && rows_.find(state_seq) == rows_.end()) {
      return nullptr;
    }
  }
  return &rows_[state_seq];
}

void StateJoiner::GiveOut(std::uint64_t below) {
  while (!rows_.empty() && rows_.begin()->first < below) {
    if (rows_.begin()->second.has_state) out_(rows_.begin()->second.row);
    rows_.erase(rows_.begin());
  }
  given_out_to_ = std::max(given_out_to_, below);
}

void StateJoiner::AddState(const msg::PlatformState& s) {
  if (s.seq() < given_out_to_) {  // a plant counting again from the start
    GiveOut(PlatformAnalyser::kUnbounded);
    given_out_to_ = 0;
    any_state_ = false;
    newest_ = 0;
  }
  Pending* p = PartOf(s.seq());
  if (p == nullptr) return;
  p->has_state = true;
  JoinedRow& r = p->row;
  r.seq = s.seq();
  r.t = s.platform_time();
  r.pose = Six(s.pose());
  r.applied = Six(s.leg_force());
  r.leg_length = Six(s.leg_length());
  r.mode = s.mode();
  r.fault_bits = s.fault_bits();
  newest_ = any_state_ ? std::max(newest_, s.seq()) : s.seq();
  any_state_ = true;
  if (window_ != PlatformAnalyser::kUnbounded && newest_ > window_) GiveOut(newest_ - window_);
}

void StateJoiner::AddReference(const msg::Reference& x) {
  if (Pending* p = PartOf(x.state_seq())) {
    p->row.pose_ref = Six(x.pose());
    p->row.has_reference = true;
  }
}

void StateJoiner::AddStatus(const msg::ControllerStatus& x) {
  if (Pending* p = PartOf(x.state_seq())) {
    p->row.error = Six(x.error());
    p->row.sliding = Six(x.sliding());
    p->row.has_status = true;
  }
}

void StateJoiner::AddCommand(const msg::ActuatorCommand& x) {
  if (Pending* p = PartOf(x.state_seq())) {
    p->row.command = Six(x.leg_force());
    p->row.has_command = true;
  }
}

void StateJoiner::Finish() { GiveOut(PlatformAnalyser::kUnbounded); }

StateJoiner& JoinSink::Of(std::uint32_t platform_id) {
  auto& j = joiners_[platform_id];
  if (!j) {
    j = std::make_unique<StateJoiner>(
        [this, platform_id](const JoinedRow& r) { out_(platform_id, r); }, window_);
  }
  return *j;
}

void JoinSink::Finish() {
  for (auto& [id, j] : joiners_) j->Finish();
}

std::size_t JoinSink::held() const {
  std::size_t n = 0;
  for (const auto& [id, j] : joiners_) n += j->held();
  return n;
}

RunComparison CompareRuns(const PlatformData& a, const PlatformData& b) {
  const std::vector<JoinedRow> ra = JoinByState(a), rb = JoinByState(b);
  auto from = [](const std::vector<JoinedRow>& rows) {
    return [&rows, i = std::size_t{0}](JoinedRow* r) mutable {
      if (i == rows.size()) return false;
      *r = rows[i++];
      return true;
    };
  };
  return CompareRowStreams(from(ra), from(rb));
}

RunComparison CompareRowStreams(const std::function<bool(JoinedRow*)>& next_a,
                                const std::function<bool(JoinedRow*)>& next_b) {
  RunComparison c;
  Vector6d sum_sq = Vector6d::Zero();
  double force_sq = 0.0;
  bool identical = true;
  JoinedRow x, y;
  bool have_x = next_a(&x), have_y = next_b(&y);
  while (have_x && have_y) {
    if (x.t < y.t) {
      ++c.only_a;
      have_x = next_a(&x);
      continue;
    }
    if (!(x.t == y.t)) {  // y earlier (or a time that is no number)
      ++c.only_b;
      have_y = next_b(&y);
      continue;
    }
    ++c.matched;
    const Vector6d de = (y.error - x.error).cwiseAbs();
    sum_sq += de.cwiseProduct(de);
    c.error_diff_max = c.error_diff_max.cwiseMax(de);
    c.pose_diff_max = c.pose_diff_max.cwiseMax((y.pose - x.pose).cwiseAbs());
    const Vector6d df = (y.command - x.command).cwiseAbs();
    force_sq += df.squaredNorm();
    c.command_diff_max = std::max(c.command_diff_max, df.maxCoeff());
    identical = identical && x.error == y.error && x.pose == y.pose && x.command == y.command &&
                x.has_command == y.has_command && x.mode == y.mode;
    have_x = next_a(&x);
    have_y = next_b(&y);
  }
  for (; have_x; have_x = next_a(&x)) ++c.only_a;
  for (; have_y; have_y = next_b(&y)) ++c.only_b;
  if (c.matched > 0) {
    const auto n = static_cast<double>(c.matched);
    c.error_diff_rms = (sum_sq / n).cwiseSqrt();
    c.command_diff_rms = std::sqrt(force_sq / (6.0 * n));
  }
  c.identical = identical && c.matched > 0 && c.only_a == 0 && c.only_b == 0;
  return c;
}

}  // namespace stewart::telemetry
