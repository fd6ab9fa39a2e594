// One source of truth for each message: the IDL (idl/stewart.idl) and the protobuf mirror
// (idl/stewart.proto) must agree field by field: same messages, same field names in the same
// order, matching types and, for IDL arrays, repeated fields; enums with the same values.
// Then the converter between the two (common/dds/proto_convert.h): every IDL type round trips
// bit for bit, as the hand-written translations it replaced did, and what the IDL cannot hold
// is refused.

#include <dds/dds.h>
#include <dds/ddsi/ddsi_cdrstream.h>

#include <algorithm>
#include <bit>
#include <climits>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <random>
#include <regex>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <google/protobuf/descriptor.pb.h>
#include <gtest/gtest.h>

#include "common/dds/proto_convert.h"
#include "convert_test.h"
#include "convert_test.pb.h"
#include "stewart.h"
#include "stewart.pb.h"
#include "tests/unit/hand_written_translation.h"

namespace stewart {
namespace {

struct IdlField {
  std::string type, name;
  int array = 0;  // length of a fixed array or bound of a sequence, 0 for a scalar
};

struct IdlModel {
  std::map<std::string, std::vector<IdlField>> structs;
  std::map<std::string, std::vector<std::string>> enums;
};

IdlModel ParseIdl(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  std::string text = std::regex_replace(ss.str(), std::regex("//[^\n]*"), "");
  IdlModel m;
  const std::regex struct_re(R"(struct\s+(\w+)\s*\{([^}]*)\})");
  // "type name;", "type name[N];" or "sequence<type, N> name;".
  const std::regex field_re(
      R"((?:@key\s+)?(?:sequence\s*<\s*(\w+)\s*,\s*(\d+)\s*>|(\w+))\s+(\w+)\s*(?:\[(\d+)\])?\s*;)");
  for (std::sregex_iterator it(text.begin(), text.end(), struct_re), end; it != end; ++it) {
    const std::string body = (*it)[2];
    auto& fields = m.structs[(*it)[1]];
    for (std::sregex_iterator f(body.begin(), body.end(), field_re); f != end; ++f) {
      if ((*f)[1].matched) {
        fields.push_back({(*f)[1], (*f)[4], std::stoi((*f)[2])});
      } else {
        fields.push_back({(*f)[3], (*f)[4], (*f)[5].matched ? std::stoi((*f)[5]) : 0});
      }
    }
  }
  const std::regex enum_re(R"(enum\s+(\w+)\s*\{([^}]*)\})");
  for (std::sregex_iterator it(text.begin(), text.end(), enum_re), end; it != end; ++it) {
    const std::string body = (*it)[2];
    const std::regex name_re(R"(\w+)");
    for (std::sregex_iterator n(body.begin(), body.end(), name_re); n != end; ++n) {
      m.enums[(*it)[1]].push_back((*n)[0]);
    }
  }
  return m;
}

// The protobuf type an IDL scalar type must map to.
std::string ExpectedProtoType(const IdlModel& idl, const std::string& t) {
  static const std::map<std::string, std::string> scalars = {
      {"uint32", "uint32"}, {"uint64", "uint64"}, {"int64", "int64"}, {"int32", "int32"},
      {"double", "double"}, {"boolean", "bool"},  {"uint8", "uint32"}};
  if (auto it = scalars.find(t); it != scalars.end()) return it->second;
  if (idl.enums.count(t)) return "enum " + t;
  if (idl.structs.count(t)) return "message " + t;
  return "unknown " + t;
}

std::string ProtoType(const google::protobuf::FieldDescriptor* f) {
  if (f->type() == google::protobuf::FieldDescriptor::TYPE_ENUM) {
    return "enum " + f->enum_type()->name();
  }
  if (f->type() == google::protobuf::FieldDescriptor::TYPE_MESSAGE) {
    return "message " + f->message_type()->name();
  }
  return f->type_name();
}

TEST(IdlProtoTest, EveryStructMatchesItsMessageFieldByField) {
  const IdlModel idl = ParseIdl(std::string(STEWART_SOURCE_DIR) + "/idl/stewart.idl");
  ASSERT_EQ(idl.structs.size(), 13u);  // 9 topic types, 4 telemetry batches
  const auto* file = msg::PlatformState::descriptor()->file();
  EXPECT_EQ(file->message_type_count(), static_cast<int>(idl.structs.size()));
  for (const auto& [name, fields] : idl.structs) {
    const auto* d = file->FindMessageTypeByName(name);
    ASSERT_NE(d, nullptr) << "no protobuf message " << name;
    ASSERT_EQ(d->field_count(), static_cast<int>(fields.size())) << name;
    for (size_t i = 0; i < fields.size(); ++i) {
      const auto* f = d->field(static_cast<int>(i));
      const IdlField& idl_f = fields[i];
      EXPECT_EQ(f->name(), idl_f.name) << name << " field " << i;
      EXPECT_EQ(f->number(), static_cast<int>(i) + 1) << name << "." << idl_f.name;
      EXPECT_EQ(ProtoType(f), ExpectedProtoType(idl, idl_f.type)) << name << "." << idl_f.name;
      EXPECT_EQ(f->is_repeated(), idl_f.array > 0) << name << "." << idl_f.name;
    }
  }
}

TEST(IdlProtoTest, EnumsMatch) {
  const IdlModel idl = ParseIdl(std::string(STEWART_SOURCE_DIR) + "/idl/stewart.idl");
  const auto* file = msg::PlatformState::descriptor()->file();
  ASSERT_EQ(file->enum_type_count(), static_cast<int>(idl.enums.size()));
  for (const auto& [name, values] : idl.enums) {
    const auto* e = file->FindEnumTypeByName(name);
    ASSERT_NE(e, nullptr) << name;
    ASSERT_EQ(e->value_count(), static_cast<int>(values.size())) << name;
    for (size_t i = 0; i < values.size(); ++i) {
      EXPECT_EQ(e->value(static_cast<int>(i))->name(), values[i]);
      EXPECT_EQ(e->value(static_cast<int>(i))->number(), static_cast<int>(i));
    }
  }
}

// ---- The converter (common/dds/proto_convert.h) ----

namespace pb = google::protobuf;
using dds::IdlProtoConverter;

// Random values in every member of an IDL sample, read from its topic descriptor's ops on its
// own, not through the converter (the opcodes stewart.idl and convert_test.idl use). Doubles
// and floats: any bit pattern (NaN payloads, infinities, subnormals), -0.0, huge, tiny and
// ordinary values of both signs; integers over their full range; enums over 0..max; booleans
// both. Sequences get a dds_alloc buffer: free the sample with dds_sample_free.
class RandomFiller {
 public:
  explicit RandomFiller(uint64_t seed) : rng_(seed) {}

  // Sequence lengths: kRandom (0..bound, 0..5 unbounded), or this many capped at the bound (5
  // unbounded).
  static constexpr uint32_t kRandom = UINT32_MAX;
  uint32_t sequence_length = kRandom;

  void Fill(const dds_topic_descriptor_t& desc, void* sample) {
    Fill(desc.m_ops, static_cast<uint8_t*>(sample));
  }

  double Double() {
    switch (rng_() % 6) {
      case 0: {
        static constexpr double kSpecial[] = {-0.0,
                                              0.0,
                                              std::numeric_limits<double>::infinity(),
                                              -std::numeric_limits<double>::infinity(),
                                              std::numeric_limits<double>::quiet_NaN(),
                                              std::numeric_limits<double>::max(),
                                              -std::numeric_limits<double>::max(),
                                              std::numeric_limits<double>::min(),
                                              -std::numeric_limits<double>::denorm_min(),
                                              1e300,
                                              -1e-300};
        return kSpecial[rng_() % std::size(kSpecial)];
      }
      case 1:
        return std::bit_cast<double>(rng_());
      case 2: {  // any magnitude, either sign
        const double m = std::uniform_real_distribution<double>(0.5, 1.0)(rng_);
        const int e = std::uniform_int_distribution<int>(-1070, 1020)(rng_);
        return (rng_() % 2 ? -1.0 : 1.0) * std::ldexp(m, e);
      }
      default:
        return std::uniform_real_distribution<double>(-10.0, 10.0)(rng_);
    }
  }

  float Float() {
    if (rng_() % 3 == 0) return std::bit_cast<float>(static_cast<uint32_t>(rng_()));
    return static_cast<float>(std::uniform_real_distribution<double>(-1e6, 1e6)(rng_));
  }

 private:
  static uint32_t PrimitiveSize(uint32_t code) {
    switch (code) {
      case DDS_OP_VAL_1BY:
      case DDS_OP_VAL_BLN:
        return 1;
      case DDS_OP_VAL_2BY:
        return 2;
      case DDS_OP_VAL_8BY:
        return 8;
      default:
        return 4;  // 4BY, ENU (a C enum)
    }
  }

  template <typename T>
  static void Put(uint8_t* p, T v) {
    std::memcpy(p, &v, sizeof v);
  }

  void FillPrimitive(uint32_t code, uint32_t insn, uint32_t enum_max, uint8_t* p) {
    const bool fp = (insn & DDS_OP_FLAG_FP) != 0;
    switch (code) {
      case DDS_OP_VAL_1BY:
        Put(p, static_cast<uint8_t>(rng_()));
        break;
      case DDS_OP_VAL_2BY:
        Put(p, static_cast<uint16_t>(rng_()));
        break;
      case DDS_OP_VAL_4BY:
        if (fp) {
          Put(p, Float());
        } else {
          Put(p, static_cast<uint32_t>(rng_()));
        }
        break;
      case DDS_OP_VAL_8BY:
        if (fp) {
          Put(p, Double());
        } else {
          Put(p, rng_());
        }
        break;
      case DDS_OP_VAL_BLN:
        Put(p, static_cast<uint8_t>(rng_() % 2));
        break;
      case DDS_OP_VAL_ENU:
        Put(p, static_cast<uint32_t>(rng_() % (enum_max + 1)));
        break;
      default:
        ADD_FAILURE() << "the filler knows no type code " << code;
    }
  }

  uint32_t Length(uint32_t bound) {
    const uint32_t most = bound != 0 ? bound : 5;
    if (sequence_length != kRandom) return std::min(sequence_length, most);
    return static_cast<uint32_t>(rng_() % (most + 1));
  }

  void Fill(const uint32_t* op, uint8_t* base) {
    if (DDS_OP(*op) == DDS_OP_DLC) ++op;
    while (DDS_OP(*op) != DDS_OP_RTS) {
      ASSERT_EQ(DDS_OP(*op), DDS_OP_ADR);
      const uint32_t insn = op[0];
      uint8_t* p = base + op[1];
      const uint32_t type = DDS_OP_TYPE(insn);
      const uint32_t sub = DDS_OP_SUBTYPE(insn);
      if (type == DDS_OP_VAL_ARR) {  // [alen] then [next|elem] [elem-size] or [max]
        const uint32_t n = op[2];
        if (sub == DDS_OP_VAL_STU) {
          for (uint32_t i = 0; i < n; ++i) Fill(op + (op[3] & 0xffff), p + i * op[4]);
          op += op[3] >> 16;
        } else {
          for (uint32_t i = 0; i < n; ++i)
            FillPrimitive(sub, insn, op[3], p + i * PrimitiveSize(sub));
          op += sub == DDS_OP_VAL_ENU ? 4 : 3;
        }
      } else if (type == DDS_OP_VAL_SEQ || type == DDS_OP_VAL_BSQ) {
        // BSQ: [bound] first; then [elem-size] [next|elem] or [max].
        const uint32_t head = type == DDS_OP_VAL_BSQ ? 3 : 2;
        const uint32_t n = Length(type == DDS_OP_VAL_BSQ ? op[2] : 0);
        const bool stu = sub == DDS_OP_VAL_STU;
        const uint32_t size = stu ? op[head] : PrimitiveSize(sub);
        uint8_t* buffer = nullptr;
        if (n > 0) {
          buffer = static_cast<uint8_t*>(dds_alloc(n * size));
          std::memset(buffer, 0, n * size);
        }
        for (uint32_t i = 0; i < n; ++i) {
          if (stu) {
            Fill(op + (op[head + 1] & 0xffff), buffer + i * size);
          } else {
            FillPrimitive(sub, insn, op[head], buffer + i * size);
          }
        }
        const dds_sequence_t seq{n, n, buffer, true};
        std::memcpy(p, &seq, sizeof seq);
        op += stu ? op[head + 1] >> 16 : head + (sub == DDS_OP_VAL_ENU ? 1 : 0);
      } else if (type == DDS_OP_VAL_EXT) {  // [next|elem]
        Fill(op + (op[2] & 0xffff), p);
        op += op[2] >> 16;
      } else {
        FillPrimitive(type, insn, op[2], p);
        op += type == DDS_OP_VAL_ENU ? 3 : 2;
      }
    }
  }

  std::mt19937_64 rng_;
};

// A sample as Cyclone's own serializer writes it (XCDR2, native byte order): every member, bit
// for bit, sequences' contents included, padding not. "" when Cyclone refuses the sample (an
// enum over its maximum, a sequence over its bound).
std::string Cdr(const dds_topic_descriptor_t& desc, const void* sample) {
  constexpr uint32_t kXcdr2 = 2;  // CDR_ENC_VERSION_2, dds/ddsi/q_protocol.h
  dds_ostream_t os;
  dds_ostream_init(&os, 0, kXcdr2);
  std::string bytes;
  if (dds_stream_write(&os, static_cast<const char*>(sample), desc.m_ops) != nullptr) {
    bytes.assign(reinterpret_cast<const char*>(os.m_buffer), os.m_index);
  }
  dds_ostream_fini(&os);
  return bytes;
}

// A sample zeroed padding and all, so that two samples compare with memcmp.
template <typename Idl>
Idl Zeroed() {
  Idl s;
  std::memset(&s, 0, sizeof s);
  return s;
}

// The fields of `m` (and of its messages) that hold something: non-zero, non-empty.
void NoteSetFields(const pb::Message& m, std::set<std::string>* seen) {
  std::vector<const pb::FieldDescriptor*> fields;
  m.GetReflection()->ListFields(m, &fields);
  for (const auto* f : fields) {
    seen->insert(f->full_name());
    if (f->cpp_type() != pb::FieldDescriptor::CPPTYPE_MESSAGE) continue;
    if (!f->is_repeated()) {
      NoteSetFields(m.GetReflection()->GetMessage(m, f), seen);
      continue;
    }
    for (int i = 0; i < m.GetReflection()->FieldSize(m, f); ++i) {
      NoteSetFields(m.GetReflection()->GetRepeatedMessage(m, f, i), seen);
    }
  }
}

void AllFields(const pb::Descriptor& d, std::set<std::string>* all) {
  for (int i = 0; i < d.field_count(); ++i) {
    all->insert(d.field(i)->full_name());
    if (d.field(i)->message_type() != nullptr) AllFields(*d.field(i)->message_type(), all);
  }
}

// Random samples of one IDL type through IDL -> protobuf -> IDL (bit for bit: Cyclone's
// serialization, and memcmp where the type has no sequences) and protobuf -> IDL -> protobuf
// (serialized bytes), converting also into used messages and samples.
template <typename Idl, typename Proto>
void ExpectRoundTrips(const std::string& name, const IdlProtoConverter& converter,
                      const dds_topic_descriptor_t& desc, RandomFiller* filler,
                      std::set<std::string>* seen) {
  Proto used_proto;
  Idl used_idl = Zeroed<Idl>();
  for (int k = 0; k < 300; ++k) {
    // The first sample's sequences full, the second's empty, then random lengths.
    filler->sequence_length = k == 0 ? UINT32_MAX - 1 : k == 1 ? 0 : RandomFiller::kRandom;
    Idl a = Zeroed<Idl>();
    filler->Fill(desc, &a);
    const std::string cdr = Cdr(desc, &a);
    ASSERT_FALSE(cdr.empty()) << name << ": the filler made a sample Cyclone refuses";

    Proto p;
    converter.ToProto(&a, &p);
    Idl b = Zeroed<Idl>();
    converter.ToIdl(p, &b);
    EXPECT_EQ(Cdr(desc, &b), cdr) << name << " sample " << k << ": IDL -> proto -> IDL";
    if ((desc.m_flagset & DDS_TOPIC_FIXED_SIZE) != 0) {
      EXPECT_EQ(std::memcmp(&a, &b, sizeof a), 0) << name << " sample " << k;
    }
    Proto q;
    converter.ToProto(&b, &q);
    EXPECT_EQ(q.SerializeAsString(), p.SerializeAsString())
        << name << " sample " << k << ": proto -> IDL -> proto";

    // Into a message and a sample that hold the previous sample's values.
    converter.ToProto(&a, &used_proto);
    EXPECT_EQ(used_proto.SerializeAsString(), p.SerializeAsString()) << name << " sample " << k;
    converter.ToIdl(p, &used_idl);
    EXPECT_EQ(Cdr(desc, &used_idl), cdr) << name << " sample " << k;

    NoteSetFields(p, seen);
    dds_sample_free(&a, &desc, DDS_FREE_CONTENTS);
    dds_sample_free(&b, &desc, DDS_FREE_CONTENTS);
    if (::testing::Test::HasFailure()) break;  // one failing sample tells it
  }
  dds_sample_free(&used_idl, &desc, DDS_FREE_CONTENTS);
}

TEST(IdlProtoConverterTest, EveryIdlStructRoundTripsBitForBit) {
  const IdlModel idl = ParseIdl(std::string(STEWART_SOURCE_DIR) + "/idl/stewart.idl");
  std::set<std::string> in_idl;
  for (const auto& [name, fields] : idl.structs) in_idl.insert(name);

  RandomFiller filler(20240611);
  std::set<std::string> listed, seen, all;
#define STEWART_ROUND_TRIP(Name)                                                                 \
  listed.insert(#Name);                                                                          \
  AllFields(*msg::Name::descriptor(), &all);                                                     \
  ExpectRoundTrips<stewart_msg_##Name, msg::Name>(#Name, dds::ConverterOf<stewart_msg_##Name>(), \
                                                  stewart_msg_##Name##_desc, &filler, &seen);
  STEWART_IDL_PROTO_TYPES(STEWART_ROUND_TRIP)
#undef STEWART_ROUND_TRIP
  EXPECT_EQ(listed, in_idl) << "each struct of idl/stewart.idl needs its line in "
                               "STEWART_IDL_PROTO_TYPES (common/dds/proto_convert.h)";
  // Every field of every message got a value in some sample: the filler reached every member.
  EXPECT_EQ(seen, all);
}

// The members stewart.idl does not use yet (convert_test.idl): 8- and 16-bit integers, float,
// nested structs, unbounded sequences, @bit_bound enums, an appendable struct.
TEST(IdlProtoConverterTest, OtherMemberKindsRoundTripBitForBit) {
  const IdlProtoConverter converter(convert_test_Outer_desc, *convert_test::Outer::descriptor());
  RandomFiller filler(7);
  std::set<std::string> seen, all;
  AllFields(*convert_test::Outer::descriptor(), &all);
  ExpectRoundTrips<convert_test_Outer, convert_test::Outer>(
      "Outer", converter, convert_test_Outer_desc, &filler, &seen);
  EXPECT_EQ(seen, all);

  // The values land where they belong.
  convert_test_Outer a = Zeroed<convert_test_Outer>();
  filler.sequence_length = 2;
  filler.Fill(convert_test_Outer_desc, &a);
  convert_test::Outer p;
  converter.ToProto(&a, &p);
  EXPECT_EQ(p.id(), a.id);
  EXPECT_EQ(p.inner().i8(), a.inner.i8);
  EXPECT_EQ(p.inner().u8(), a.inner.u8);
  EXPECT_EQ(p.inner().i16(), a.inner.i16);
  EXPECT_EQ(p.inner().u16(), a.inner.u16);
  EXPECT_EQ(std::bit_cast<uint32_t>(p.inner().f()), std::bit_cast<uint32_t>(a.inner.f));
  ASSERT_EQ(p.inner().flags_size(), 3);
  EXPECT_EQ(p.inner().flags(2), a.inner.flags[2]);
  ASSERT_EQ(p.inner().hues_size(), 2);
  EXPECT_EQ(p.inner().hues(1), static_cast<int>(a.inner.hues[1]));
  ASSERT_EQ(p.inners_size(), 2);
  EXPECT_EQ(p.inners(1).u16(), a.inners[1].u16);
  ASSERT_EQ(p.inner_seq_size(), 2);
  EXPECT_EQ(p.inner_seq(1).i16(), a.inner_seq._buffer[1].i16);
  ASSERT_EQ(p.values_size(), 2);
  EXPECT_EQ(std::bit_cast<uint64_t>(p.values(1)), std::bit_cast<uint64_t>(a.values._buffer[1]));
  ASSERT_EQ(p.small_ints_size(), 2);
  EXPECT_EQ(p.small_ints(0), a.small_ints._buffer[0]);
  ASSERT_EQ(p.hue_seq_size(), 2);
  EXPECT_EQ(p.hue_seq(1), static_cast<int>(a.hue_seq._buffer[1]));
  ASSERT_EQ(p.bools_size(), 2);
  EXPECT_EQ(p.bools(0), a.bools._buffer[0]);
  EXPECT_EQ(p.tiny(), static_cast<int>(a.tiny));
  EXPECT_EQ(p.mid(), static_cast<int>(a.mid));
  ASSERT_EQ(p.raw_size(), 4);
  EXPECT_EQ(p.raw(3), a.raw[3]);
  ASSERT_EQ(p.i8s_size(), 2);
  EXPECT_EQ(p.i8s(1), a.i8s[1]);
  ASSERT_EQ(p.tinies_size(), 2);
  EXPECT_EQ(p.tinies(1), static_cast<int>(a.tinies[1]));
  EXPECT_EQ(p.big(), a.big);
  dds_sample_free(&a, &convert_test_Outer_desc, DDS_FREE_CONTENTS);
}

// services/stewart-recorder/proto_translate.h's ToProto before the converter, the reference.
using testing::HandWrittenToProto;

// services/stewart-telemetry/replay.cc's ToIdl before the converter, the reference. It left
// stamp_ns 0: replay stamps each demand as it sends it.
void HandWrittenToIdl(const msg::PoseDemand& p, stewart_msg_PoseDemand* d) {
  auto copy = [](const pb::RepeatedField<double>& r, double(&a)[6]) {
    for (int i = 0; i < 6; ++i) a[i] = i < r.size() ? r.Get(i) : 0.0;
  };
  d->platform_id = p.platform_id();
  d->seq = p.seq();
  copy(p.pose(), d->pose);
  d->has_rates = p.has_rates();
  copy(p.pose_dot(), d->pose_dot);
  copy(p.pose_ddot(), d->pose_ddot);
  d->platform_time = p.platform_time();
}

TEST(IdlProtoConverterTest, AsTheHandWrittenTranslations) {
  // One state, field by field.
  stewart_msg_PlatformState s = Zeroed<stewart_msg_PlatformState>();
  s.platform_id = 3;
  s.seq = 0xfedcba9876543210u;
  s.stamp_ns = -5;
  s.platform_time = 12.5;
  for (int i = 0; i < 6; ++i) {
    s.pose[i] = 0.1 * i;
    s.pose_dot[i] = -0.2 * i;
    s.leg_length[i] = 1.0 + i;
    s.leg_rate[i] = -0.0;
    s.leg_force[i] = 1e300 * i;
  }
  s.fk_iterations = 4;
  s.fk_residual = 1e-15;
  s.mode = stewart_msg_MODE_ENGAGED;
  s.fault_bits = 0x80000001u;
  s.force_source = stewart_msg_FORCE_RIDE_THROUGH;
  s.controller_guid[0] = 0x0123456789abcdefu;
  s.controller_guid[1] = UINT64_MAX;
  msg::PlatformState p;
  dds::IdlToProto(s, &p);
  EXPECT_EQ(p.platform_id(), 3u);
  EXPECT_EQ(p.seq(), 0xfedcba9876543210u);
  EXPECT_EQ(p.stamp_ns(), -5);
  EXPECT_EQ(p.platform_time(), 12.5);
  ASSERT_EQ(p.pose_size(), 6);
  ASSERT_EQ(p.leg_force_size(), 6);
  EXPECT_EQ(p.pose(5), 0.5);
  EXPECT_EQ(p.pose_dot(2), -0.4);
  EXPECT_EQ(p.leg_length(0), 1.0);
  EXPECT_TRUE(std::signbit(p.leg_rate(3)));
  EXPECT_EQ(p.leg_force(5), 5e300);
  EXPECT_EQ(p.fk_iterations(), 4u);
  EXPECT_EQ(p.fk_residual(), 1e-15);
  EXPECT_EQ(p.mode(), msg::MODE_ENGAGED);
  EXPECT_EQ(p.fault_bits(), 0x80000001u);
  EXPECT_EQ(p.force_source(), msg::FORCE_RIDE_THROUGH);
  ASSERT_EQ(p.controller_guid_size(), 2);
  EXPECT_EQ(p.controller_guid(0), 0x0123456789abcdefu);
  EXPECT_EQ(p.controller_guid(1), UINT64_MAX);

  // Random states and demands: the same bytes as the hand-written code's.
  RandomFiller filler(42);
  for (int k = 0; k < 200; ++k) {
    filler.Fill(stewart_msg_PlatformState_desc, &s);
    msg::PlatformState expected, got;
    HandWrittenToProto(s, &expected);
    dds::IdlToProto(s, &got);
    EXPECT_EQ(got.SerializeAsString(), expected.SerializeAsString()) << "sample " << k;

    stewart_msg_PoseDemand d = Zeroed<stewart_msg_PoseDemand>();
    filler.Fill(stewart_msg_PoseDemand_desc, &d);
    msg::PoseDemand demand;
    dds::IdlToProto(d, &demand);
    stewart_msg_PoseDemand old = Zeroed<stewart_msg_PoseDemand>();
    stewart_msg_PoseDemand now = Zeroed<stewart_msg_PoseDemand>();
    HandWrittenToIdl(demand, &old);
    dds::ProtoToIdl(demand, &now);
    EXPECT_EQ(now.stamp_ns, d.stamp_ns);
    now.stamp_ns = 0;
    EXPECT_EQ(std::memcmp(&now, &old, sizeof now), 0) << "sample " << k;
    if (::testing::Test::HasFailure()) break;
  }
}

// The message a throw's what() carries, "" when nothing throws.
template <typename Exception, typename Fn>
std::string ThrownBy(Fn fn) {
  try {
    fn();
  } catch (const Exception& e) {
    return e.what();
  }
  return "";
}

bool Contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

TEST(IdlProtoConverterTest, ProtobufTheIdlCannotHoldIsRefusedNamingTheField) {
  RandomFiller filler(5);
  stewart_msg_PlatformState s = Zeroed<stewart_msg_PlatformState>();
  const auto* mode = msg::PlatformState::descriptor()->FindFieldByName("mode");

  // Longer than the array.
  msg::PlatformState p;
  for (int i = 0; i < 7; ++i) p.add_pose(i);
  std::string what = ThrownBy<std::invalid_argument>([&] { dds::ProtoToIdl(p, &s); });
  EXPECT_TRUE(Contains(what, "stewart.msg.PlatformState.pose") && Contains(what, "7") &&
              Contains(what, "holds 6"))
      << what;
  p.clear_pose();
  p.add_controller_guid(1);
  p.add_controller_guid(2);
  p.add_controller_guid(3);
  what = ThrownBy<std::invalid_argument>([&] { dds::ProtoToIdl(p, &s); });
  EXPECT_TRUE(Contains(what, "controller_guid")) << what;

  // Shorter: the rest is +0.0, whatever the sample held before.
  p.Clear();
  p.add_pose(-1.0);
  p.add_pose(2.0);
  filler.Fill(stewart_msg_PlatformState_desc, &s);
  dds::ProtoToIdl(p, &s);
  EXPECT_EQ(s.pose[0], -1.0);
  EXPECT_EQ(s.pose[1], 2.0);
  for (int i = 2; i < 6; ++i) EXPECT_EQ(std::bit_cast<uint64_t>(s.pose[i]), 0u) << i;
  for (int i = 0; i < 6; ++i) EXPECT_EQ(std::bit_cast<uint64_t>(s.leg_force[i]), 0u) << i;
  EXPECT_EQ(s.controller_guid[0], 0u);
  EXPECT_EQ(s.seq, 0u);

  // Enum values outside the IDL enum (proto3 enums are open: a parsed message can hold any).
  for (int bad : {7, -1, INT_MAX}) {
    p.GetReflection()->SetEnumValue(&p, mode, bad);
    what = ThrownBy<std::invalid_argument>([&] { dds::ProtoToIdl(p, &s); });
    EXPECT_TRUE(Contains(what, "stewart.msg.PlatformState.mode") &&
                Contains(what, std::to_string(bad)) && Contains(what, "0..6"))
        << what;
  }
  // From the IDL side an enum over its maximum, which Cyclone never delivers, is copied.
  s = Zeroed<stewart_msg_PlatformState>();
  const uint32_t nine = 9;  // outside the C++ enum's range: stored as the bytes Cyclone reads
  std::memcpy(&s.mode, &nine, sizeof nine);
  dds::IdlToProto(s, &p);
  EXPECT_EQ(p.GetReflection()->GetEnumValue(p, mode), 9);

  // A batch over its bound, either way.
  msg::PlatformStateBatch batch;
  for (int i = 0; i < 33; ++i) batch.add_samples()->set_seq(static_cast<uint64_t>(i));
  stewart_msg_PlatformStateBatch b = Zeroed<stewart_msg_PlatformStateBatch>();
  what = ThrownBy<std::invalid_argument>([&] { dds::ProtoToIdl(batch, &b); });
  EXPECT_TRUE(Contains(what, "stewart.msg.PlatformStateBatch.samples") && Contains(what, "33") &&
              Contains(what, "32"))
      << what;
  EXPECT_EQ(b.samples._length, 0u);
  EXPECT_EQ(b.samples._buffer, nullptr);
  std::vector<stewart_msg_PlatformState> mine(33);
  b.samples = {33, 33, mine.data(), false};
  what = ThrownBy<std::invalid_argument>([&] { dds::IdlToProto(b, &batch); });
  EXPECT_TRUE(Contains(what, "samples") && Contains(what, "33") && Contains(what, "32")) << what;
  b.samples = {0, 2, nullptr, false};
  what = ThrownBy<std::invalid_argument>([&] { dds::IdlToProto(b, &batch); });
  EXPECT_TRUE(Contains(what, "no buffer")) << what;

  // Integers that do not fit a narrower IDL type.
  const IdlProtoConverter inner(convert_test_Inner_desc, *convert_test::Inner::descriptor());
  convert_test_Inner n = Zeroed<convert_test_Inner>();
  convert_test::Inner q;
  q.set_u8(255);
  q.set_i8(-128);
  q.set_i16(-32768);
  q.set_u16(65535);
  inner.ToIdl(q, &n);
  EXPECT_EQ(n.u8, 255);
  EXPECT_EQ(n.i8, -128);
  EXPECT_EQ(n.i16, -32768);
  EXPECT_EQ(n.u16, 65535);
  auto refused = [&](auto set, const std::string& field) {
    convert_test::Inner r;
    set(&r);
    const std::string w = ThrownBy<std::invalid_argument>([&] { inner.ToIdl(r, &n); });
    EXPECT_TRUE(Contains(w, "convert_test.Inner." + field)) << field << ": " << w;
  };
  refused([](convert_test::Inner* r) { r->set_u8(256); }, "u8");
  refused([](convert_test::Inner* r) { r->set_i8(-129); }, "i8");
  refused([](convert_test::Inner* r) { r->set_i8(128); }, "i8");
  refused([](convert_test::Inner* r) { r->set_i16(40000); }, "i16");
  refused([](convert_test::Inner* r) { r->set_u16(65536); }, "u16");

  // A message of another type.
  msg::PlatformMode other;
  what = ThrownBy<std::invalid_argument>(
      [&] { dds::ConverterOf<stewart_msg_PlatformState>().ToProto(&s, &other); });
  EXPECT_TRUE(Contains(what, "stewart.msg.PlatformMode")) << what;
}

TEST(IdlProtoConverterTest, MissingStructElementsOfAnArrayAreDefault) {
  const IdlProtoConverter converter(convert_test_Outer_desc, *convert_test::Outer::descriptor());
  RandomFiller filler(9);
  convert_test_Outer a = Zeroed<convert_test_Outer>();
  filler.Fill(convert_test_Outer_desc, &a);
  convert_test::Outer p;
  p.add_inners()->set_u8(7);
  converter.ToIdl(p, &a);
  EXPECT_EQ(a.inners[0].u8, 7);
  const convert_test_Inner zero = Zeroed<convert_test_Inner>();
  EXPECT_EQ(std::memcmp(&a.inners[1], &zero, sizeof zero), 0);
  EXPECT_EQ(std::memcmp(&a.inner, &zero, sizeof zero), 0);
  EXPECT_EQ(a.values._length, 0u);
  dds_sample_free(&a, &convert_test_Outer_desc, DDS_FREE_CONTENTS);
}

TEST(IdlProtoConverterTest, SequenceBuffersAreReusedGrownOrBorrowed) {
  msg::PlatformStateBatch p;
  auto resize = [&](int n) {
    p.clear_samples();
    for (int i = 0; i < n; ++i) p.add_samples()->set_seq(100 + static_cast<uint64_t>(i));
  };
  auto expect_seqs = [&](const stewart_msg_PlatformStateBatch& b, uint32_t n) {
    ASSERT_EQ(b.samples._length, n);
    for (uint32_t i = 0; i < n; ++i) EXPECT_EQ(b.samples._buffer[i].seq, 100 + i);
  };
  stewart_msg_PlatformStateBatch b = Zeroed<stewart_msg_PlatformStateBatch>();
  resize(5);
  dds::ProtoToIdl(p, &b);
  expect_seqs(b, 5);
  EXPECT_EQ(b.samples._maximum, 5u);
  EXPECT_TRUE(b.samples._release);
  const stewart_msg_PlatformState* first = b.samples._buffer;
  resize(3);  // fits: the same buffer
  dds::ProtoToIdl(p, &b);
  expect_seqs(b, 3);
  EXPECT_EQ(b.samples._buffer, first);
  EXPECT_EQ(b.samples._maximum, 5u);
  resize(32);  // grows
  dds::ProtoToIdl(p, &b);
  expect_seqs(b, 32);
  EXPECT_EQ(b.samples._maximum, 32u);
  resize(0);
  dds::ProtoToIdl(p, &b);
  EXPECT_EQ(b.samples._length, 0u);
  stewart_msg_PlatformStateBatch_free(&b, DDS_FREE_CONTENTS);

  // The caller's buffer (not Cyclone's to free): used when large enough, else replaced and
  // left alone.
  std::vector<stewart_msg_PlatformState> mine(4);
  b.samples = {4, 0, mine.data(), false};
  resize(4);
  dds::ProtoToIdl(p, &b);
  expect_seqs(b, 4);
  EXPECT_EQ(b.samples._buffer, mine.data());
  EXPECT_FALSE(b.samples._release);
  resize(6);
  dds::ProtoToIdl(p, &b);
  expect_seqs(b, 6);
  EXPECT_NE(b.samples._buffer, mine.data());
  EXPECT_TRUE(b.samples._release);
  EXPECT_EQ(mine[3].seq, 103u);
  stewart_msg_PlatformStateBatch_free(&b, DDS_FREE_CONTENTS);
}

// A converter for PlatformState against an edited copy of its message: the refusal's text,
// "" when the converter was made.
template <typename Edit>
std::string RefusedSchema(Edit edit) {
  pb::FileDescriptorProto file;
  msg::PlatformState::descriptor()->file()->CopyTo(&file);
  edit(&file);
  pb::DescriptorPool pool;
  if (pool.BuildFile(file) == nullptr) return "(the edited file does not build)";
  const pb::Descriptor* d = pool.FindMessageTypeByName("stewart.msg.PlatformState");
  return ThrownBy<std::logic_error>(
      [&] { IdlProtoConverter c(stewart_msg_PlatformState_desc, *d); });
}

pb::DescriptorProto* MessageOf(pb::FileDescriptorProto* file, const std::string& name) {
  for (auto& m : *file->mutable_message_type()) {
    if (m.name() == name) return &m;
  }
  return nullptr;
}

TEST(IdlProtoConverterTest, SchemasThatDisagreeAreRefusedNamingTheField) {
  using F = pb::FieldDescriptorProto;
  EXPECT_EQ(RefusedSchema([](pb::FileDescriptorProto*) {}), "");
  std::string what = RefusedSchema([](pb::FileDescriptorProto* f) {
    F* mode = MessageOf(f, "PlatformState")->mutable_field(11);
    mode->set_type(F::TYPE_INT32);
    mode->clear_type_name();
  });
  EXPECT_TRUE(Contains(what, "stewart.msg.PlatformState.mode") && Contains(what, "member 11"))
      << what;
  what = RefusedSchema([](pb::FileDescriptorProto* f) {
    MessageOf(f, "PlatformState")->mutable_field(4)->set_label(F::LABEL_OPTIONAL);
  });
  EXPECT_TRUE(Contains(what, "stewart.msg.PlatformState.pose") && Contains(what, "repeated"))
      << what;
  what = RefusedSchema([](pb::FileDescriptorProto* f) {
    MessageOf(f, "PlatformState")->mutable_field(14)->set_type(F::TYPE_INT64);  // controller_guid
  });
  EXPECT_TRUE(Contains(what, "controller_guid") && Contains(what, "uint64")) << what;
  what = RefusedSchema([](pb::FileDescriptorProto* f) {
    MessageOf(f, "PlatformState")->mutable_field(3)->set_type(F::TYPE_FLOAT);  // platform_time
  });
  EXPECT_TRUE(Contains(what, "platform_time")) << what;
  what = RefusedSchema([](pb::FileDescriptorProto* f) {
    MessageOf(f, "PlatformState")->mutable_field()->RemoveLast();
  });
  EXPECT_TRUE(Contains(what, "more members")) << what;
  what = RefusedSchema([](pb::FileDescriptorProto* f) {
    F* extra = MessageOf(f, "PlatformState")->add_field();
    extra->set_name("extra");
    extra->set_number(99);
    extra->set_type(F::TYPE_UINT32);
    extra->set_label(F::LABEL_OPTIONAL);
  });
  EXPECT_TRUE(Contains(what, "15 members") && Contains(what, "16 fields")) << what;
  what = RefusedSchema([](pb::FileDescriptorProto* f) {
    for (auto& e : *f->mutable_enum_type()) {
      if (e.name() == "ForceSourceKind") e.mutable_value()->RemoveLast();
    }
  });
  EXPECT_TRUE(Contains(what, "force_source") && Contains(what, "ForceSourceKind")) << what;
  // Another type's descriptor.
  what = ThrownBy<std::logic_error>([] {
    IdlProtoConverter c(stewart_msg_PlatformState_desc, *msg::PlatformMode::descriptor());
  });
  EXPECT_TRUE(Contains(what, "stewart::msg::PlatformState") && Contains(what, "PlatformMode"))
      << what;
}

}  // namespace
}  // namespace stewart
