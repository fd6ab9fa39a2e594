#pragma once

// IDL samples -> protobuf messages of idl/stewart.proto, field by field (the recorder's
// translator; tests/unit/idl_proto_test.cc keeps the two schemas in step).

#include "stewart.h"
#include "stewart.pb.h"

namespace stewart {

template <typename Repeated, std::size_t N>
void CopyArray(const double (&a)[N], Repeated* out) {
  out->Reserve(static_cast<int>(N));
  for (std::size_t i = 0; i < N; ++i) out->Add(a[i]);
}

inline void ToProto(const stewart_msg_PoseDemand& s, msg::PoseDemand* p) {
  p->set_platform_id(s.platform_id);
  p->set_seq(s.seq);
  p->set_stamp_ns(s.stamp_ns);
  CopyArray(s.pose, p->mutable_pose());
  p->set_has_rates(s.has_rates);
  CopyArray(s.pose_dot, p->mutable_pose_dot());
  CopyArray(s.pose_ddot, p->mutable_pose_ddot());
  p->set_platform_time(s.platform_time);
}

inline void ToProto(const stewart_msg_VehicleMotion& s, msg::VehicleMotion* p) {
  p->set_platform_id(s.platform_id);
  p->set_seq(s.seq);
  p->set_stamp_ns(s.stamp_ns);
  CopyArray(s.specific_force, p->mutable_specific_force());
  CopyArray(s.angular_velocity, p->mutable_angular_velocity());
  CopyArray(s.attitude, p->mutable_attitude());
  p->set_platform_time(s.platform_time);
}

inline void ToProto(const stewart_msg_Reference& s, msg::Reference* p) {
  p->set_platform_id(s.platform_id);
  p->set_seq(s.seq);
  p->set_stamp_ns(s.stamp_ns);
  p->set_state_seq(s.state_seq);
  p->set_platform_time(s.platform_time);
  CopyArray(s.pose, p->mutable_pose());
  CopyArray(s.pose_dot, p->mutable_pose_dot());
  CopyArray(s.pose_ddot, p->mutable_pose_ddot());
  p->set_demand_seq(s.demand_seq);
}

inline void ToProto(const stewart_msg_PlatformState& s, msg::PlatformState* p) {
  p->set_platform_id(s.platform_id);
  p->set_seq(s.seq);
  p->set_stamp_ns(s.stamp_ns);
  p->set_platform_time(s.platform_time);
  CopyArray(s.pose, p->mutable_pose());
  CopyArray(s.pose_dot, p->mutable_pose_dot());
  CopyArray(s.leg_length, p->mutable_leg_length());
  CopyArray(s.leg_rate, p->mutable_leg_rate());
  CopyArray(s.leg_force, p->mutable_leg_force());
  p->set_fk_iterations(s.fk_iterations);
  p->set_fk_residual(s.fk_residual);
  p->set_mode(static_cast<msg::PlatformModeKind>(s.mode));
  p->set_fault_bits(s.fault_bits);
  p->set_force_source(static_cast<msg::ForceSourceKind>(s.force_source));
  for (uint64_t h : s.controller_guid) p->add_controller_guid(h);
}

inline void ToProto(const stewart_msg_SafetyEvent& s, msg::SafetyEvent* p) {
  p->set_platform_id(s.platform_id);
  p->set_seq(s.seq);
  p->set_stamp_ns(s.stamp_ns);
  p->set_platform_time(s.platform_time);
  p->set_kind(static_cast<msg::SafetyEventKind>(s.kind));
  p->set_reason(s.reason);
  p->clear_writer_guid();
  for (uint64_t g : s.writer_guid) p->add_writer_guid(g);
  p->set_state_seq(s.state_seq);
  p->set_count(s.count);
}

inline void ToProto(const stewart_msg_ActuatorCommand& s, msg::ActuatorCommand* p) {
  p->set_platform_id(s.platform_id);
  p->set_seq(s.seq);
  p->set_stamp_ns(s.stamp_ns);
  p->set_state_seq(s.state_seq);
  CopyArray(s.leg_force, p->mutable_leg_force());
}

inline void ToProto(const stewart_msg_ControllerStatus& s, msg::ControllerStatus* p) {
  p->set_platform_id(s.platform_id);
  p->set_seq(s.seq);
  p->set_stamp_ns(s.stamp_ns);
  p->set_state_seq(s.state_seq);
  p->set_platform_time(s.platform_time);
  CopyArray(s.error, p->mutable_error());
  CopyArray(s.sliding, p->mutable_sliding());
  p->set_saturated_mask(s.saturated_mask);
  p->set_status(static_cast<msg::ControllerStatusKind>(s.status));
}

inline void ToProto(const stewart_msg_ModeRequest& s, msg::ModeRequest* p) {
  p->set_platform_id(s.platform_id);
  p->set_seq(s.seq);
  p->set_stamp_ns(s.stamp_ns);
  p->set_request(static_cast<msg::ModeRequestKind>(s.request));
}

inline void ToProto(const stewart_msg_PlatformMode& s, msg::PlatformMode* p) {
  p->set_platform_id(s.platform_id);
  p->set_seq(s.seq);
  p->set_stamp_ns(s.stamp_ns);
  p->set_mode(static_cast<msg::PlatformModeKind>(s.mode));
  p->set_fault_bits(s.fault_bits);
}

}  // namespace stewart
