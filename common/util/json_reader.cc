#include "common/util/json_reader.h"

#include <cmath>
#include <stdexcept>

#include <nlohmann/json.hpp>

namespace stewart {
namespace {

constexpr int kMaxDepth = 64;

}  // namespace

// The document as nlohmann-json parses it (RFC 8259: UTF-8 checked, every escape decoded, no
// NaN, infinity, hex or leading zeros), turned into the project's tree.
class JsonParser {
 public:
  static JsonValue From(const nlohmann::json& j) {
    using T = nlohmann::json::value_t;
    JsonValue v;
    switch (j.type()) {
      case T::null:
        break;
      case T::boolean:
        v.type_ = JsonValue::Type::kBool;
        v.bool_ = j.get<bool>();
        break;
      case T::number_integer:
      case T::number_unsigned:
      case T::number_float:
        v.type_ = JsonValue::Type::kNumber;
        v.number_ = j.get<double>();
        if (!std::isfinite(v.number_)) throw std::runtime_error("JSON: a number out of range");
        break;
      case T::string:
        v.type_ = JsonValue::Type::kString;
        v.string_ = j.get_ref<const std::string&>();
        break;
      case T::array:
        v.type_ = JsonValue::Type::kArray;
        v.array_.reserve(j.size());
        for (const auto& e : j) v.array_.push_back(From(e));
        break;
      case T::object:
        v.type_ = JsonValue::Type::kObject;
        for (const auto& [key, e] : j.items()) v.object_.emplace(key, From(e));
        break;
      default:  // binary, discarded: not from a text parse
        throw std::runtime_error("JSON: an unsupported value");
    }
    return v;
  }
};

JsonValue JsonValue::Parse(std::string_view text) {
  // Bounded nesting: the tree is built recursively.
  const nlohmann::json::parser_callback_t depth_limit = [](int depth, nlohmann::json::parse_event_t,
                                                           nlohmann::json&) {
    if (depth >= kMaxDepth) throw std::runtime_error("JSON: nesting too deep");  // from 0
    return true;
  };
  try {
    return JsonParser::From(nlohmann::json::parse(text.begin(), text.end(), depth_limit));
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(std::string("JSON: ") + e.what());
  }
}

namespace {
[[noreturn]] void WrongType(const char* want) {
  throw std::runtime_error(std::string("JSON: value is not ") + want);
}
}  // namespace

double JsonValue::number() const {
  if (type_ != Type::kNumber) WrongType("a number");
  return number_;
}
bool JsonValue::boolean() const {
  if (type_ != Type::kBool) WrongType("a boolean");
  return bool_;
}
const std::string& JsonValue::string() const {
  if (type_ != Type::kString) WrongType("a string");
  return string_;
}
const std::vector<JsonValue>& JsonValue::array() const {
  if (type_ != Type::kArray) WrongType("an array");
  return array_;
}
const std::map<std::string, JsonValue>& JsonValue::object() const {
  if (type_ != Type::kObject) WrongType("an object");
  return object_;
}
const JsonValue& JsonValue::operator[](const std::string& key) const {
  const auto& o = object();
  auto it = o.find(key);
  if (it == o.end()) throw std::runtime_error("JSON: no member \"" + key + "\"");
  return it->second;
}
bool JsonValue::has(const std::string& key) const {
  return type_ == Type::kObject && object_.count(key) > 0;
}

}  // namespace stewart
