#pragma once

// JSON documents (the project's summaries and statistics files: launcher, tests, telemetry
// tools) as a tree, parsed by nlohmann-json. Numbers are doubles (a number beyond a double's
// range is an error); nesting deeper than 64 is an error; errors throw std::runtime_error
// saying where.

#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace stewart {

class JsonValue {
 public:
  enum class Type { kNull, kBool, kNumber, kString, kArray, kObject };

  static JsonValue Parse(std::string_view text);

  Type type() const { return type_; }
  bool is_null() const { return type_ == Type::kNull; }
  double number() const;
  bool boolean() const;
  const std::string& string() const;
  const std::vector<JsonValue>& array() const;
  const std::map<std::string, JsonValue>& object() const;
  // Member access; throws when missing or not an object.
  const JsonValue& operator[](const std::string& key) const;
  bool has(const std::string& key) const;

 private:
  friend class JsonParser;
  Type type_ = Type::kNull;
  double number_ = 0.0;
  bool bool_ = false;
  std::string string_;
  std::vector<JsonValue> array_;
  std::map<std::string, JsonValue> object_;
};

}  // namespace stewart
