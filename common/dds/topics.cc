#include "common/dds/topics.h"

#include <algorithm>

namespace stewart::dds {

Qos TopicQos(const std::string& topic, Role role, std::chrono::nanoseconds command_deadline) {
  using std::chrono::seconds;
  Qos q;
  q.Reliable();
  const bool control_loop =
      topic == kReferenceTopic || topic == kPlatformStateTopic || topic == kActuatorCommandTopic;
  if (topic == kPlatformModeTopic) {
    q.TransientLocal().KeepLast(1);
    if (role == Role::kRecorder) q.KeepAll();
    return q;
  }
  q.Volatile();
  switch (role) {
    case Role::kWriter:
      // The control loop's outputs keep 16: their readers act on the newest sample, and the
      // recorder takes them from the telemetry batches (common/dds/telemetry.h), not from
      // here (a deeper history only costs the loop: 3000 took 40 % of the lockstep rate).
      // The inputs from hosts keep 1000, so that a recorder starved of CPU for up to a
      // second at 1 kHz can still have every sample repaired (a reliable keep-last writer
      // drops what it overwrites); mode requests 16.
      q.KeepLast(control_loop || topic == kControllerStatusTopic || topic == kModeRequestTopic ||
                         topic == kSafetyEventTopic
                     ? 16
                     : 1000);
      break;
    case Role::kControl:
      // References come a step ahead (the cueing answers state k with step k + 1's), so the
      // controller keeps the last few and picks the one for its state by state_seq.
      q.KeepLast(topic == kModeRequestTopic || topic == kActuatorCommandTopic ? 16
                 : topic == kReferenceTopic                                   ? 4
                                                                              : 1);
      break;
    case Role::kRecorder:
      q.KeepAll();
      break;
  }
  if (control_loop) q.AutomaticLiveliness(kLoopLivelinessLease);
  if (topic == kActuatorCommandTopic && role != Role::kRecorder) q.Deadline(command_deadline);
  return q;
}

Qos HostWriterQos(const std::string& topic, int32_t history_depth) {
  Qos q = TopicQos(topic, Role::kWriter);
  q.TransientLocal(std::max(history_depth, 1));
  return q;
}

Topics::Topics(const Participant& p)
    : pose_demand(p, &stewart_msg_PoseDemand_desc, kPoseDemandTopic),
      vehicle_motion(p, &stewart_msg_VehicleMotion_desc, kVehicleMotionTopic),
      reference(p, &stewart_msg_Reference_desc, kReferenceTopic),
      platform_state(p, &stewart_msg_PlatformState_desc, kPlatformStateTopic),
      actuator_command(p, &stewart_msg_ActuatorCommand_desc, kActuatorCommandTopic),
      controller_status(p, &stewart_msg_ControllerStatus_desc, kControllerStatusTopic),
      mode_request(p, &stewart_msg_ModeRequest_desc, kModeRequestTopic),
      platform_mode(p, &stewart_msg_PlatformMode_desc, kPlatformModeTopic),
      safety_event(p, &stewart_msg_SafetyEvent_desc, kSafetyEventTopic),
      reference_telemetry(p, &stewart_msg_ReferenceBatch_desc,
                          std::string(kReferenceTopic) + kTelemetrySuffix),
      platform_state_telemetry(p, &stewart_msg_PlatformStateBatch_desc,
                               std::string(kPlatformStateTopic) + kTelemetrySuffix),
      actuator_command_telemetry(p, &stewart_msg_ActuatorCommandBatch_desc,
                                 std::string(kActuatorCommandTopic) + kTelemetrySuffix),
      controller_status_telemetry(p, &stewart_msg_ControllerStatusBatch_desc,
                                  std::string(kControllerStatusTopic) + kTelemetrySuffix) {}

}  // namespace stewart::dds
