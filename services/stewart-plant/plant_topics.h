#pragma once

// The plant node's DDS side: its topics (services/stewart-plant/plant_node.h lists them with
// their QoS), the tables that know the controllers and cueings by participant, and the
// translation between their samples and what the safety supervisor takes and gives. Every
// sample taken is for this platform or dropped; every one offered goes to the supervisor,
// which decides.

#include <cstdint>
#include <functional>
#include <optional>
#include <vector>

#include "common/config/stewart_config.h"
#include "common/dds/dds.h"
#include "common/dds/participant_ids.h"
#include "common/dds/telemetry.h"
#include "common/dds/topics.h"
#include "common/plant/plant_run_stats.h"
#include "common/plant/platform_plant.h"
#include "common/plant/safety_supervisor.h"
#include "common/service/service.h"
#include "services/stewart-plant/safety_events.h"

namespace stewart {

class PlantTopics {
 public:
  // on_command runs on Cyclone's receive thread when an actuator command arrives (it may run
  // as soon as this constructor has created the command reader).
  PlantTopics(const StewartConfig& config, PlantRunStats* stats, std::function<void()> on_command);

  // Offers every command taken to the supervisor at state k (now: s, monotonic); returns how
  // many it accepted.
  int TakeCommands(SafetySupervisor* supervisor, std::int64_t k, double now);
  // Hot standby: the controllers' statuses qualify them for ENGAGE.
  void TakeStatuses(SafetySupervisor* supervisor, std::int64_t k);
  // The cueing's references, for ride-through.
  void TakeReferences(SafetySupervisor* supervisor, std::int64_t k);
  // This period's request: the most urgent of those taken.
  ModeRequest TakeRequest();

  // PlatformState k: what was sensed and what drove the legs (controller: whose command).
  void PublishState(std::int64_t k, const SensedState& sensed, const Vector6d& applied,
                    AppliedSource source, const ModeMachineState& mode, WriterId controller);
  // PlatformMode on a change of mode or fault bits (force: in any case); a sample not written
  // is sent again at the next call.
  void PublishMode(const ModeMachineState& mode, bool force);
  // The supervisor's events as SafetyEvents (platform_time: s, at the current state).
  void DrainEvents(SafetySupervisor* supervisor, double platform_time) {
    events_.Drain(supervisor, platform_time);
  }

  // Waits (up to service.startup_timeout, or a stop) for the state's readers and the command
  // writers the run needs; started engaged, returns the controllers to bind (exactly 1 +
  // standby_controllers of them). nullopt: give up (the plant exits 3). Called before any
  // other thread takes commands (the command listener steps only in the lockstep loop).
  std::optional<std::vector<WriterId>> WaitForPeers(const StopSignal& stop);

  // Wakes a WaitForPeers (the stop signal's wake-up).
  void Wake() { node_.guard.Trigger(); }
  std::uint32_t MissedDeadlines() const { return command_reader_.MissedDeadlines(); }
  const dds::TelemetryPublisher& telemetry() const { return node_.telemetry; }
  std::uint64_t states_unwritten() const { return state_writer_.failed(); }
  const dds::ParticipantIds& controllers() const { return controller_ids_; }

 private:
  dds::Qos CommandReaderQos() const;

  const StewartConfig& config_;
  // The tables first: the events publisher and the readers' callbacks use them.
  dds::ParticipantIds controller_ids_;
  // The cueings, by participant like the controllers: a cueing re-discovered after its lease
  // expired (a network outage, a paused machine) comes back under a new DDS handle, and stays
  // the bound cueing.
  dds::ParticipantIds cueing_ids_;
  dds::NodeEndpoint node_;  // participant, topics, telemetry, guard, waitset
  dds::TelemetryWriter<stewart_msg_PlatformState> state_writer_;
  dds::Writer<stewart_msg_PlatformMode> mode_writer_;
  SafetyEventPublisher events_;
  dds::Reader<stewart_msg_ActuatorCommand> command_reader_;
  dds::Reader<stewart_msg_Reference> reference_reader_;
  dds::Reader<stewart_msg_ModeRequest> request_reader_;
  std::optional<dds::Reader<stewart_msg_ControllerStatus>> status_reader_;  // hot standby only
  std::uint64_t mode_seq_ = 0;
  std::optional<ModeMachineState> published_mode_;
};

}  // namespace stewart
