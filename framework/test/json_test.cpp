// Tests of the strict JSON reading the model and shard files share: what ParseJson refuses that
// nlohmann::json::parse takes, and the typed values that refuse what get<T>() would convert.

#include "fdi/json.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <functional>
#include <limits>
#include <string>

#include "fdi/error.hpp"
#include "fdi_test_support.hpp"

namespace fdi {
namespace {

using ::fdi::test::ErrorOf;
using ::testing::StartsWith;
using namespace std::string_literals;

TEST(Json, ParseJsonRefusesWhatAStrictReaderRefuses) {
  struct Case {
    std::string text;
    std::string message;  // the start of it
  };
  std::string deep;
  for (int i = 0; i <= kMaxJsonDepth; ++i) deep += "[";
  const Case cases[] = {
      {R"({"a": 1, "b": 2, "a": 3})",
       "f.json is not valid JSON: the key 'a' is given twice in one object."},
      {R"({"x": [{"k": 1, "k": 1}]})",
       "f.json is not valid JSON: the key 'k' is given twice in one object."},
      {deep, "f.json is not valid JSON: it nests deeper than 64 levels."},
      {R"({"a": 1} x)", "f.json is not valid JSON: [json.exception.parse_error.101]"},
      {"{\"a\": \"\xff\"}", "f.json is not valid JSON: [json.exception.parse_error.101]"},
      {"{\"a\": 1}\0{\"b\": 2}"s,
       "f.json is not valid JSON: it holds a NUL byte (\\x00) at byte 9."},
      {R"({"a": 1,})", "f.json is not valid JSON: [json.exception.parse_error.101]"},
      {"{\"a\": 1} // note", "f.json is not valid JSON: [json.exception.parse_error.101]"},
      {"[1e400]",
       "f.json is not valid JSON: [json.exception.out_of_range.406] number overflow parsing "
       "'1e400'"},
  };
  for (const Case& c : cases) {
    EXPECT_THAT(ErrorOf([&] { ParseJson(c.text, "f.json"); }), StartsWith(c.message)) << c.text;
  }
  // The same key in two objects, and a nesting at the limit, are fine.
  EXPECT_EQ(ParseJson(R"({"a": {"k": 1}, "b": {"k": 2}})", "f.json")["b"]["k"], 2);
  EXPECT_NO_THROW(ParseJson(deep.substr(1) + std::string(kMaxJsonDepth, ']'), "f.json"));
}

TEST(Json, ParseJsonShowsTheBytesOfABadTokenEscaped) {
  EXPECT_THAT(ErrorOf([] { ParseJson("{\"a\": \"\xff\"}", "f.json"); }),
              ::testing::EndsWith("ill-formed UTF-8 byte; last read: '\"\\xff'"));
}

TEST(Json, TypedValuesRefuseWhatGetWouldConvert) {
  nlohmann::json j = nlohmann::json::parse(
      R"({"b": true, "f": 2.5, "two": 2.0, "neg": -1, "big": 18446744073709551615,
          "s": "7", "n": 3, "o": {"k": 1}})");
  j["inf"] = std::numeric_limits<double>::infinity();
  struct Case {
    std::function<void()> read;
    std::string message;
  };
  const Case cases[] = {
      {[&] { JsonInt(j["b"], "b"); }, "'b' holds true, not an integer"},
      {[&] { JsonInt(j["f"], "f"); }, "'f' holds 2.5, not an integer"},
      {[&] { JsonInt(j["two"], "two"); }, "'two' holds 2.0, not an integer"},
      {[&] { JsonInt(j["big"], "big"); }, "'big' holds 18446744073709551615, not an integer"},
      {[&] { JsonInt(j["n"], "n", 4, 10); }, "'n' holds 3, not an integer in [4, 10]"},
      {[&] { JsonInt(j["neg"], "neg", 0); }, "'neg' holds -1, not an integer >= 0"},
      {[&] { JsonUnsigned(j["neg"], "neg"); }, "'neg' holds -1, not an integer >= 0"},
      {[&] { JsonUnsigned(j["s"], "s"); }, "'s' holds \"7\", not an integer >= 0"},
      {[&] { JsonNumber(j["b"], "b"); }, "'b' holds true, not a finite number"},
      {[&] { JsonNumber(j["inf"], "inf"); }, "'inf' holds null, not a finite number"},
      {[&] { JsonNumber(j["neg"], "neg", 0.0); }, "'neg' holds -1, not a finite number >= 0"},
      {[&] { JsonBool(j["n"], "n"); }, "'n' holds 3, not true or false"},
      {[&] { JsonString(j["n"], "n"); }, "'n' holds 3, not a string"},
      {[&] { JsonArray(j["o"], "o"); }, "'o' holds {\"k\":1}, not an array"},
      {[&] { JsonAt(j, "", "missing"); }, "the top level has no key 'missing'"},
      {[&] { JsonAt(j["o"], "o", "x"); }, "'o' has no key 'x'"},
      {[&] { JsonAt(j["n"], "n", "x"); }, "'n' holds 3, not an object"},
  };
  for (const Case& c : cases) EXPECT_EQ(ErrorOf(c.read), c.message);
  EXPECT_EQ(JsonInt(j["n"], "n", 3, 3), 3);
  EXPECT_EQ(JsonUnsigned(j["big"], "big"), 18446744073709551615u);
  EXPECT_EQ(JsonUnsigned(nlohmann::json(std::int64_t{5}), "five"), 5u);
  EXPECT_EQ(JsonNumber(j["n"], "n"), 3.0);
  EXPECT_EQ(JsonString(j["s"], "s"), "7");
  EXPECT_EQ(JsonAt(j["o"], "o", "k"), 1);
  EXPECT_EQ(JsonPath("", "a"), "a");
  EXPECT_EQ(JsonPath("jobs[2]", "seed"), "jobs[2].seed");
}

TEST(Json, JsonShownCutsLongValues) {
  std::string shown = "[";
  for (int i = 0; i < 31; ++i) shown += "1,";
  EXPECT_EQ(JsonShown(nlohmann::json::array_t(100, 1)), shown + "1...");
}

}  // namespace
}  // namespace fdi
