#pragma once

// IDL samples <-> their protobuf mirrors (idl/stewart.idl, idl/stewart.proto) with no field
// list kept by hand: the IDL side is read from the member layout in Cyclone's generated topic
// descriptor (its m_ops: one DDS_OP_ADR per member with its type code, offset, array length or
// sequence bound, in declaration order), the protobuf side through reflection, and the i-th
// IDL member is the i-th protobuf field (tests/unit/idl_proto_test.cc keeps the schemas in that
// order, names and types). A converter checks the two types against each other once, when it
// is made, and throws std::logic_error naming the type and the field where they disagree; a
// conversion then walks the precomputed plan with no name lookups.
//
// Mapping (IDL member -> protobuf field):
//   int8, int16, int32 -> int32;  uint8/octet, uint16, uint32 -> uint32;  int64 -> int64;
//   uint64 -> uint64;  float -> float;  double -> double;  boolean -> bool;
//   enum (values numbered 0..max, any @bit_bound) -> enum of the same values;
//   struct -> message;  T a[N], sequence<T>, sequence<T, N> -> repeated T.
// Strings, unions, bitmasks, optional, external and mutable (PLC) members and inheritance are
// not supported: making a converter for such a type throws std::logic_error.
//
// IDL -> protobuf overwrites every field (repeated fields are cleared and refilled; cleared
// elements and capacity are reused, so a message converted into again allocates no more once
// its repeated fields have grown). Values are copied bit for bit (-0.0 and NaN payloads
// survive); an IDL enum value over its maximum, which Cyclone never delivers, is copied as is
// (proto3 enums are open). A sequence whose _length exceeds its bound, or that has elements and
// no buffer, throws std::invalid_argument.
//
// Protobuf -> IDL overwrites every member. It throws std::invalid_argument, naming the field,
// for input the IDL cannot hold: a repeated field longer than the IDL array or the sequence
// bound, an enum value outside 0..max (Cyclone would refuse to write the sample), an integer
// outside a narrower IDL type (uint8, int16, ...). On a throw, members before the offending one
// are already written; no memory is leaked. A fixed array gets missing trailing elements as 0
// (a struct element: converted from the default message). A sequence keeps its buffer when it
// holds enough elements (_maximum); otherwise it gets a buffer of exactly the elements needed
// from dds_alloc (_release = true). An old buffer that was Cyclone's to free (_release) has its
// elements moved into the new one and is freed with dds_free; one of the caller's (_release
// false) is left to its owner. The caller frees a converted sample's buffers as any sample's:
// dds_sample_free(&s, &desc, DDS_FREE_CONTENTS), e.g. stewart_msg_PlatformStateBatch_free(&s,
// DDS_FREE_CONTENTS).
// The telemetry batch types convert like any other (their samples are a bounded sequence of
// structs); the recorder stores each element of a batch as its own message, not the batch.

#include <cstdint>
#include <memory>

#include <google/protobuf/descriptor.h>
#include <google/protobuf/message.h>

#include "stewart.h"
#include "stewart.pb.h"

namespace stewart::dds {

// Converts samples of one IDL type (given by its topic descriptor) to and from one protobuf
// message type. Immutable once made; safe to use from several threads.
class IdlProtoConverter {
 public:
  // Throws std::logic_error when the IDL type uses an unsupported construct or its members do
  // not match `proto`'s fields in number, order, kind, shape or enum values.
  IdlProtoConverter(const dds_topic_descriptor_t& idl, const google::protobuf::Descriptor& proto);
  ~IdlProtoConverter();
  IdlProtoConverter(const IdlProtoConverter&) = delete;
  IdlProtoConverter& operator=(const IdlProtoConverter&) = delete;

  // `idl` points to a sample of the descriptor's type; `proto` is of the message type given.
  void ToProto(const void* idl, google::protobuf::Message* proto) const;
  // `idl` points to a valid sample (zero-initialised, or one converted into before).
  void ToIdl(const google::protobuf::Message& proto, void* idl) const;

  struct Plan;  // the members of one struct, in order (proto_convert.cc)

 private:
  const google::protobuf::Descriptor* proto_;
  std::unique_ptr<const Plan> plan_;
};

// Every struct of idl/stewart.idl, by name: stewart_msg_<Name> and its descriptor
// stewart_msg_<Name>_desc, and msg::<Name>. idl_proto_test fails when a struct of the IDL is
// missing here. X(Name) is expanded once per type.
// clang-format off
#define STEWART_IDL_PROTO_TYPES(X) \
  X(PoseDemand)                    \
  X(VehicleMotion)                 \
  X(Reference)                     \
  X(PlatformState)                 \
  X(ActuatorCommand)               \
  X(ControllerStatus)              \
  X(ModeRequest)                   \
  X(PlatformMode)                  \
  X(SafetyEvent)                   \
  X(ReferenceBatch)                \
  X(PlatformStateBatch)            \
  X(ActuatorCommandBatch)          \
  X(ControllerStatusBatch)
// clang-format on

// IdlProto<stewart_msg_X>: its protobuf type and topic descriptor; ProtoIdl<msg::X>: its IDL
// type. Defined for the types listed above only.
template <typename Idl>
struct IdlProto;
template <typename Proto>
struct ProtoIdl;

#define STEWART_IDL_PROTO_TRAITS(Name)                                                      \
  template <>                                                                               \
  struct IdlProto<stewart_msg_##Name> {                                                     \
    using Proto = msg::Name;                                                                \
    static const dds_topic_descriptor_t& Descriptor() { return stewart_msg_##Name##_desc; } \
  };                                                                                        \
  template <>                                                                               \
  struct ProtoIdl<msg::Name> {                                                              \
    using Idl = stewart_msg_##Name;                                                         \
  };
STEWART_IDL_PROTO_TYPES(STEWART_IDL_PROTO_TRAITS)
#undef STEWART_IDL_PROTO_TRAITS

template <typename Idl>
using ProtoOf = typename IdlProto<Idl>::Proto;
template <typename Proto>
using IdlOf = typename ProtoIdl<Proto>::Idl;

// The converter of one listed type, made (and checked) at its first use. Throws
// std::logic_error then, and at every later use, if the two schemas disagree.
template <typename Idl>
const IdlProtoConverter& ConverterOf() {
  static const IdlProtoConverter converter(IdlProto<Idl>::Descriptor(),
                                           *ProtoOf<Idl>::descriptor());
  return converter;
}

// A listed IDL sample into its protobuf message: IdlToProto(state, &proto) for a
// stewart_msg_PlatformState and a msg::PlatformState.
template <typename Idl>
void IdlToProto(const Idl& idl, ProtoOf<Idl>* proto) {
  ConverterOf<Idl>().ToProto(&idl, proto);
}

// A listed protobuf message into its IDL sample (what it refuses: the comment at the top).
template <typename Proto>
void ProtoToIdl(const Proto& proto, IdlOf<Proto>* idl) {
  ConverterOf<IdlOf<Proto>>().ToIdl(proto, idl);
}

}  // namespace stewart::dds
