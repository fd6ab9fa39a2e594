#include "common/util/json_reader.h"

#include <cstdlib>
#include <stdexcept>

namespace stewart {

class JsonParser {
 public:
  explicit JsonParser(std::string_view s) : s_(s) {}

  JsonValue ParseDocument() {
    JsonValue v = ParseValue(0);
    SkipSpace();
    if (i_ != s_.size()) Fail("trailing characters");
    return v;
  }

 private:
  [[noreturn]] void Fail(const std::string& what) const {
    throw std::runtime_error("JSON: " + what + " at byte " + std::to_string(i_));
  }
  void SkipSpace() {
    while (i_ < s_.size() &&
           (s_[i_] == ' ' || s_[i_] == '\n' || s_[i_] == '\t' || s_[i_] == '\r')) {
      ++i_;
    }
  }
  bool Consume(std::string_view word) {
    if (s_.substr(i_, word.size()) == word) {
      i_ += word.size();
      return true;
    }
    return false;
  }
  JsonValue ParseValue(int depth) {
    if (depth > 64) Fail("nesting too deep");
    SkipSpace();
    if (i_ >= s_.size()) Fail("unexpected end");
    JsonValue v;
    const char c = s_[i_];
    if (c == '{') {
      v.type_ = JsonValue::Type::kObject;
      ++i_;
      SkipSpace();
      if (i_ < s_.size() && s_[i_] == '}') {
        ++i_;
        return v;
      }
      for (;;) {
        SkipSpace();
        std::string key = ParseString();
        SkipSpace();
        if (i_ >= s_.size() || s_[i_] != ':') Fail("expected ':'");
        ++i_;
        v.object_[key] = ParseValue(depth + 1);
        SkipSpace();
        if (i_ < s_.size() && s_[i_] == ',') {
          ++i_;
          continue;
        }
        if (i_ < s_.size() && s_[i_] == '}') {
          ++i_;
          return v;
        }
        Fail("expected ',' or '}'");
      }
    }
    if (c == '[') {
      v.type_ = JsonValue::Type::kArray;
      ++i_;
      SkipSpace();
      if (i_ < s_.size() && s_[i_] == ']') {
        ++i_;
        return v;
      }
      for (;;) {
        v.array_.push_back(ParseValue(depth + 1));
        SkipSpace();
        if (i_ < s_.size() && s_[i_] == ',') {
          ++i_;
          continue;
        }
        if (i_ < s_.size() && s_[i_] == ']') {
          ++i_;
          return v;
        }
        Fail("expected ',' or ']'");
      }
    }
    if (c == '"') {
      v.type_ = JsonValue::Type::kString;
      v.string_ = ParseString();
      return v;
    }
    if (Consume("true")) {
      v.type_ = JsonValue::Type::kBool;
      v.bool_ = true;
      return v;
    }
    if (Consume("false")) {
      v.type_ = JsonValue::Type::kBool;
      return v;
    }
    if (Consume("null")) return v;
    const std::string rest(s_.substr(i_, std::min<std::size_t>(64, s_.size() - i_)));
    char* end = nullptr;
    const double d = std::strtod(rest.c_str(), &end);
    if (end == rest.c_str()) Fail("unexpected character");
    i_ += static_cast<std::size_t>(end - rest.c_str());
    v.type_ = JsonValue::Type::kNumber;
    v.number_ = d;
    return v;
  }
  std::string ParseString() {
    if (i_ >= s_.size() || s_[i_] != '"') Fail("expected a string");
    ++i_;
    std::string out;
    while (i_ < s_.size() && s_[i_] != '"') {
      char c = s_[i_++];
      if (c == '\\') {
        if (i_ >= s_.size()) Fail("bad escape");
        const char e = s_[i_++];
        switch (e) {
          case 'n':
            c = '\n';
            break;
          case 't':
            c = '\t';
            break;
          case 'r':
            c = '\r';
            break;
          case 'u': {
            if (s_.size() - i_ < 4) Fail("bad \\u escape");
            const auto code = std::strtoul(std::string(s_.substr(i_, 4)).c_str(), nullptr, 16);
            i_ += 4;
            c = code < 0x80 ? static_cast<char>(code) : '?';
            break;
          }
          default:
            c = e;
        }
      }
      out += c;
    }
    if (i_ >= s_.size()) Fail("unterminated string");
    ++i_;
    return out;
  }

  std::string_view s_;
  std::size_t i_ = 0;
};

JsonValue JsonValue::Parse(std::string_view text) { return JsonParser(text).ParseDocument(); }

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
