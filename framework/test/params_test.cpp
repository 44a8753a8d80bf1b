#include "fdi/params.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <map>
#include <random>
#include <string>
#include <string_view>
#include <vector>

namespace fdi {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;

// Levenshtein distance straight from its recursive definition.
std::size_t BruteForceLevenshtein(std::string_view a, std::string_view b) {
  if (a.empty()) return b.size();
  if (b.empty()) return a.size();
  const std::size_t substitute =
      BruteForceLevenshtein(a.substr(1), b.substr(1)) + (a.front() == b.front() ? 0 : 1);
  const std::size_t remove = BruteForceLevenshtein(a.substr(1), b) + 1;
  const std::size_t insert = BruteForceLevenshtein(a, b.substr(1)) + 1;
  return std::min({substitute, remove, insert});
}

std::string RandomWord(std::mt19937& rng, std::size_t max_length, std::string_view alphabet) {
  std::uniform_int_distribution<std::size_t> length(0, max_length);
  std::uniform_int_distribution<std::size_t> letter(0, alphabet.size() - 1);
  std::string word(length(rng), ' ');
  for (char& c : word) c = alphabet[letter(rng)];
  return word;
}

// ---- parse::Double ---------------------------------------------------------------------------

TEST(Params, ParseDoubleReadsPlainNumbersAndTrims) {
  EXPECT_EQ(parse::Double("2.5"), 2.5);
  EXPECT_EQ(parse::Double("-3"), -3.0);
  EXPECT_EQ(parse::Double(" \t1e-3 \r\n"), 1e-3);
  EXPECT_EQ(parse::Double("6.02E23"), 6.02e23);
  const auto zero = parse::Double("-0");
  ASSERT_TRUE(zero.has_value());
  EXPECT_TRUE(std::signbit(*zero));
}

TEST(Params, ParseDoubleAcceptsLeadingPlus) {
  EXPECT_EQ(parse::Double("+4.25"), 4.25);
  EXPECT_EQ(parse::Double(" +1e2"), 100.0);
  EXPECT_FALSE(parse::Double("+").has_value());
  EXPECT_FALSE(parse::Double("++1").has_value());
}

TEST(Params, ParseDoubleRejectsPlusFollowedByMinus) {
  EXPECT_FALSE(parse::Double("+-3").has_value());
}

TEST(Params, ParseDoubleRejectsTrailingGarbage) {
  for (const char* text : {"1.5x", "1.5 2", "3,5", "0x10", "1e", "- 1", "1_000"}) {
    SCOPED_TRACE(text);
    EXPECT_FALSE(parse::Double(text).has_value());
  }
}

TEST(Params, ParseDoubleRejectsInfNanAndOverflow) {
  for (const char* text :
       {"inf", "-inf", "+inf", "infinity", "INF", "nan", "-nan", "NaN", "1e400", "-1e400"}) {
    SCOPED_TRACE(text);
    EXPECT_FALSE(parse::Double(text).has_value());
  }
}

TEST(Params, ParseDoubleReadsUnderflowAsTheNearestDouble) {
  EXPECT_EQ(parse::Double("1e-400"), 0.0);
  EXPECT_EQ(parse::Double("-1e-400"), -0.0);
  EXPECT_EQ(parse::Double("+4.9e-324"), 4.9e-324);
  EXPECT_TRUE(std::signbit(*parse::Double("-1e-400")));
}

TEST(Params, ParseDoubleRejectsEmpty) {
  EXPECT_FALSE(parse::Double("").has_value());
  EXPECT_FALSE(parse::Double(" \t\n").has_value());
}

// ---- parse::Int ------------------------------------------------------------------------------

TEST(Params, ParseIntReadsIntegersAndTrims) {
  EXPECT_EQ(parse::Int("42"), 42);
  EXPECT_EQ(parse::Int("-42"), -42);
  EXPECT_EQ(parse::Int("+42"), 42);
  EXPECT_EQ(parse::Int(" 7\t"), 7);
  EXPECT_EQ(parse::Int("007"), 7);
}

TEST(Params, ParseIntReadsTheInt64Limits) {
  constexpr auto kMax = std::numeric_limits<std::int64_t>::max();
  constexpr auto kMin = std::numeric_limits<std::int64_t>::min();
  EXPECT_EQ(parse::Int(std::to_string(kMax)), kMax);
  EXPECT_EQ(parse::Int(std::to_string(kMin)), kMin);
  EXPECT_FALSE(parse::Int("9223372036854775808").has_value());
  EXPECT_FALSE(parse::Int("-9223372036854775809").has_value());
}

TEST(Params, ParseIntRejectsNonIntegers) {
  for (const char* text : {"", "  ", "+", "++1", "1.0", "1e3", "0x1", "12a", "- 1", "1 2", "inf"}) {
    SCOPED_TRACE(text);
    EXPECT_FALSE(parse::Int(text).has_value());
  }
}

TEST(Params, ParseIntRejectsPlusFollowedByMinus) {
  EXPECT_FALSE(parse::Int("+-3").has_value());
}

// ---- parse::Bool, Words, Trim ----------------------------------------------------------------

TEST(Params, ParseBoolReadsTheTrueAndFalseWords) {
  for (const char* text : {"true", "on", "yes", "1", " true "}) {
    SCOPED_TRACE(text);
    EXPECT_EQ(parse::Bool(text), true);
  }
  for (const char* text : {"false", "off", "no", "0", "\tno\n"}) {
    SCOPED_TRACE(text);
    EXPECT_EQ(parse::Bool(text), false);
  }
}

TEST(Params, ParseBoolRejectsOtherWords) {
  for (const char* text : {"", "2", "maybe", "truee", "y", "01", "-1"}) {
    SCOPED_TRACE(text);
    EXPECT_FALSE(parse::Bool(text).has_value());
  }
}

TEST(Params, ParseWordsSplitsOnAnyWhitespace) {
  EXPECT_THAT(parse::Words("  theta_m \t Y_m\nU_m[-25]  "),
              ElementsAre("theta_m", "Y_m", "U_m[-25]"));
  EXPECT_THAT(parse::Words("one"), ElementsAre("one"));
  EXPECT_TRUE(parse::Words("").empty());
  EXPECT_TRUE(parse::Words(" \t\r\n ").empty());
}

TEST(Params, ParseTrimRemovesOuterWhitespaceOnly) {
  EXPECT_EQ(parse::Trim(" \t\r\n a  b \n"), "a  b");
  EXPECT_EQ(parse::Trim("abc"), "abc");
  EXPECT_EQ(parse::Trim(""), "");
  EXPECT_EQ(parse::Trim(" \t \r\n"), "");
  EXPECT_EQ(parse::Trim("x"), "x");
}

// ---- EditDistance, Format --------------------------------------------------------------------

TEST(Params, EditDistanceOfKnownPairs) {
  EXPECT_EQ(parse::EditDistance("kitten", "sitting"), 3u);
  EXPECT_EQ(parse::EditDistance("", "abc"), 3u);
  EXPECT_EQ(parse::EditDistance("abc", ""), 3u);
  EXPECT_EQ(parse::EditDistance("", ""), 0u);
  EXPECT_EQ(parse::EditDistance("windw", "window"), 1u);
  EXPECT_EQ(parse::EditDistance("same", "same"), 0u);
}

TEST(Params, EditDistanceMatchesBruteForceOnRandomWords) {
  std::mt19937 rng(12345);
  for (int i = 0; i < 2000; ++i) {
    const std::string a = RandomWord(rng, 6, "abc");
    const std::string b = RandomWord(rng, 6, "abcd");
    SCOPED_TRACE("'" + a + "' vs '" + b + "'");
    const std::size_t expected = BruteForceLevenshtein(a, b);
    EXPECT_EQ(parse::EditDistance(a, b), expected);
    EXPECT_EQ(parse::EditDistance(b, a), expected);
  }
}

TEST(Params, FormatRoundTripsRandomDoublesBitExactly) {
  std::mt19937_64 rng(987654321);
  std::uniform_real_distribution<double> uniform(-1e6, 1e6);
  int checked = 0;
  for (int i = 0; i < 20000; ++i) {
    // Alternate between arbitrary bit patterns (all magnitudes, subnormals) and ordinary values.
    const double value = (i % 2 == 0) ? std::bit_cast<double>(rng()) : uniform(rng);
    if (!std::isfinite(value)) continue;
    ++checked;
    const std::string text = parse::Format(value);
    const auto back = parse::Double(text);
    ASSERT_TRUE(back.has_value()) << text;
    ASSERT_EQ(std::bit_cast<std::uint64_t>(*back), std::bit_cast<std::uint64_t>(value)) << text;
    // Never longer than the 17 significant digits that always suffice.
    char longest[40];
    std::snprintf(longest, sizeof longest, "%.17g", value);
    EXPECT_LE(text.size(), std::string(longest).size()) << text << " vs " << longest;
  }
  EXPECT_GT(checked, 19000);
}

TEST(Params, FormatWritesShortestDecimal) {
  EXPECT_EQ(parse::Format(0.1), "0.1");
  EXPECT_EQ(parse::Format(-2.5), "-2.5");
  EXPECT_EQ(parse::Format(100.0), "100");
  EXPECT_EQ(parse::Format(0.0), "0");
  EXPECT_EQ(parse::Format(1.0 / 3.0), "0.3333333333333333");
}

// ---- ParamSpec::Check and Expected -----------------------------------------------------------

ParamSpec Spec(ParamType type) {
  return ParamSpec("p", type, std::nullopt, false, "", "help");
}

TEST(Params, CheckDouble) {
  const ParamSpec s = Spec(ParamType::kDouble);
  EXPECT_EQ(s.Check("1.5"), "");
  EXPECT_EQ(s.Check(" -2e3 "), "");
  EXPECT_EQ(s.Check("x"), "a number");
  EXPECT_EQ(s.Check(""), "a number");
  EXPECT_EQ(s.Check("nan"), "a number");
}

TEST(Params, CheckInt) {
  const ParamSpec s = Spec(ParamType::kInt);
  EXPECT_EQ(s.Check("3"), "");
  EXPECT_EQ(s.Check("-3"), "");
  EXPECT_EQ(s.Check("3.5"), "an integer");
  EXPECT_EQ(s.Check("3.0"), "an integer");
  EXPECT_EQ(s.Check(""), "an integer");
}

TEST(Params, CheckBool) {
  const ParamSpec s = Spec(ParamType::kBool);
  EXPECT_EQ(s.Check("yes"), "");
  EXPECT_EQ(s.Check("off"), "");
  EXPECT_EQ(s.Check("maybe"), "true or false");
}

TEST(Params, CheckString) {
  const ParamSpec s = Spec(ParamType::kString);
  EXPECT_EQ(s.Check("word"), "");
  EXPECT_EQ(s.Check(""), "a word");
  EXPECT_EQ(s.Check("  "), "a word");
}

TEST(Params, CheckListAcceptsAnything) {
  const ParamSpec s = Spec(ParamType::kList);
  EXPECT_EQ(s.Check(""), "");
  EXPECT_EQ(s.Check("a b c"), "");
  EXPECT_EQ(s.Check("U_m[-25] Y_m"), "");
}

TEST(Params, CheckPath) {
  const ParamSpec s = Spec(ParamType::kPath);
  EXPECT_EQ(s.Check("data/x.csv"), "");
  EXPECT_EQ(s.Check("/abs"), "");
  EXPECT_EQ(s.Check(""), "a file path");
  EXPECT_EQ(s.Check(" \t"), "a file path");
}

TEST(Params, MinAndMaxAreInclusive) {
  ParamSpec s = Spec(ParamType::kDouble);
  s.Min(0).Max(1);
  EXPECT_EQ(s.Check("0"), "");
  EXPECT_EQ(s.Check("1"), "");
  EXPECT_EQ(s.Check("0.5"), "");
  EXPECT_EQ(s.Check("-1e-300"), "a number in [0, 1]");
  EXPECT_EQ(s.Check("1.0000000000000002"), "a number in [0, 1]");
  EXPECT_EQ(s.min(), 0.0);
  EXPECT_EQ(s.max(), 1.0);
}

TEST(Params, IntegerBoundsAreInclusive) {
  ParamSpec s = Spec(ParamType::kInt);
  s.Min(1).Max(10);
  EXPECT_EQ(s.Check("1"), "");
  EXPECT_EQ(s.Check("10"), "");
  EXPECT_EQ(s.Check("0"), "an integer in [1, 10]");
  EXPECT_EQ(s.Check("11"), "an integer in [1, 10]");
}

TEST(Params, ExpectedNamesOneSidedBounds) {
  ParamSpec low = Spec(ParamType::kDouble);
  low.Min(0);
  EXPECT_EQ(low.Expected(), "a number >= 0");
  EXPECT_EQ(low.Check("-0.5"), "a number >= 0");
  ParamSpec high = Spec(ParamType::kDouble);
  high.Max(2.5);
  EXPECT_EQ(high.Expected(), "a number <= 2.5");
  EXPECT_EQ(high.Check("3"), "a number <= 2.5");
  EXPECT_EQ(high.Check("-1e300"), "");
}

TEST(Params, ChoicesAreEnforced) {
  ParamSpec s = Spec(ParamType::kString);
  s.Choices({"offset", "loss"});
  EXPECT_EQ(s.Check("offset"), "");
  EXPECT_EQ(s.Check(" loss "), "");
  const std::string problem = s.Check("gain");
  EXPECT_THAT(problem, HasSubstr("one of:"));
  EXPECT_THAT(problem, HasSubstr("offset"));
  EXPECT_THAT(problem, HasSubstr("loss"));
  EXPECT_EQ(problem, s.Expected());
  EXPECT_THAT(s.choices(), ElementsAre("offset", "loss"));
}

TEST(Params, ParamTypeNames) {
  EXPECT_STREQ(ParamTypeName(ParamType::kDouble), "number");
  EXPECT_STREQ(ParamTypeName(ParamType::kInt), "integer");
  EXPECT_STREQ(ParamTypeName(ParamType::kBool), "bool");
  EXPECT_STREQ(ParamTypeName(ParamType::kString), "string");
  EXPECT_STREQ(ParamTypeName(ParamType::kList), "list");
  EXPECT_STREQ(ParamTypeName(ParamType::kPath), "path");
}

// ---- ParamSchema -----------------------------------------------------------------------------

TEST(Params, SchemaAddDeclaresTypeDefaultUnitAndHelp) {
  ParamSchema s;
  s.Add("k", 0.25, "1", "Factor");
  s.Add("n", 3, "samples", "Count");
  s.Add("flag", true, "", "Flag");
  s.Add("mode", "fast", "", "Mode");
  s.Add("inputs", ParamType::kList, "a b", "", "Inputs").Repeatable();
  ASSERT_EQ(s.specs().size(), 5u);
  const ParamSpec* k = s.Find("k");
  ASSERT_NE(k, nullptr);
  EXPECT_EQ(k->type(), ParamType::kDouble);
  EXPECT_EQ(k->default_value(), "0.25");
  EXPECT_EQ(k->unit(), "1");
  EXPECT_EQ(k->help(), "Factor");
  EXPECT_FALSE(k->required());
  EXPECT_FALSE(k->repeatable());
  EXPECT_EQ(s.Find("n")->type(), ParamType::kInt);
  EXPECT_EQ(s.Find("n")->default_value(), "3");
  EXPECT_EQ(s.Find("flag")->type(), ParamType::kBool);
  EXPECT_EQ(s.Find("flag")->default_value(), "true");
  EXPECT_EQ(s.Find("mode")->type(), ParamType::kString);
  EXPECT_EQ(s.Find("mode")->default_value(), "fast");
  EXPECT_EQ(s.Find("inputs")->type(), ParamType::kList);
  EXPECT_EQ(s.Find("inputs")->default_value(), "a b");
  EXPECT_TRUE(s.Find("inputs")->repeatable());
  EXPECT_EQ(s.Find("missing"), nullptr);
  EXPECT_EQ(s.specs()[0].name(), "k");
  EXPECT_EQ(s.specs()[4].name(), "inputs");
}

TEST(Params, SchemaRequiredAndOptionalHaveNoDefault) {
  ParamSchema s;
  s.Required("residual", ParamType::kString, "", "The residual");
  s.Optional("file", ParamType::kPath, "", "A file");
  EXPECT_TRUE(s.Find("residual")->required());
  EXPECT_FALSE(s.Find("residual")->default_value().has_value());
  EXPECT_FALSE(s.Find("file")->required());
  EXPECT_FALSE(s.Find("file")->default_value().has_value());
  EXPECT_EQ(s.Find("file")->type(), ParamType::kPath);
}

TEST(Params, SuggestNamesTheNearestKey) {
  ParamSchema s;
  s.Add("window", 10, "", "");
  s.Add("gain", 0.5, "", "");
  s.Add("threshold", 1.0, "", "");
  EXPECT_EQ(s.Suggest("windw"), "window");
  EXPECT_EQ(s.Suggest("windows"), "window");
  EXPECT_EQ(s.Suggest("gan"), "gain");
  EXPECT_EQ(s.Suggest("treshold"), "threshold");
  EXPECT_EQ(s.Suggest("gain"), "gain");
}

TEST(Params, SuggestNothingWhenNoKeyIsClose) {
  ParamSchema s;
  s.Add("window", 10, "", "");
  s.Add("gain", 0.5, "", "");
  EXPECT_EQ(s.Suggest("zzzzzzzz"), "");
  EXPECT_EQ(s.Suggest("residual"), "");
  EXPECT_EQ(ParamSchema().Suggest("window"), "");
}

TEST(Params, SuggestionIsAlwaysANearestKey) {
  ParamSchema s;
  const std::vector<std::string> names = {"abc", "bad", "cabd", "dd", "abcda"};
  for (const auto& name : names) s.Add(name, 1.0, "", "");
  std::mt19937 rng(777);
  int suggested = 0;
  for (int i = 0; i < 500; ++i) {
    const std::string unknown = RandomWord(rng, 5, "abcd");
    const std::string suggestion = s.Suggest(unknown);
    if (suggestion.empty()) continue;
    ++suggested;
    SCOPED_TRACE(unknown + " -> " + suggestion);
    const std::size_t distance = BruteForceLevenshtein(unknown, suggestion);
    for (const auto& name : names) EXPECT_LE(distance, BruteForceLevenshtein(unknown, name));
  }
  EXPECT_GT(suggested, 0);
}

// ---- Params ----------------------------------------------------------------------------------

ParamSchema GetterSchema() {
  ParamSchema s;
  s.Add("x", 1.0, "", "");
  s.Add("n", 1, "", "");
  s.Add("flag", true, "", "");
  s.Add("mode", "a", "", "");
  s.Add("inputs", ParamType::kList, "", "", "");
  s.Add("file", ParamType::kPath, "f", "", "");
  s.Add("gate", ParamType::kString, "g", "", "").Repeatable();
  s.Optional("note", ParamType::kString, "", "");
  s.Optional("empty", ParamType::kString, "", "");
  return s;
}

TEST(Params, GettersReadTypedValues) {
  const ParamSchema schema = GetterSchema();
  const Params p("model.speed", "mlp", &schema,
                 {{"x", {"-2.5e-3"}},
                  {"n", {"+12"}},
                  {"flag", {"off"}},
                  {"mode", {"exact"}},
                  {"inputs", {" theta_m  U_m[-25] "}},
                  {"file", {"/data/x.csv"}},
                  {"gate", {"g1", "g2", "g3"}}});
  EXPECT_EQ(p.section(), "model.speed");
  EXPECT_EQ(p.plugin(), "mlp");
  EXPECT_EQ(p.GetDouble("x"), -2.5e-3);
  EXPECT_EQ(p.GetInt("n"), 12);
  EXPECT_FALSE(p.GetBool("flag"));
  EXPECT_EQ(p.GetString("mode"), "exact");
  EXPECT_THAT(p.GetList("inputs"), ElementsAre("theta_m", "U_m[-25]"));
  EXPECT_EQ(p.GetPath("file"), std::filesystem::path("/data/x.csv"));
  EXPECT_THAT(p.GetAll("gate"), ElementsAre("g1", "g2", "g3"));
}

TEST(Params, GettersReadTheLastValue) {
  const ParamSchema schema = GetterSchema();
  const Params p("s", "", &schema, {{"gate", {"g1", "g2"}}, {"n", {"1", "2"}}});
  EXPECT_EQ(p.GetString("gate"), "g2");
  EXPECT_EQ(p.GetInt("n"), 2);
}

TEST(Params, HasTellsWhetherAnOptionalIsSet) {
  const ParamSchema schema = GetterSchema();
  const Params p("s", "", &schema, {{"x", {"1"}}, {"empty", {}}});
  EXPECT_TRUE(p.Has("x"));
  EXPECT_FALSE(p.Has("note"));
  EXPECT_FALSE(p.Has("empty"));
  EXPECT_FALSE(p.Has("undeclared"));
  EXPECT_TRUE(p.GetAll("note").empty());
}

TEST(Params, ValuesHoldsEveryKey) {
  const ParamSchema schema = GetterSchema();
  const std::map<std::string, std::vector<std::string>> values = {{"x", {"1"}},
                                                                  {"gate", {"a", "b"}}};
  const Params p("s", "", &schema, values);
  EXPECT_EQ(p.values(), values);
}

}  // namespace
}  // namespace fdi
