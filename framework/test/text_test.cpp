// Tests of the text helpers every parser shares: how messages show input bytes (Printable,
// Quote) and the rule each line of a text input keeps (LineProblem).

#include "fdi/text.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>

namespace fdi {
namespace {

using namespace std::string_literals;

TEST(Text, PrintableEscapesEveryByteThatIsNotPrintableText) {
  struct Case {
    std::string text;
    std::string shown;
  };
  const Case cases[] = {
      {"plain text, 'quotes' too", "plain text, 'quotes' too"},
      {"a\0b"s, "a\\x00b"},
      {"tab\there", "tab\\there"},
      {"two\nlines\r", "two\\nlines\\r"},
      {"\x1b[31mred", "\\x1b[31mred"},
      {"del\x7f", "del\\x7f"},
      {"caf\xC3\xA9 \xE2\x82\xAC \xF0\x9F\x98\x80", "caf\xC3\xA9 \xE2\x82\xAC \xF0\x9F\x98\x80"},
      {"bad \xff byte", "bad \\xff byte"},
      {"cut \xC3", "cut \\xc3"},
      {"overlong \xC0\xAF", "overlong \\xc0\\xaf"},
      {"surrogate \xED\xA0\x80", "surrogate \\xed\\xa0\\x80"},
      {"above U+10FFFF \xF4\x90\x80\x80", "above U+10FFFF \\xf4\\x90\\x80\\x80"},
      {"C1 \xC2\x85", "C1 \\u0085"},
      {"\xEF\xBB\xBF"
       "bom",
       "\\uFEFFbom"},
      {"abc\xE2\x80\xAE", "abc\\u202E"},
  };
  for (const Case& c : cases) {
    EXPECT_EQ(Printable(c.text), c.shown) << c.shown;
  }
}

TEST(Text, PrintableCutsLongTextAtACharacterBoundary) {
  EXPECT_EQ(Printable("abcdef", 4), "abcd...");
  EXPECT_EQ(Printable("abcd", 4), "abcd");
  // The two bytes of e-acute are not split.
  EXPECT_EQ(Printable("abc\xC3\xA9", 4), "abc...");
  EXPECT_EQ(Printable(std::string(1000, 'x')).size(), kQuotedBytes + 3);
}

TEST(Text, QuoteWritesPrintableBetweenSingleQuotes) {
  EXPECT_EQ(Quote("a\0b"s), "'a\\x00b'");
  EXPECT_EQ(Quote(""), "''");
}

TEST(Text, LineProblemNamesTheFirstBadByteAndItsColumn) {
  struct Case {
    std::string line;
    std::string problem;
  };
  const Case cases[] = {
      {"key = value\twith a tab", ""},
      {"caf\xC3\xA9 = \xE2\x82\xAC", ""},
      {"", ""},
      {"ab\0c"s, "holds a NUL byte (\\x00) at column 3"},
      {"a = 1\r2",
       "holds a carriage return (\\r) at column 6 that does not end the line (lines end in LF "
       "or CR LF)"},
      {"\x1b[0m", "holds the control character \\x1b at column 1"},
      {"x\x7f", "holds the control character \\x7f at column 2"},
      {"\xC2\x85", "holds the control character \\u0085 at column 1"},
      {"a\xff", "is not valid UTF-8 at column 2 (byte \\xff)"},
      {"a\xE2\x82", "is not valid UTF-8 at column 2 (byte \\xe2)"},
      {"\xEF\xBB\xBF[run]", ""},
  };
  for (const Case& c : cases) {
    EXPECT_EQ(LineProblem(c.line), c.problem) << Printable(c.line);
  }
}

TEST(Text, StripBomRemovesOnlyALeadingMark) {
  EXPECT_EQ(StripBom("\xEF\xBB\xBF[run]"), "[run]");
  EXPECT_EQ(StripBom("[run]\xEF\xBB\xBF"), "[run]\xEF\xBB\xBF");
  EXPECT_EQ(StripBom("\xEF\xBB"), "\xEF\xBB");
}

TEST(Text, ByteSizeWritesWholeUnits) {
  EXPECT_EQ(ByteSize(16u << 20), "16 MiB");
  EXPECT_EQ(ByteSize(64u << 10), "64 KiB");
  EXPECT_EQ(ByteSize(1ull << 30), "1 GiB");
  EXPECT_EQ(ByteSize(1000), "1000 bytes");
  EXPECT_EQ(ByteSize((1u << 20) + 1), "1048577 bytes");
}

}  // namespace
}  // namespace fdi
