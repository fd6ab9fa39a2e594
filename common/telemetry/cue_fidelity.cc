#include "common/telemetry/cue_fidelity.h"

#include <string>
#include <utility>

namespace stewart::telemetry {

FidelityAnalyser::FidelityAnalyser(const FidelitySetup& setup, std::uint64_t window)
    : setup_(setup),
      window_(window),
      felt_(setup.dt, setup.pilot_P, setup.params.gravity,
            [this](const VehicleMotionSample& f) { Felt(f); }),
      comparer_(setup.dt, setup.params) {
  held_.specific_force = Eigen::Vector3d(0.0, 0.0, -setup.params.gravity);
}

void FidelityAnalyser::AddState(const msg::PlatformState& s, std::uint64_t publish_time_ns) {
  const std::uint64_t seq = s.seq();
  if (any_placed_ && seq <= placed_to_) return;  // late, repeated or from a restarted plant
  HeldState h;
  h.publish_time_ns = publish_time_ns;
  h.six_values = s.pose_size() == 6;
  if (h.six_values) {
    for (int i = 0; i < 6; ++i) h.pose[i] = s.pose(i);
  }
  states_.emplace(seq, h);  // the first recorded of a seq counts
  if (seq > newest_seq_) newest_seq_ = seq;
  while (!states_.empty() && newest_seq_ - states_.begin()->first >= window_) {
    const auto first = states_.begin();
    Place(first->first, first->second);
    states_.erase(first);
  }
}

void FidelityAnalyser::AddVehicleMotion(const msg::VehicleMotion& m,
                                        std::uint64_t publish_time_ns) {
  HeldMotion h;
  h.sample.specific_force = FixedVector<3>(m.specific_force());
  h.sample.angular_velocity = FixedVector<3>(m.angular_velocity());
  h.publish_time_ns = publish_time_ns;
  motion_.push_back(h);
  any_motion_ = true;
  if (motion_.size() > kMaxMotionHeld) {  // no state for a long time: the oldest is held
    held_ = motion_.front().sample;
    started_ = true;
    motion_.pop_front();
  }
}

void FidelityAnalyser::Place(std::uint64_t seq, const HeldState& s) {
  any_placed_ = true;
  placed_to_ = seq;
  ++distinct_states_;
  while (!motion_.empty() && motion_.front().publish_time_ns <= s.publish_time_ns) {
    held_ = motion_.front().sample;
    started_ = true;
    motion_.pop_front();
  }
  if (!started_ || !error_.empty()) return;  // compare from the host's first sample on
  if (!s.six_values) {
    error_ = "platform state " + std::to_string(seq) + " does not hold a 6-value pose";
    return;
  }
  demanded_.push_back(held_);
  felt_.Add(s.pose);
}

void FidelityAnalyser::Felt(const VehicleMotionSample& felt) {
  comparer_.Add(demanded_.front(), felt);
  demanded_.pop_front();
}

FidelityRun FidelityAnalyser::Finish() {
  for (const auto& [seq, s] : states_) Place(seq, s);
  states_.clear();
  FidelityRun run;
  if (distinct_states_ < 3 || !any_motion_) {
    run.error = "the recording needs platform states and vehicle motion";
    return run;
  }
  if (!error_.empty()) {
    run.error = error_;
    return run;
  }
  if (felt_.poses() < 3) {
    run.error = "fewer than three platform states after the first vehicle-motion sample";
    return run;
  }
  felt_.Finish();
  run.report = comparer_.Finish();
  run.duration = static_cast<double>(felt_.poses()) * setup_.dt;
  run.ok = true;
  return run;
}

FidelitySink::FidelitySink(SetupOf setup_of, long long only_platform)
    : setup_of_(std::move(setup_of)),
      platforms_(
          [this](std::uint32_t, const std::string& toml) {
            if (!setup_) setup_ = std::make_unique<FidelitySetup>(setup_of_(toml));
            return std::make_unique<FidelityAnalyser>(*setup_);
          },
          only_platform) {}

void FidelitySink::Metadata(const std::string& name,
                            const std::map<std::string, std::string>& entries) {
  platforms_.Metadata(name, entries);
}

void FidelitySink::State(const msg::PlatformState& s, const SampleTime& when) {
  if (FidelityAnalyser* a = platforms_.Of(s.platform_id())) {
    a->AddState(s, when.publish_time_ns);
  }
}

void FidelitySink::VehicleMotion(const msg::VehicleMotion& m, const SampleTime& when) {
  if (FidelityAnalyser* a = platforms_.Of(m.platform_id())) {
    a->AddVehicleMotion(m, when.publish_time_ns);
  }
}

std::map<std::uint32_t, FidelityRun> FidelitySink::Finish() {
  std::map<std::uint32_t, FidelityRun> out;
  for (const auto& [id, a] : platforms_.all()) out.emplace(id, a->Finish());
  return out;
}

}  // namespace stewart::telemetry
