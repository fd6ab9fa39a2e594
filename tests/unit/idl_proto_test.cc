// One source of truth for each message: the IDL (idl/stewart.idl) and the protobuf mirror
// (idl/stewart.proto) must agree field by field: same messages, same field names in the same
// order, matching types and, for IDL arrays, repeated fields; enums with the same values.

#include <fstream>
#include <map>
#include <regex>
#include <sstream>

#include <gtest/gtest.h>

#include "stewart.pb.h"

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

}  // namespace
}  // namespace stewart
