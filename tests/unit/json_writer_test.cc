#include "common/util/json_writer.h"

#include <array>
#include <cmath>

#include <gtest/gtest.h>

namespace stewart {
namespace {

TEST(JsonWriterTest, WritesNestedStructures) {
  JsonWriter w;
  w.BeginObject();
  w.Key("a").Value(1);
  w.Key("b").Array(std::array<double, 2>{0.5, -2.0});
  w.Key("c").BeginObject().Key("d").Value(true).Key("e").Value("x\"y\n").EndObject();
  w.Key("nan").Value(std::nan(""));
  w.EndObject();
  EXPECT_EQ(w.str(), R"({"a":1,"b":[0.5,-2],"c":{"d":true,"e":"x\"y\n"},"nan":null})");
}

TEST(JsonWriterTest, DoublesRoundTrip) {
  JsonWriter w;
  const double v = 0.1 + 0.2;
  w.Value(v);
  EXPECT_EQ(std::stod(w.str()), v);
}

}  // namespace
}  // namespace stewart
