// JsonValue on what an adversary or a careless writer puts in a file: every escape decoded
// (\b and \f are control characters, \u beyond ASCII is UTF-8, surrogate pairs), no NaN,
// infinity, hex or out-of-range numbers, no trailing garbage, nesting bounded; and whatever
// JsonWriter writes, invalid UTF-8 and control characters included, parses back.

#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "common/util/json_reader.h"
#include "common/util/json_writer.h"

namespace stewart {
namespace {

TEST(JsonReaderTest, DecodesEveryEscape) {
  const JsonValue v = JsonValue::Parse(
      R"({"s":"a\bb\fc\nd\re\tf\"g\\h\/i","u":"\u00e9\u20ac","pair":"\ud83d\ude00"})");
  EXPECT_EQ(v["s"].string(), std::string("a\bb\fc\nd\re\tf\"g\\h/i"));
  EXPECT_EQ(v["u"].string(), "\xc3\xa9\xe2\x82\xac");  // é €
  EXPECT_EQ(v["pair"].string(), "\xf0\x9f\x98\x80");   // U+1F600
}

TEST(JsonReaderTest, NumbersAndStructures) {
  const JsonValue v = JsonValue::Parse(
      " {\"i\": -12, \"big\": 18446744073709551615, \"f\": 2.5e-3, \"t\": true, \"n\": null,"
      " \"a\": [1, [2, {}]], \"dup\": 1, \"dup\": 2} ");
  EXPECT_EQ(v["i"].number(), -12.0);
  EXPECT_EQ(v["big"].number(), 18446744073709551615.0);
  EXPECT_EQ(v["f"].number(), 2.5e-3);
  EXPECT_TRUE(v["t"].boolean());
  EXPECT_TRUE(v["n"].is_null());
  ASSERT_EQ(v["a"].array().size(), 2u);
  EXPECT_EQ(v["a"].array()[1].array()[0].number(), 2.0);
  EXPECT_EQ(v["dup"].number(), 2.0);  // the last of a repeated key
  EXPECT_FALSE(v.has("missing"));
  EXPECT_THROW(v["missing"], std::runtime_error);
  EXPECT_THROW(v["i"].string(), std::runtime_error);
}

TEST(JsonReaderTest, RefusesWhatIsNotJson) {
  for (const char* bad :
       {"",          "{",           "[1,]",          "{\"a\":1,}",     "nan",
        "NaN",       "inf",         "-Infinity",     "0x10",           "01",
        "1e400",     "-1e999",      "{\"a\":1} x",   "\"unterminated", "\"bad \\q escape\"",
        "\"\\u12\"", "\"\\ud800\"", "\"ctrl \x01\"", "\"\xff\xfe\"",   "{'a':1}",
        "[1 2]",     "tru"}) {
    EXPECT_THROW(JsonValue::Parse(bad), std::runtime_error) << bad;
  }
  // Nesting: 64 levels are a document, 65 are refused (the tree is built recursively).
  const std::string deep64 = std::string(64, '[') + std::string(64, ']');
  const std::string deep65 = std::string(65, '[') + std::string(65, ']');
  EXPECT_NO_THROW(JsonValue::Parse(deep64));
  EXPECT_THROW(JsonValue::Parse(deep65), std::runtime_error);
  EXPECT_THROW(JsonValue::Parse(std::string(100000, '[')), std::runtime_error);
  try {
    JsonValue::Parse("{\"a\": tru}");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("column"), std::string::npos) << e.what();
  }
}

TEST(JsonReaderTest, WhatTheWriterWritesParsesBack) {
  // Every byte value in a string, valid multi-byte UTF-8 among them.
  std::string all;
  for (int c = 1; c < 256; ++c) all += static_cast<char>(c);
  all += "\xc3\xa9";
  JsonWriter w;
  w.BeginObject().Key("all").Value(all).Key("key \x01\xff").Value(1).EndObject();
  const JsonValue v = JsonValue::Parse(w.str());
  const std::string& back = v["all"].string();
  // ASCII and valid UTF-8 come back as they were; each byte that is not UTF-8, as U+FFFD.
  EXPECT_EQ(back.substr(0, 127), all.substr(0, 127));
  EXPECT_EQ(back.substr(back.size() - 2), "\xc3\xa9");
  EXPECT_NE(back.find("\xef\xbf\xbd"), std::string::npos);
  EXPECT_TRUE(v.has("key \x01\xef\xbf\xbd"));
}

}  // namespace
}  // namespace stewart
