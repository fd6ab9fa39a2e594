#include "common/dds/proto_convert.h"

#include <dds/ddsc/dds_opcodes.h>

#include <cstring>
#include <new>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace stewart::dds {
namespace {

namespace pb = google::protobuf;
using pb::FieldDescriptor;

// Cyclone reads and writes an enum member as a uint32_t (dds_cdrstream.c).
static_assert(sizeof(stewart_msg_PlatformModeKind) == sizeof(uint32_t));

// What one element of a member is in memory.
enum class Kind : uint8_t {
  kU8,
  kI8,
  kU16,
  kI16,
  kU32,
  kI32,
  kU64,
  kI64,
  kF32,
  kF64,
  kBool,
  kEnum,
  kStruct
};
// How many elements a member holds: one, a fixed array, or a dds_sequence_t.
enum class Shape : uint8_t { kSingle, kArray, kSequence };

}  // namespace

struct IdlProtoConverter::Plan {
  struct Member {
    const FieldDescriptor* field = nullptr;
    uint32_t offset = 0;  // bytes from the start of the struct
    Shape shape = Shape::kSingle;
    Kind kind = Kind::kU32;
    uint32_t count = 0;                  // kArray: its length; kSequence: its bound, 0 unbounded
    uint32_t elem_size = 0;              // bytes per element (kStruct single: 0, not in the ops)
    uint32_t enum_max = 0;               // kEnum: the largest value
    std::unique_ptr<const Plan> nested;  // kStruct: the element's members
  };
  std::string idl_name;  // for errors: "stewart::msg::PlatformState", nested "...Batch.samples"
  std::vector<Member> members;
};

namespace {

using Plan = IdlProtoConverter::Plan;
using Member = Plan::Member;

[[noreturn]] void Mismatch(const std::string& idl_name, std::size_t index, const FieldDescriptor* f,
                           const std::string& what) {
  throw std::logic_error("IDL " + idl_name + " member " + std::to_string(index) +
                         (f != nullptr ? " (protobuf " + f->full_name() + ")" : std::string()) +
                         ": " + what);
}

const char* KindName(Kind k) {
  switch (k) {
    case Kind::kU8:
      return "uint8";
    case Kind::kI8:
      return "int8";
    case Kind::kU16:
      return "uint16";
    case Kind::kI16:
      return "int16";
    case Kind::kU32:
      return "uint32";
    case Kind::kI32:
      return "int32";
    case Kind::kU64:
      return "uint64";
    case Kind::kI64:
      return "int64";
    case Kind::kF32:
      return "float";
    case Kind::kF64:
      return "double";
    case Kind::kBool:
      return "boolean";
    case Kind::kEnum:
      return "enum";
    case Kind::kStruct:
      return "struct";
  }
  return "?";
}

// The protobuf C++ type an IDL element kind maps to.
FieldDescriptor::CppType CppTypeOf(Kind k) {
  switch (k) {
    case Kind::kU8:
    case Kind::kU16:
    case Kind::kU32:
      return FieldDescriptor::CPPTYPE_UINT32;
    case Kind::kI8:
    case Kind::kI16:
    case Kind::kI32:
      return FieldDescriptor::CPPTYPE_INT32;
    case Kind::kU64:
      return FieldDescriptor::CPPTYPE_UINT64;
    case Kind::kI64:
      return FieldDescriptor::CPPTYPE_INT64;
    case Kind::kF32:
      return FieldDescriptor::CPPTYPE_FLOAT;
    case Kind::kF64:
      return FieldDescriptor::CPPTYPE_DOUBLE;
    case Kind::kBool:
      return FieldDescriptor::CPPTYPE_BOOL;
    case Kind::kEnum:
      return FieldDescriptor::CPPTYPE_ENUM;
    case Kind::kStruct:
      return FieldDescriptor::CPPTYPE_MESSAGE;
  }
  return FieldDescriptor::CPPTYPE_MESSAGE;
}

// A primitive element from its type code (1BY..8BY, BLN, ENU) and the instruction's SGN and FP
// flags: its kind and its size in memory. Returns false for any other type code.
bool PrimitiveKind(uint32_t code, uint32_t insn, Kind* kind, uint32_t* size) {
  const bool sgn = (insn & DDS_OP_FLAG_SGN) != 0;
  const bool fp = (insn & DDS_OP_FLAG_FP) != 0;
  switch (code) {
    case DDS_OP_VAL_1BY:
      *kind = sgn ? Kind::kI8 : Kind::kU8;
      *size = 1;
      return true;
    case DDS_OP_VAL_2BY:
      *kind = sgn ? Kind::kI16 : Kind::kU16;
      *size = 2;
      return true;
    case DDS_OP_VAL_4BY:
      *kind = fp ? Kind::kF32 : sgn ? Kind::kI32 : Kind::kU32;
      *size = 4;
      return true;
    case DDS_OP_VAL_8BY:
      *kind = fp ? Kind::kF64 : sgn ? Kind::kI64 : Kind::kU64;
      *size = 8;
      return true;
    case DDS_OP_VAL_BLN:
      *kind = Kind::kBool;
      *size = 1;
      return true;
    case DDS_OP_VAL_ENU:
      // A C enum in memory, always 4 bytes as Cyclone reads it (its size flags, 1, 2 or 4,
      // are the size on the wire: @bit_bound).
      *kind = Kind::kEnum;
      *size = sizeof(uint32_t);
      return true;
    default:
      return false;
  }
}

const char* TypeCodeName(uint32_t code) {
  switch (code) {
    case DDS_OP_VAL_STR:
      return "string";
    case DDS_OP_VAL_BST:
      return "bounded string";
    case DDS_OP_VAL_UNI:
      return "union";
    case DDS_OP_VAL_BMK:
      return "bitmask";
    case DDS_OP_VAL_SEQ:
      return "sequence";
    case DDS_OP_VAL_BSQ:
      return "bounded sequence";
    case DDS_OP_VAL_ARR:
      return "array";
    case DDS_OP_VAL_STU:
      return "inline struct";
    case DDS_OP_VAL_EXT:
      return "external type";
    default:
      return "unknown type code";
  }
}

std::unique_ptr<const Plan> BuildPlan(const uint32_t* ops, const pb::Descriptor& proto,
                                      const std::string& idl_name, std::size_t idl_size);

// Checks that member `m` (built from the ops) and its protobuf field agree.
void CheckField(const std::string& idl_name, std::size_t index, const Member& m,
                std::size_t idl_size) {
  const FieldDescriptor* f = m.field;
  const bool repeated = m.shape != Shape::kSingle;
  if (f->is_repeated() != repeated) {
    Mismatch(idl_name, index, f,
             repeated ? "an IDL array or sequence needs a repeated field"
                      : "a single IDL member needs a singular field");
  }
  if (f->real_containing_oneof() != nullptr)
    Mismatch(idl_name, index, f, "oneof fields have no IDL equivalent");
  if (f->cpp_type() != CppTypeOf(m.kind)) {
    Mismatch(
        idl_name, index, f,
        std::string("IDL ") + KindName(m.kind) + " does not map to protobuf " + f->cpp_type_name());
  }
  if (m.kind == Kind::kEnum) {
    const pb::EnumDescriptor* e = f->enum_type();
    bool same = e->value_count() == static_cast<int>(m.enum_max) + 1;
    for (uint32_t v = 0; same && v <= m.enum_max; ++v) {
      same = e->FindValueByNumber(static_cast<int>(v)) != nullptr;
    }
    if (!same) {
      Mismatch(idl_name, index, f,
               "IDL enum of values 0.." + std::to_string(m.enum_max) + ", protobuf enum " +
                   e->full_name() + " of " + std::to_string(e->value_count()) + " values");
    }
  }
  // The member's storage within the struct, where the ops give the struct's size.
  std::size_t bytes = m.elem_size;
  if (m.shape == Shape::kArray) bytes *= m.count;
  if (m.shape == Shape::kSequence) bytes = sizeof(dds_sequence_t);
  if (idl_size != 0 && m.offset + bytes > idl_size) {
    Mismatch(idl_name, index, f,
             "offset " + std::to_string(m.offset) + " + " + std::to_string(bytes) +
                 " bytes beyond the struct's " + std::to_string(idl_size));
  }
}

// The nested plan of a struct element whose ops start `jump` words after instruction `op`.
std::unique_ptr<const Plan> NestedPlan(const uint32_t* op, uint32_t jump_word,
                                       const std::string& idl_name, std::size_t index,
                                       const FieldDescriptor* f, std::size_t elem_size) {
  if (f->cpp_type() != FieldDescriptor::CPPTYPE_MESSAGE) {
    Mismatch(idl_name, index, f,
             std::string("an IDL struct needs a message field, not ") + f->cpp_type_name());
  }
  const uint32_t elem_insn = jump_word & 0xffffu;
  if (elem_insn == 0) Mismatch(idl_name, index, f, "no element instructions");
  return BuildPlan(op + elem_insn, *f->message_type(), idl_name + "." + f->name(), elem_size);
}

std::unique_ptr<const Plan> BuildPlan(const uint32_t* ops, const pb::Descriptor& proto,
                                      const std::string& idl_name, std::size_t idl_size) {
  auto plan = std::make_unique<Plan>();
  plan->idl_name = idl_name;
  const uint32_t* op = ops;
  // Appendable types begin with DLC: a header on the wire, nothing in memory.
  if (DDS_OP(*op) == DDS_OP_DLC) ++op;
  while (DDS_OP(*op) != DDS_OP_RTS) {
    const std::size_t index = plan->members.size();
    const uint32_t insn = op[0];
    if (DDS_OP(insn) != DDS_OP_ADR) {
      Mismatch(idl_name, index, nullptr,
               DDS_OP(insn) == DDS_OP_PLC ? "mutable types (PLC) are not supported"
                                          : "unsupported opcode " + std::to_string(insn >> 24));
    }
    if (index >= static_cast<std::size_t>(proto.field_count())) {
      Mismatch(idl_name, index, nullptr,
               "the IDL has more members than " + proto.full_name() + " has fields (" +
                   std::to_string(proto.field_count()) + ")");
    }
    Member m;
    m.field = proto.field(static_cast<int>(index));
    m.offset = op[1];
    const FieldDescriptor* f = m.field;
    if ((insn & DDS_OP_FLAG_OPT) != 0)
      Mismatch(idl_name, index, f, "optional members are not supported");
    if (DDS_OP_TYPE_FLAGS(insn) & DDS_OP_FLAG_EXT) {
      Mismatch(idl_name, index, f, "external (@external) members are not supported");
    }
    const uint32_t type = DDS_OP_TYPE(insn);
    const uint32_t sub = DDS_OP_SUBTYPE(insn);
    std::size_t length = 0;  // words of this instruction
    // Layouts (dds_opcodes.h), after [insn] [offset]:
    //   primitive: -          ENU: [max]
    //   ARR: [alen] then ENU: [max];  STU: [next|elem] [elem-size]
    //   BSQ: [bound] then ENU: [max];  STU: [elem-size] [next|elem]
    //   SEQ: ENU: [max];  STU: [elem-size] [next|elem]
    //   EXT: [next|elem]
    if (PrimitiveKind(type, insn, &m.kind, &m.elem_size)) {
      m.shape = Shape::kSingle;
      if (m.kind == Kind::kEnum) m.enum_max = op[2];
      length = m.kind == Kind::kEnum ? 3 : 2;
    } else if (type == DDS_OP_VAL_ARR || type == DDS_OP_VAL_BSQ || type == DDS_OP_VAL_SEQ) {
      m.shape = type == DDS_OP_VAL_ARR ? Shape::kArray : Shape::kSequence;
      const std::size_t head = type == DDS_OP_VAL_SEQ ? 2 : 3;  // words before the element's
      m.count = type == DDS_OP_VAL_SEQ ? 0 : op[2];
      if (type == DDS_OP_VAL_ARR && m.count == 0) Mismatch(idl_name, index, f, "array of length 0");
      if (PrimitiveKind(sub, insn, &m.kind, &m.elem_size)) {
        if (m.kind == Kind::kEnum) m.enum_max = op[head];
        length = head + (m.kind == Kind::kEnum ? 1 : 0);
      } else if (sub == DDS_OP_VAL_STU) {
        m.kind = Kind::kStruct;
        const uint32_t jump = type == DDS_OP_VAL_ARR ? op[head] : op[head + 1];
        m.elem_size = type == DDS_OP_VAL_ARR ? op[head + 1] : op[head];
        m.nested = NestedPlan(op, jump, idl_name, index, f, m.elem_size);
        length = jump >> 16;
      } else {
        Mismatch(idl_name, index, f,
                 std::string("elements of type ") + TypeCodeName(sub) + " are not supported");
      }
    } else if (type == DDS_OP_VAL_EXT) {
      if ((insn & DDS_OP_FLAG_BASE) != 0) {
        Mismatch(idl_name, index, f, "inheritance (a base type) is not supported");
      }
      m.shape = Shape::kSingle;
      m.kind = Kind::kStruct;
      m.nested = NestedPlan(op, op[2], idl_name, index, f, 0);
      length = op[2] >> 16;
    } else {
      Mismatch(idl_name, index, f, std::string(TypeCodeName(type)) + " members are not supported");
    }
    if (length == 0) Mismatch(idl_name, index, f, "no next instruction");
    CheckField(idl_name, index, m, idl_size);
    plan->members.push_back(std::move(m));
    op += length;
  }
  if (plan->members.size() != static_cast<std::size_t>(proto.field_count())) {
    Mismatch(idl_name, plan->members.size(), nullptr,
             "the IDL has " + std::to_string(plan->members.size()) + " members, " +
                 proto.full_name() + " " + std::to_string(proto.field_count()) + " fields");
  }
  return plan;
}

// "stewart::msg::PlatformState" -> "stewart.msg.PlatformState".
std::string ProtoName(const char* idl_typename) {
  std::string s = idl_typename;
  for (std::size_t at; (at = s.find("::")) != std::string::npos;) s.replace(at, 2, ".");
  return s;
}

template <typename T>
T Load(const uint8_t* p) {
  T v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

template <typename T>
void Store(uint8_t* p, T v) {
  std::memcpy(p, &v, sizeof v);
}

// One primitive element at p into field m: set when single, added when repeated.
template <bool kRepeated>
void PutPrimitive(const pb::Reflection* r, pb::Message* msg, const Member& m, const uint8_t* p) {
  const FieldDescriptor* f = m.field;
  auto put = [&](auto set, auto add, auto v) {
    if constexpr (kRepeated) {
      (r->*add)(msg, f, v);
    } else {
      (r->*set)(msg, f, v);
    }
  };
  using R = pb::Reflection;
  switch (m.kind) {
    case Kind::kU8:
      put(&R::SetUInt32, &R::AddUInt32, uint32_t{Load<uint8_t>(p)});
      break;
    case Kind::kI8:
      put(&R::SetInt32, &R::AddInt32, int32_t{Load<int8_t>(p)});
      break;
    case Kind::kU16:
      put(&R::SetUInt32, &R::AddUInt32, uint32_t{Load<uint16_t>(p)});
      break;
    case Kind::kI16:
      put(&R::SetInt32, &R::AddInt32, int32_t{Load<int16_t>(p)});
      break;
    case Kind::kU32:
      put(&R::SetUInt32, &R::AddUInt32, Load<uint32_t>(p));
      break;
    case Kind::kI32:
      put(&R::SetInt32, &R::AddInt32, Load<int32_t>(p));
      break;
    case Kind::kU64:
      put(&R::SetUInt64, &R::AddUInt64, Load<uint64_t>(p));
      break;
    case Kind::kI64:
      put(&R::SetInt64, &R::AddInt64, Load<int64_t>(p));
      break;
    case Kind::kF32:
      put(&R::SetFloat, &R::AddFloat, Load<float>(p));
      break;
    case Kind::kF64:
      put(&R::SetDouble, &R::AddDouble, Load<double>(p));
      break;
    // Read as a byte: a bool object holding anything but 0 or 1 is undefined behaviour.
    case Kind::kBool:
      put(&R::SetBool, &R::AddBool, Load<uint8_t>(p) != 0);
      break;
    case Kind::kEnum:
      put(&R::SetEnumValue, &R::AddEnumValue, static_cast<int>(Load<uint32_t>(p)));
      break;
    case Kind::kStruct:
      break;  // not a primitive
  }
}

void ToProtoStruct(const Plan& plan, const uint8_t* base, pb::Message* msg);

// Reflection's bulk access to a repeated primitive field, RepeatedField<T>, is deprecated in
// favour of RepeatedFieldRef, which has no bulk copy (a virtual call per element). Where the
// IDL element is stored as protobuf stores it (the same C++ type) the elements are copied with
// one memcpy: PlatformState to protobuf in less than half the time (proto_convert_bench).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wdeprecated-declarations"
template <typename T>
void CopyToRepeated(const pb::Reflection* r, pb::Message* msg, const FieldDescriptor* f,
                    const uint8_t* p, uint32_t n) {
  pb::RepeatedField<T>* out = r->MutableRepeatedField<T>(msg, f);
  out->Resize(static_cast<int>(n), T{});
  if (n != 0) std::memcpy(out->mutable_data(), p, std::size_t{n} * sizeof(T));
}

template <typename T>
void CopyFromRepeated(const pb::Reflection* r, const pb::Message& msg, const FieldDescriptor* f,
                      uint8_t* p, int n) {
  const pb::RepeatedField<T>& in = r->GetRepeatedField<T>(msg, f);
  if (n != 0) std::memcpy(p, in.data(), std::size_t{static_cast<uint32_t>(n)} * sizeof(T));
}
#pragma GCC diagnostic pop

// `n` elements from p, elem_size apart, as the whole repeated field.
void AddElements(const pb::Reflection* r, pb::Message* msg, const Member& m, const uint8_t* p,
                 uint32_t n) {
  switch (m.kind) {
    case Kind::kU32:
      return CopyToRepeated<uint32_t>(r, msg, m.field, p, n);
    case Kind::kI32:
      return CopyToRepeated<int32_t>(r, msg, m.field, p, n);
    case Kind::kU64:
      return CopyToRepeated<uint64_t>(r, msg, m.field, p, n);
    case Kind::kI64:
      return CopyToRepeated<int64_t>(r, msg, m.field, p, n);
    case Kind::kF32:
      return CopyToRepeated<float>(r, msg, m.field, p, n);
    case Kind::kF64:
      return CopyToRepeated<double>(r, msg, m.field, p, n);
    default:
      break;  // converted element by element
  }
  r->ClearField(msg, m.field);
  for (uint32_t i = 0; i < n; ++i, p += m.elem_size) {
    if (m.kind == Kind::kStruct) {
      ToProtoStruct(*m.nested, p, r->AddMessage(msg, m.field));
    } else {
      PutPrimitive<true>(r, msg, m, p);
    }
  }
}

void ToProtoStruct(const Plan& plan, const uint8_t* base, pb::Message* msg) {
  const pb::Reflection* r = msg->GetReflection();
  for (const Member& m : plan.members) {
    const uint8_t* p = base + m.offset;
    switch (m.shape) {
      case Shape::kSingle:
        if (m.kind == Kind::kStruct) {
          ToProtoStruct(*m.nested, p, r->MutableMessage(msg, m.field));
        } else {
          PutPrimitive<false>(r, msg, m, p);
        }
        break;
      case Shape::kArray:
        AddElements(r, msg, m, p, m.count);
        break;
      case Shape::kSequence: {
        const auto seq = Load<dds_sequence_t>(p);
        if (m.count != 0 && seq._length > m.count) {
          throw std::invalid_argument(
              "IDL " + plan.idl_name + "." + m.field->name() + ": " + std::to_string(seq._length) +
              " elements, over the sequence's bound " + std::to_string(m.count));
        }
        if (seq._length != 0 && seq._buffer == nullptr) {
          throw std::invalid_argument("IDL " + plan.idl_name + "." + m.field->name() + ": " +
                                      std::to_string(seq._length) + " elements and no buffer");
        }
        AddElements(r, msg, m, seq._buffer, seq._length);
        break;
      }
    }
  }
}

[[noreturn]] void OutOfRange(const Member& m, const std::string& what) {
  throw std::invalid_argument("protobuf " + m.field->full_name() + ": " + what);
}

// An integer from protobuf into an IDL type of `Narrow` width, range-checked.
template <typename Narrow, typename Wide>
Narrow Narrowed(const Member& m, Wide v) {
  if (!std::in_range<Narrow>(v)) {
    OutOfRange(m, std::to_string(v) + " does not fit IDL " + KindName(m.kind));
  }
  return static_cast<Narrow>(v);
}

// Element `i` (ignored when single) of field m into the IDL element at p.
template <bool kRepeated>
void GetPrimitive(const pb::Reflection* r, const pb::Message& msg, const Member& m, int i,
                  uint8_t* p) {
  const FieldDescriptor* f = m.field;
  auto get = [&](auto single, auto repeated) {
    if constexpr (kRepeated) {
      return (r->*repeated)(msg, f, i);
    } else {
      return (r->*single)(msg, f);
    }
  };
  using R = pb::Reflection;
  switch (m.kind) {
    case Kind::kU8:
      Store(p, Narrowed<uint8_t>(m, get(&R::GetUInt32, &R::GetRepeatedUInt32)));
      break;
    case Kind::kI8:
      Store(p, Narrowed<int8_t>(m, get(&R::GetInt32, &R::GetRepeatedInt32)));
      break;
    case Kind::kU16:
      Store(p, Narrowed<uint16_t>(m, get(&R::GetUInt32, &R::GetRepeatedUInt32)));
      break;
    case Kind::kI16:
      Store(p, Narrowed<int16_t>(m, get(&R::GetInt32, &R::GetRepeatedInt32)));
      break;
    case Kind::kU32:
      Store(p, get(&R::GetUInt32, &R::GetRepeatedUInt32));
      break;
    case Kind::kI32:
      Store(p, get(&R::GetInt32, &R::GetRepeatedInt32));
      break;
    case Kind::kU64:
      Store(p, get(&R::GetUInt64, &R::GetRepeatedUInt64));
      break;
    case Kind::kI64:
      Store(p, get(&R::GetInt64, &R::GetRepeatedInt64));
      break;
    case Kind::kF32:
      Store(p, get(&R::GetFloat, &R::GetRepeatedFloat));
      break;
    case Kind::kF64:
      Store(p, get(&R::GetDouble, &R::GetRepeatedDouble));
      break;
    case Kind::kBool:
      Store(p, static_cast<uint8_t>(get(&R::GetBool, &R::GetRepeatedBool) ? 1 : 0));
      break;
    case Kind::kEnum: {
      const int v = get(&R::GetEnumValue, &R::GetRepeatedEnumValue);
      if (v < 0 || static_cast<uint32_t>(v) > m.enum_max) {
        OutOfRange(m, "enum value " + std::to_string(v) + " outside the IDL enum's 0.." +
                          std::to_string(m.enum_max));
      }
      Store(p, static_cast<uint32_t>(v));
      break;
    }
    case Kind::kStruct:
      break;  // not a primitive
  }
}

void ToIdlStruct(const Plan& plan, const pb::Message& msg, uint8_t* base);

// Makes room for n elements in a sequence (see the header for who owns what).
void Reserve(dds_sequence_t* seq, uint32_t n, uint32_t elem_size) {
  if (n == 0 || (seq->_buffer != nullptr && seq->_maximum >= n)) return;
  const std::size_t bytes = std::size_t{n} * elem_size;
  auto* buffer = static_cast<uint8_t*>(dds_alloc(bytes));
  if (buffer == nullptr) throw std::bad_alloc();
  std::memset(buffer, 0, bytes);
  if (seq->_buffer != nullptr && seq->_release) {
    // The old elements, with whatever they own, move bitwise into the new buffer.
    std::memcpy(buffer, seq->_buffer, std::size_t{seq->_maximum} * elem_size);
    dds_free(seq->_buffer);
  }
  seq->_buffer = buffer;
  seq->_maximum = n;
  seq->_release = true;
}

// The first n elements at p from the repeated field.
void GetElements(const pb::Reflection* r, const pb::Message& msg, const Member& m, uint8_t* p,
                 int n) {
  switch (m.kind) {
    case Kind::kU32:
      return CopyFromRepeated<uint32_t>(r, msg, m.field, p, n);
    case Kind::kI32:
      return CopyFromRepeated<int32_t>(r, msg, m.field, p, n);
    case Kind::kU64:
      return CopyFromRepeated<uint64_t>(r, msg, m.field, p, n);
    case Kind::kI64:
      return CopyFromRepeated<int64_t>(r, msg, m.field, p, n);
    case Kind::kF32:
      return CopyFromRepeated<float>(r, msg, m.field, p, n);
    case Kind::kF64:
      return CopyFromRepeated<double>(r, msg, m.field, p, n);
    default:
      break;  // converted element by element
  }
  for (int i = 0; i < n; ++i, p += m.elem_size) {
    if (m.kind == Kind::kStruct) {
      ToIdlStruct(*m.nested, r->GetRepeatedMessage(msg, m.field, i), p);
    } else {
      GetPrimitive<true>(r, msg, m, i, p);
    }
  }
}

void ToIdlStruct(const Plan& plan, const pb::Message& msg, uint8_t* base) {
  const pb::Reflection* r = msg.GetReflection();
  for (const Member& m : plan.members) {
    uint8_t* p = base + m.offset;
    switch (m.shape) {
      case Shape::kSingle:
        if (m.kind == Kind::kStruct) {
          ToIdlStruct(*m.nested, r->GetMessage(msg, m.field), p);
        } else {
          GetPrimitive<false>(r, msg, m, 0, p);
        }
        break;
      case Shape::kArray: {
        const int n = r->FieldSize(msg, m.field);
        if (static_cast<uint32_t>(n) > m.count) {
          OutOfRange(m, std::to_string(n) + " elements, the IDL array " + plan.idl_name + "." +
                            m.field->name() + " holds " + std::to_string(m.count));
        }
        GetElements(r, msg, m, p, n);
        // Missing trailing elements are zero (a struct: its default message converted).
        uint8_t* rest = p + std::size_t{static_cast<uint32_t>(n)} * m.elem_size;
        if (m.kind == Kind::kStruct) {
          const pb::Message* empty = r->GetMessageFactory()->GetPrototype(m.field->message_type());
          for (uint32_t i = static_cast<uint32_t>(n); i < m.count; ++i, rest += m.elem_size) {
            ToIdlStruct(*m.nested, *empty, rest);
          }
        } else {
          std::memset(rest, 0, std::size_t{m.count - static_cast<uint32_t>(n)} * m.elem_size);
        }
        break;
      }
      case Shape::kSequence: {
        const int n = r->FieldSize(msg, m.field);
        if (m.count != 0 && static_cast<uint32_t>(n) > m.count) {
          OutOfRange(m, std::to_string(n) + " elements, over the bound " + std::to_string(m.count) +
                            " of the IDL sequence " + plan.idl_name + "." + m.field->name());
        }
        auto seq = Load<dds_sequence_t>(p);
        Reserve(&seq, static_cast<uint32_t>(n), m.elem_size);
        // Stored before converting: a throw below leaves no buffer unowned.
        seq._length = 0;
        Store(p, seq);
        GetElements(r, msg, m, seq._buffer, n);
        seq._length = static_cast<uint32_t>(n);
        Store(p, seq);
        break;
      }
    }
  }
}

}  // namespace

IdlProtoConverter::IdlProtoConverter(const dds_topic_descriptor_t& idl,
                                     const google::protobuf::Descriptor& proto)
    : proto_(&proto) {
  const std::string idl_name = idl.m_typename;
  if (ProtoName(idl.m_typename) != proto.full_name()) {
    throw std::logic_error("IDL " + idl_name + " paired with protobuf " + proto.full_name());
  }
  plan_ = BuildPlan(idl.m_ops, proto, idl_name, idl.m_size);
}

IdlProtoConverter::~IdlProtoConverter() = default;

void IdlProtoConverter::ToProto(const void* idl, google::protobuf::Message* proto) const {
  if (proto->GetDescriptor() != proto_) {
    throw std::invalid_argument("IDL " + plan_->idl_name + " converted into protobuf " +
                                proto->GetDescriptor()->full_name());
  }
  ToProtoStruct(*plan_, static_cast<const uint8_t*>(idl), proto);
}

void IdlProtoConverter::ToIdl(const google::protobuf::Message& proto, void* idl) const {
  if (proto.GetDescriptor() != proto_) {
    throw std::invalid_argument("protobuf " + proto.GetDescriptor()->full_name() +
                                " converted into IDL " + plan_->idl_name);
  }
  ToIdlStruct(*plan_, proto, static_cast<uint8_t*>(idl));
}

}  // namespace stewart::dds
