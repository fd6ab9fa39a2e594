#pragma once

// The recorder's hand-written IDL -> protobuf translation of a PlatformState, as it was before
// the converter (common/dds/proto_convert.h): the reference idl_proto_test checks the
// converter against, and the baseline proto_convert_bench times it against.

#include <cstddef>
#include <cstdint>

#include "stewart.h"
#include "stewart.pb.h"

namespace stewart::testing {

template <typename Repeated, std::size_t N>
void HandWrittenCopyArray(const double (&a)[N], Repeated* out) {
  out->Reserve(static_cast<int>(N));
  for (std::size_t i = 0; i < N; ++i) out->Add(a[i]);
}

inline void HandWrittenToProto(const stewart_msg_PlatformState& s, msg::PlatformState* p) {
  p->set_platform_id(s.platform_id);
  p->set_seq(s.seq);
  p->set_stamp_ns(s.stamp_ns);
  p->set_platform_time(s.platform_time);
  HandWrittenCopyArray(s.pose, p->mutable_pose());
  HandWrittenCopyArray(s.pose_dot, p->mutable_pose_dot());
  HandWrittenCopyArray(s.leg_length, p->mutable_leg_length());
  HandWrittenCopyArray(s.leg_rate, p->mutable_leg_rate());
  HandWrittenCopyArray(s.leg_force, p->mutable_leg_force());
  p->set_fk_iterations(s.fk_iterations);
  p->set_fk_residual(s.fk_residual);
  p->set_mode(static_cast<msg::PlatformModeKind>(s.mode));
  p->set_fault_bits(s.fault_bits);
  p->set_force_source(static_cast<msg::ForceSourceKind>(s.force_source));
  for (std::uint64_t h : s.controller_guid) p->add_controller_guid(h);
}

}  // namespace stewart::testing
