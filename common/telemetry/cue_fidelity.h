#pragma once

// The cueing fidelity of a recorded run (common/cueing/fidelity.h's measures): the aircraft's
// motion is the recorded VehicleMotion stream; what the pilot felt comes from the recorded
// platform states (the pose the plant sensed, forward kinematics of its legs), at the pilot
// position of the recorded config. In one pass over the samples in the order recorded, in
// memory bounded by a window of states and the delays searched, so a recording of any length.

#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <string>

#include <Eigen/Core>

#include "common/cueing/fidelity.h"
#include "common/telemetry/recording.h"

namespace stewart::telemetry {

struct FidelityRun {
  FidelityReport report;
  double duration = 0.0;  // s of platform time compared
  bool ok = false;
  std::string error;
};

// What the comparison needs from the recorded config.
struct FidelitySetup {
  double dt = 0.001;                                  // s, the platform period
  Eigen::Vector3d pilot_P = Eigen::Vector3d::Zero();  // m, in the platform frame
  FidelityParams params;
};

// One platform. States are taken in seq order: a state is placed once it is `window` seqs
// older than the newest (or at Finish); of a repeated seq the first recorded counts, and a state
// older than those placed (late, or a restarted plant counting from 0 again) is not compared.
// Each placed state is compared with the newest VehicleMotion published before it (the cueing's
// hold; publish times are the writers' wall clocks: one host, or hosts with synchronised
// clocks), from the host's first sample on.
class FidelityAnalyser {
 public:
  explicit FidelityAnalyser(const FidelitySetup& setup,
                            std::uint64_t window = std::uint64_t{1} << 16);
  FidelityAnalyser(const FidelityAnalyser&) = delete;  // its felt-motion stream calls back
  FidelityAnalyser& operator=(const FidelityAnalyser&) = delete;
  void AddState(const msg::PlatformState& s, std::uint64_t publish_time_ns);
  void AddVehicleMotion(const msg::VehicleMotion& m, std::uint64_t publish_time_ns);
  FidelityRun Finish();
  std::size_t held() const { return states_.size() + motion_.size(); }

 private:
  struct HeldState {
    Vector6d pose = Vector6d::Zero();
    std::uint64_t publish_time_ns = 0;
    bool six_values = false;
  };
  struct HeldMotion {
    VehicleMotionSample sample;
    std::uint64_t publish_time_ns = 0;
  };
  // The held motion samples beyond which the oldest is taken as held for what follows.
  static constexpr std::size_t kMaxMotionHeld = std::size_t{1} << 20;
  void Place(std::uint64_t seq, const HeldState& s);
  void Felt(const VehicleMotionSample& felt);

  FidelitySetup setup_;
  std::uint64_t window_;
  std::map<std::uint64_t, HeldState> states_;  // not yet placed, by seq
  std::deque<HeldMotion> motion_;              // recorded, not yet held for a placed state
  std::uint64_t newest_seq_ = 0, placed_to_ = 0;
  bool any_placed_ = false, any_motion_ = false, started_ = false;
  long long distinct_states_ = 0;
  VehicleMotionSample held_;                  // level flight before the first sample
  std::deque<VehicleMotionSample> demanded_;  // for the poses whose felt motion is to come
  FeltMotionStream felt_;
  CueComparer comparer_;
  std::string error_;
};

// Every platform of a recording (or one), as a SampleSink; the setup comes from the run's
// config text (the stewart_run metadata, "" without one), which comes before any sample.
class FidelitySink final : public SampleSink {
 public:
  using SetupOf = std::function<FidelitySetup(const std::string& config_toml)>;
  FidelitySink(SetupOf setup_of, long long only_platform);
  FidelitySink(const FidelitySink&) = delete;  // its analysers' maker refers to it
  FidelitySink& operator=(const FidelitySink&) = delete;
  void Metadata(const std::string& name,
                const std::map<std::string, std::string>& entries) override;
  void State(const msg::PlatformState& s, const SampleTime& when) override;
  void VehicleMotion(const msg::VehicleMotion& m, const SampleTime& when) override;
  void Status(const msg::ControllerStatus&) override {}
  void Command(const msg::ActuatorCommand&) override {}
  // By platform id: those with a state or a vehicle-motion sample.
  std::map<std::uint32_t, FidelityRun> Finish();

 private:
  SetupOf setup_of_;
  std::unique_ptr<FidelitySetup> setup_;  // made once, for the first platform
  PerPlatform<FidelityAnalyser> platforms_;
};

}  // namespace stewart::telemetry
