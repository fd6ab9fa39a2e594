#pragma once

// The service's topics and their QoS (docs/service.md explains each choice).
// clang-format off
//   topic                      writer -> readers      durability       deadline / liveliness
//   stewart_pose_demand        host -> cueing         volatile (*)     -
//   stewart_vehicle_motion     host -> cueing         volatile (*)     -
//   stewart_reference          cueing -> controller   volatile         automatic, lease 1 s
//   stewart_platform_state     plant -> all           volatile         automatic, lease 1 s
//   stewart_actuator_cmd       controller -> plant    volatile         deadline = command_deadline,
//                                                                       automatic, lease 1 s
//   stewart_controller_status  controller -> all      volatile         -
//   stewart_mode_request       host/operator -> all   volatile (*)     -
//   stewart_platform_mode      plant -> all           transient local  -
//   stewart_safety_event       plant -> all           volatile         -
// clang-format on
// (*) Read volatile by the services. The project's own hosts write them transient-local
// (HostWriterQos) for the recorder's history reader only: a restarted recorder is sent what
// it missed; a volatile reader (the cueing, the plant) is never sent a history.
// All reliable. Writers of the loop topics keep 16 (the recorder reads their telemetry
// batches), host inputs 1000. Readers that act on data keep only the newest sample per
// platform (the plant's command reader 16: every writer's samples are offered to the safety
// supervisor, so a flood from a foreign writer cannot push the bound controller's answer out
// unseen), and the control code also refuses data older than a configured age. Mode requests are
// volatile: a platform that starts late must not engage on a stale request (hosts repeat a request
// until the published mode shows it taken). The platform mode is transient-local so late joiners
// learn it.

#include <chrono>
#include <string>

#include "common/dds/dds.h"
#include "stewart.h"

namespace stewart::dds {

inline constexpr const char* kPoseDemandTopic = "stewart_pose_demand";
inline constexpr const char* kVehicleMotionTopic = "stewart_vehicle_motion";
inline constexpr const char* kReferenceTopic = "stewart_reference";
inline constexpr const char* kPlatformStateTopic = "stewart_platform_state";
inline constexpr const char* kActuatorCommandTopic = "stewart_actuator_cmd";
inline constexpr const char* kControllerStatusTopic = "stewart_controller_status";
inline constexpr const char* kModeRequestTopic = "stewart_mode_request";
inline constexpr const char* kPlatformModeTopic = "stewart_platform_mode";
inline constexpr const char* kSafetyEventTopic = "stewart_safety_event";
// Appended to a topic's name for its telemetry batches.
inline constexpr const char* kTelemetrySuffix = "_telemetry";
// The loop topics' AUTOMATIC liveliness lease.
inline constexpr std::chrono::seconds kLoopLivelinessLease{1};

enum class Role {
  kWriter,    // publishes the topic
  kControl,   // acts on the newest sample only
  kRecorder,  // must see every sample
};

// QoS for `topic` in `role`. command_deadline applies to the actuator-command topic.
Qos TopicQos(const std::string& topic, Role role,
             std::chrono::nanoseconds command_deadline = std::chrono::milliseconds(20));

// A host's writer of its inputs (pose demands, vehicle motion, mode requests): TopicQos's
// writer QoS, transient-local with the last `history_depth` samples kept for a recorder that
// joins late (HostHistoryDepth in common/config sizes it to recorder.catch_up seconds). The
// cueing and the plant read these topics volatile, so no stale demand or request is ever
// replayed to them.
Qos HostWriterQos(const std::string& topic, int32_t history_depth);

// Every topic of the service, created on one participant.
struct Topics {
  explicit Topics(const Participant& participant);
  Topic pose_demand;
  Topic vehicle_motion;
  Topic reference;
  Topic platform_state;
  Topic actuator_command;
  Topic controller_status;
  Topic mode_request;
  Topic platform_mode;
  Topic safety_event;
  // Telemetry batches of the four high-rate outputs (common/dds/telemetry.h), named
  // "<topic>_telemetry".
  Topic reference_telemetry;
  Topic platform_state_telemetry;
  Topic actuator_command_telemetry;
  Topic controller_status_telemetry;
};

}  // namespace stewart::dds
