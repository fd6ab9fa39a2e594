#pragma once

// A minimal streaming JSON writer for summaries (objects, arrays, numbers, strings, bools).
// Doubles are written with 17 significant digits so that a summary round-trips exactly;
// non-finite doubles are written as null (JSON has no NaN).

#include <string>
#include <string_view>
#include <vector>

namespace stewart {

class JsonWriter {
 public:
  JsonWriter& BeginObject();
  JsonWriter& EndObject();
  JsonWriter& BeginArray();
  JsonWriter& EndArray();
  JsonWriter& Key(std::string_view key);
  JsonWriter& Value(double v);
  JsonWriter& Value(long long v);
  JsonWriter& Value(int v) { return Value(static_cast<long long>(v)); }
  JsonWriter& Value(bool v);
  JsonWriter& Value(std::string_view v);
  JsonWriter& Value(const char* v) { return Value(std::string_view(v)); }
  // A value that is already JSON text (one complete value, e.g. another writer's str()).
  JsonWriter& Raw(std::string_view json);

  template <typename Vec>
  JsonWriter& Array(const Vec& v) {
    BeginArray();
    for (int i = 0; i < static_cast<int>(v.size()); ++i) Value(static_cast<double>(v[i]));
    return EndArray();
  }

  const std::string& str() const { return out_; }

 private:
  void Separate();
  std::string out_;
  std::vector<bool> first_;  // per open container: nothing written yet
  bool after_key_ = false;
};

// s as the inside of a JSON string: valid UTF-8 kept, bytes that are not replaced by U+FFFD.
std::string JsonEscape(std::string_view s);

}  // namespace stewart
