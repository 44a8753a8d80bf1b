#include "fdi/csv.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "fdi/error.hpp"
#include "fdi_test_support.hpp"

namespace fdi {
namespace {

using ::fdi::test::ReadText;
using ::fdi::test::TempDir;
using ::testing::HasSubstr;
using namespace std::string_literals;

constexpr std::size_t kBufferSize = std::size_t{1} << 20;  // CsvReader's buffer.

void WriteFile(const std::filesystem::path& path, const std::string& content) {
  std::ofstream out(path, std::ios::binary);
  out << content;
  ASSERT_TRUE(out.good()) << path;
}

// The message of the DataError that reading all of `path` throws, or "" when none is thrown.
std::string ReadError(const std::filesystem::path& path) {
  try {
    CsvReader reader(path);
    std::vector<double> values(reader.header().size());
    while (reader.Next(values)) {
    }
  } catch (const DataError& error) {
    return error.what();
  }
  return "";
}

// The DataError message for a file with header "a,b,c" and then `rows`.
std::string RowError(const TempDir& dir, const std::string& rows) {
  const std::filesystem::path path = dir / "in.csv";
  WriteFile(path, "a,b,c\n" + rows);
  return ReadError(path);
}

// --- CsvReader --------------------------------------------------------------------------------

TEST(CsvReader, ReadsHeaderAndRows) {
  TempDir dir;
  const auto path = dir / "in.csv";
  WriteFile(path, "time, speed ,x\n0,1.5,-2\n 0.25 , 1e3,  -0.125\n");
  CsvReader reader(path);
  EXPECT_EQ(reader.file(), path);
  EXPECT_EQ(reader.header(), (std::vector<std::string>{"time", "speed", "x"}));
  EXPECT_EQ(reader.line(), 1);
  std::vector<double> values(3);
  ASSERT_TRUE(reader.Next(values));
  EXPECT_EQ(values, (std::vector<double>{0, 1.5, -2}));
  EXPECT_EQ(reader.line(), 2);
  ASSERT_TRUE(reader.Next(values));
  EXPECT_EQ(values, (std::vector<double>{0.25, 1000, -0.125}));
  EXPECT_EQ(reader.line(), 3);
  EXPECT_FALSE(reader.Next(values));
  EXPECT_FALSE(reader.Next(values));
  EXPECT_EQ(reader.line(), 3);
}

TEST(CsvReader, ReadsHeaderOnlyFile) {
  TempDir dir;
  const auto path = dir / "in.csv";
  WriteFile(path, "a,b\n");
  CsvReader reader(path);
  EXPECT_EQ(reader.header(), (std::vector<std::string>{"a", "b"}));
  std::vector<double> values(2);
  EXPECT_FALSE(reader.Next(values));
  EXPECT_EQ(reader.line(), 1);
}

TEST(CsvReader, AcceptsCrlfLineEnds) {
  TempDir dir;
  const auto path = dir / "in.csv";
  WriteFile(path, "a,b\r\n1,2\r\n3,4\r\n");
  CsvReader reader(path);
  EXPECT_EQ(reader.header(), (std::vector<std::string>{"a", "b"}));
  std::vector<double> values(2);
  ASSERT_TRUE(reader.Next(values));
  EXPECT_EQ(values, (std::vector<double>{1, 2}));
  ASSERT_TRUE(reader.Next(values));
  EXPECT_EQ(values, (std::vector<double>{3, 4}));
  EXPECT_FALSE(reader.Next(values));
}

TEST(CsvReader, AcceptsMissingFinalNewline) {
  TempDir dir;
  const auto path = dir / "in.csv";
  WriteFile(path, "a,b\n1,2\n3,4");
  CsvReader reader(path);
  std::vector<double> values(2);
  ASSERT_TRUE(reader.Next(values));
  ASSERT_TRUE(reader.Next(values));
  EXPECT_EQ(values, (std::vector<double>{3, 4}));
  EXPECT_EQ(reader.line(), 3);
  EXPECT_FALSE(reader.Next(values));
}

TEST(CsvReader, AcceptsHeaderWithoutNewline) {
  TempDir dir;
  const auto path = dir / "in.csv";
  WriteFile(path, "a,b");
  CsvReader reader(path);
  EXPECT_EQ(reader.header(), (std::vector<std::string>{"a", "b"}));
  std::vector<double> values(2);
  EXPECT_FALSE(reader.Next(values));
}

TEST(CsvReader, SkipsBlankLines) {
  TempDir dir;
  const auto path = dir / "in.csv";
  WriteFile(path, "a,b\n\n1,2\n   \n\r\n3,4\n\n \t\n\n");
  CsvReader reader(path);
  std::vector<double> values(2);
  ASSERT_TRUE(reader.Next(values));
  EXPECT_EQ(values, (std::vector<double>{1, 2}));
  EXPECT_EQ(reader.line(), 3);
  ASSERT_TRUE(reader.Next(values));
  EXPECT_EQ(values, (std::vector<double>{3, 4}));
  EXPECT_EQ(reader.line(), 6);
  EXPECT_FALSE(reader.Next(values));
  EXPECT_EQ(reader.line(), 6);
}

TEST(CsvReader, ErrorLineCountsBlankLines) {
  TempDir dir;
  EXPECT_EQ(RowError(dir, "1,2,3\n\n\n1,x,3\n"),
            (dir / "in.csv").string() + ":5: column 2 ('b'): 'x' is not a number");
}

TEST(CsvReader, StripsUtf8ByteOrderMark) {
  TempDir dir;
  const auto path = dir / "in.csv";
  WriteFile(path,
            "\xEF\xBB\xBF"
            "a,b\n1,2\n");
  CsvReader reader(path);
  EXPECT_EQ(reader.header(), (std::vector<std::string>{"a", "b"}));
}

TEST(CsvReader, AcceptsNumberForms) {
  TempDir dir;
  const auto path = dir / "in.csv";
  WriteFile(path, "a,b,c,d,e,f,g\n+1.5,1e+05,.5,-0,5e-324,1E-3,1e-400\n");
  CsvReader reader(path);
  std::vector<double> values(7);
  ASSERT_TRUE(reader.Next(values));
  EXPECT_EQ(values[0], 1.5);
  EXPECT_EQ(values[1], 1e5);
  EXPECT_EQ(values[2], 0.5);
  EXPECT_EQ(values[3], 0.0);
  EXPECT_TRUE(std::signbit(values[3]));
  EXPECT_EQ(values[4], std::numeric_limits<double>::denorm_min());
  EXPECT_EQ(values[5], 1e-3);
  EXPECT_EQ(values[6], 0.0);  // Underflow reads as the nearest double.
}

TEST(CsvReader, ReadsCrlfSplitAcrossBufferBoundary) {
  TempDir dir;
  const auto path = dir / "in.csv";
  // The '\r' of the second row is the last byte of the first buffer, its '\n' the first of the
  // next one.
  std::string content = "a,b\r\n";
  const std::string row = "1,2\r\n";
  while (content.size() + row.size() < kBufferSize - 8) content += row;
  std::string last = "7," + std::string(kBufferSize - content.size() - 4, ' ') + "8\r";
  content += last;
  ASSERT_EQ(content.size(), kBufferSize);
  content += "\n9,10\r\n";
  WriteFile(path, content);

  CsvReader reader(path);
  std::vector<double> values(2);
  std::int64_t rows = 0;
  while (reader.Next(values)) ++rows;
  EXPECT_EQ(values, (std::vector<double>{9, 10}));
  EXPECT_EQ(rows, reader.line() - 1);
}

TEST(CsvReader, ReadsHeaderLongerThanBuffer) {
  TempDir dir;
  const auto path = dir / "in.csv";
  constexpr int kColumns = CsvReader::kMaxColumns;
  std::string content;
  for (int i = 0; i < kColumns; ++i) content += (i > 0 ? ",c" : "c") + std::to_string(i);
  ASSERT_GT(content.size(), kBufferSize);
  content += '\n';
  for (int i = 0; i < kColumns; ++i) content += (i > 0 ? "," : "") + std::to_string(i);
  content += '\n';
  WriteFile(path, content);

  CsvReader reader(path, 4 * kBufferSize);
  ASSERT_EQ(reader.header().size(), static_cast<std::size_t>(kColumns));
  EXPECT_EQ(reader.header().front(), "c0");
  EXPECT_EQ(reader.header().back(), "c199999");
  EXPECT_EQ(reader.Column("c123456"), 123456);
  std::vector<double> values(kColumns);
  ASSERT_TRUE(reader.Next(values));
  for (int i = 0; i < kColumns; ++i) ASSERT_EQ(values[i], i) << "column " << i;
  EXPECT_FALSE(reader.Next(values));
}

TEST(CsvReader, ReadsRowPaddedLongerThanBuffer) {
  TempDir dir;
  const auto path = dir / "in.csv";
  const std::string padding(3 * kBufferSize, ' ');
  WriteFile(path, "a,b\n1," + padding + "2" + padding + "\n3,4\n");
  CsvReader reader(path, 8 * kBufferSize);
  std::vector<double> values(2);
  ASSERT_TRUE(reader.Next(values));
  EXPECT_EQ(values, (std::vector<double>{1, 2}));
  ASSERT_TRUE(reader.Next(values));
  EXPECT_EQ(values, (std::vector<double>{3, 4}));
  EXPECT_EQ(reader.line(), 3);
  EXPECT_FALSE(reader.Next(values));
}

TEST(CsvReader, RejectsMissingFile) {
  TempDir dir;
  const auto path = dir / "missing.csv";
  EXPECT_EQ(ReadError(path),
            "cannot open CSV file '" + path.string() + "': No such file or directory");
}

TEST(CsvReader, RejectsDirectory) {
  TempDir dir;
  EXPECT_THAT(ReadError(dir.path()),
              HasSubstr("cannot read CSV file '" + dir.path().string() + "': "));
}

TEST(CsvReader, RejectsEmptyFile) {
  TempDir dir;
  const auto path = dir / "in.csv";
  WriteFile(path, "");
  EXPECT_EQ(ReadError(path),
            path.string() + ":1: the file is empty; expected a header row of column names");
}

TEST(CsvReader, RejectsFileOfBlankLines) {
  TempDir dir;
  const auto path = dir / "in.csv";
  WriteFile(path, "\n  \r\n\n");
  EXPECT_THAT(ReadError(path), HasSubstr(path.string() + ":1: the file is empty"));
}

TEST(CsvReader, RejectsEmptyHeaderName) {
  TempDir dir;
  const auto path = dir / "in.csv";
  WriteFile(path, "a, ,c\n1,2,3\n");
  EXPECT_EQ(ReadError(path), path.string() + ":1: header column 2 has an empty name");
}

TEST(CsvReader, RejectsTrailingCommaInHeader) {
  TempDir dir;
  const auto path = dir / "in.csv";
  WriteFile(path, "a,b,\n1,2\n");
  EXPECT_EQ(ReadError(path), path.string() + ":1: header column 3 has an empty name");
}

TEST(CsvReader, RejectsDuplicateHeaderName) {
  TempDir dir;
  const auto path = dir / "in.csv";
  WriteFile(path, "a,b,c, b\n1,2,3,4\n");
  EXPECT_EQ(ReadError(path),
            path.string() + ":1: header column 4 'b' repeats the name of column 2");
}

TEST(CsvReader, RejectsNonNumber) {
  TempDir dir;
  EXPECT_EQ(RowError(dir, "1,2,3\n4,5,abc\n"),
            (dir / "in.csv").string() + ":3: column 3 ('c'): 'abc' is not a number");
}

TEST(CsvReader, RejectsTextAfterNumber) {
  TempDir dir;
  EXPECT_EQ(RowError(dir, "1.5x,2,3\n"),
            (dir / "in.csv").string() + ":2: column 1 ('a'): '1.5x' is not a number");
  EXPECT_EQ(RowError(dir, "1,2 3,3\n"),
            (dir / "in.csv").string() + ":2: column 2 ('b'): '2 3' is not a number");
  EXPECT_EQ(RowError(dir, "1,0x10,3\n"),
            (dir / "in.csv").string() + ":2: column 2 ('b'): '0x10' is not a number");
  EXPECT_EQ(RowError(dir, "1,+-2,3\n"),
            (dir / "in.csv").string() + ":2: column 2 ('b'): '+-2' is not a number");
}

TEST(CsvReader, RejectsNan) {
  TempDir dir;
  EXPECT_EQ(RowError(dir, "1,nan,3\n"),
            (dir / "in.csv").string() + ":2: column 2 ('b'): value 'nan' is not finite");
}

TEST(CsvReader, RejectsInfinity) {
  TempDir dir;
  EXPECT_EQ(RowError(dir, "1,2,-inf\n"),
            (dir / "in.csv").string() + ":2: column 3 ('c'): value '-inf' is not finite");
}

TEST(CsvReader, RejectsOverflowAsNotFinite) {
  TempDir dir;
  EXPECT_EQ(RowError(dir, "1e400,2,3\n"),
            (dir / "in.csv").string() + ":2: column 1 ('a'): value '1e400' is not finite");
}

TEST(CsvReader, RejectsEmptyField) {
  TempDir dir;
  EXPECT_EQ(RowError(dir, "1,2,3\n1,  ,3\n"),
            (dir / "in.csv").string() + ":3: column 2 ('b') is empty, a missing value");
}

TEST(CsvReader, RejectsTooFewFields) {
  TempDir dir;
  EXPECT_EQ(RowError(dir, "1,2\n"),
            (dir / "in.csv").string() + ":2: row has 2 fields, the header has 3");
}

TEST(CsvReader, RejectsTooManyFields) {
  TempDir dir;
  EXPECT_EQ(RowError(dir, "1,2,3\n1,2,3,4,5\n"),
            (dir / "in.csv").string() + ":3: row has 5 fields, the header has 3");
}

TEST(CsvReader, RejectsTrailingComma) {
  TempDir dir;
  EXPECT_EQ(RowError(dir, "1,2,3,\n"),
            (dir / "in.csv").string() + ":2: row has 4 fields, the header has 3");
}

TEST(CsvReader, ShortensLongTextInMessage) {
  TempDir dir;
  const std::string message = RowError(dir, "1,2," + std::string(1000, 'z') + "\n");
  EXPECT_THAT(message, HasSubstr(":2: column 3 ('c'): '" + std::string(64, 'z') + "...'"));
  EXPECT_LT(message.size(), 200u);
}

TEST(CsvReader, RejectsAHeaderThatIsNotCommaSeparatedUtf8Text) {
  struct Case {
    std::string content;
    std::string message;  // after "FILE:1: "
  };
  const Case cases[] = {
      {"t,\0y\n1,2\n"s, "the header holds a NUL byte (\\x00) at column 3"},
      {"t,y\r1,2\r3,4\r",
       "the header holds a carriage return (\\r) at column 4 that does not end the line (lines "
       "end in LF or CR LF)"},
      {"t,\x1b[1my\n1,2\n", "the header holds the control character \\x1b at column 3"},
      {"t,caf\xe9\n1,2\n", "the header is not valid UTF-8 at column 6 (byte \\xe9)"},
      {"t\ty\n1\t2\n", "header column 1 't\\ty' holds a tab; columns are separated by ','"},
      {"t,y\"x\n1,2\n",
       "header column 2 'y\"x' holds a '\"' but does not start with one; quote the whole name"},
  };
  TempDir dir;
  const auto path = dir / "in.csv";
  for (const Case& c : cases) {
    WriteFile(path, c.content);
    EXPECT_EQ(ReadError(path), path.string() + ":1: " + c.message);
  }
  WriteFile(path, "t, caf\xC3\xA9 \t\n1,2\n");
  EXPECT_EQ(CsvReader(path).header(), (std::vector<std::string>{"t", "caf\xC3\xA9"}));
}

TEST(CsvReader, ShowsControlBytesOfAFieldEscaped) {
  TempDir dir;
  EXPECT_EQ(RowError(dir, "1,\0,3\n"s),
            (dir / "in.csv").string() + ":2: column 2 ('b'): '\\x00' is not a number");
  EXPECT_EQ(RowError(dir, "1,2\r3,4\n"),
            (dir / "in.csv").string() + ":2: column 2 ('b'): '2\\r3' is not a number");
}

TEST(CsvReader, RejectsALineLongerThanItsLimit) {
  TempDir dir;
  const auto path = dir / "in.csv";
  // 100 bytes and a CR LF line end are within a limit of 100.
  const std::string row = "1," + std::string(97, ' ') + "2";
  WriteFile(path, "a,b\r\n" + row + "\r\n");
  CsvReader reader(path, 100);
  std::vector<double> values(2);
  EXPECT_TRUE(reader.Next(values));
  WriteFile(path, "a,b\n" + row + " \n");
  EXPECT_EQ(fdi::test::ErrorOf([&] {
              CsvReader over(path, 100);
              over.Next(values);
            }),
            path.string() +
                ":2: the line is longer than 100 bytes, the longest line fdi reads "
                "of a CSV file");
  WriteFile(path, "a," + std::string(200, 'b') + "\n");
  EXPECT_EQ(fdi::test::ErrorOf([&] { CsvReader over(path, 100, "[plant] max_line_bytes"); }),
            path.string() +
                ":1: the line is longer than 100 bytes; raise [plant] max_line_bytes "
                "to read longer lines");
  // The last line, without a line end.
  WriteFile(path, "a,b\n" + row + " ");
  EXPECT_THAT(fdi::test::ErrorOf([&] {
                CsvReader over(path, 100);
                over.Next(values);
              }),
              HasSubstr(":2: the line is longer than 100 bytes"));
}

TEST(CsvReader, RefusesAnEndlessLineWhileReadingIt) {
  // /dev/zero is one line that never ends: the reader stops once it is longer than 1 MiB.
  EXPECT_EQ(ReadError("/dev/zero"),
            "/dev/zero:1: the line is longer than 1 MiB, the longest line fdi reads of a CSV file");
  // A line of 3 MiB in a file, read across the buffer.
  TempDir dir;
  const auto path = dir / "in.csv";
  WriteFile(path, "a,b\n1,2\n" + std::string(3 * kBufferSize, '9') + "\n");
  EXPECT_EQ(ReadError(path), path.string() +
                                 ":3: the line is longer than 1 MiB, the longest line fdi reads "
                                 "of a CSV file");
}

TEST(CsvReader, RejectsMoreColumnsThanItsLimit) {
  // ReadsHeaderLongerThanBuffer reads kMaxColumns columns.
  TempDir dir;
  const auto path = dir / "in.csv";
  std::string header = "c0";
  for (std::size_t i = 1; i <= CsvReader::kMaxColumns; ++i) header += ",c" + std::to_string(i);
  WriteFile(path, header + "\n");
  EXPECT_EQ(fdi::test::ErrorOf([&] { CsvReader over(path, 4 * kBufferSize); }),
            path.string() +
                ":1: the header has more than 200000 columns, the most a CSV file "
                "may have");
}

TEST(CsvReader, ColumnFindsIndexOrMinusOne) {
  TempDir dir;
  const auto path = dir / "in.csv";
  WriteFile(path, "time,speed,x\n");
  CsvReader reader(path);
  EXPECT_EQ(reader.Column("time"), 0);
  EXPECT_EQ(reader.Column("x"), 2);
  EXPECT_EQ(reader.Column("y"), -1);
  EXPECT_EQ(reader.Column("Time"), -1);
  EXPECT_EQ(reader.RequireColumn("speed", "test"), 1);
}

TEST(CsvReader, RequireColumnListsColumns) {
  TempDir dir;
  const auto path = dir / "in.csv";
  WriteFile(path, "a,b,c\n");
  CsvReader reader(path);
  try {
    reader.RequireColumn("d", "detector 'limit'");
    FAIL() << "no DataError";
  } catch (const DataError& error) {
    EXPECT_EQ(
        std::string(error.what()),
        path.string() + ": no column 'd' (needed by detector 'limit'); the columns are: a, b, c");
  }
}

TEST(CsvReader, NextWithWrongSizeIsAnInternalError) {
  TempDir dir;
  const auto path = dir / "in.csv";
  WriteFile(path, "a,b\n1,2\n");
  CsvReader reader(path);
  std::vector<double> values(3);
  EXPECT_DEATH(reader.Next(values), "internal error");
}

// --- Recordings: quotes, delimiters, missing values, ISO 8601 times ---------------------------

// Every row of `path` read with `options`.
std::vector<std::vector<double>> ReadAll(const std::filesystem::path& path,
                                         const CsvOptions& options,
                                         std::vector<std::string>* header = nullptr) {
  CsvReader reader(path, options);
  if (header != nullptr) *header = reader.header();
  std::vector<std::vector<double>> rows;
  std::vector<double> values(reader.header().size());
  while (reader.Next(values)) rows.push_back(values);
  return rows;
}

std::string ErrorOf(const std::filesystem::path& path, const CsvOptions& options) {
  try {
    ReadAll(path, options);
  } catch (const DataError& error) {
    return error.what();
  }
  return "";
}

TEST(CsvReader, QuotedFieldsHoldDelimitersAndDoubledQuotes) {
  TempDir dir;
  const auto path = dir / "in.csv";
  WriteFile(path, "\"t\", \"speed, m/s\" ,\"say \"\"hi\"\"\"\n\"0.5\",\" 2 \",3\n");
  std::vector<std::string> header;
  const auto rows = ReadAll(path, CsvOptions{}, &header);
  EXPECT_EQ(header, (std::vector<std::string>{"t", "speed, m/s", "say \"hi\""}));
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0], (std::vector<double>{0.5, 2.0, 3.0}));
}

TEST(CsvReader, AQuoteThatDoesNotCloseOrTextAfterItIsAnErrorNamingTheField) {
  TempDir dir;
  const auto path = dir / "in.csv";
  WriteFile(path, "a,b\n1,\"2\n3,4\"\n");
  EXPECT_EQ(ErrorOf(path, {}), path.string() +
                                   ":2: field 2 opens a quote that does not close on its line (a "
                                   "field may not hold a line break)");
  WriteFile(path, "a,b\n1,\"2\"x\n");
  EXPECT_EQ(ErrorOf(path, {}), path.string() + ":2: field 2 has 'x' after its closing quote");
  WriteFile(path, "a,b\n1,\"2,5\"\n");
  EXPECT_EQ(ErrorOf(path, {}), path.string() + ":2: column 2 ('b'): '2,5' is not a number");
}

TEST(CsvReader, TheDelimiterIsAnOption) {
  TempDir dir;
  const auto path = dir / "in.csv";
  for (const char delimiter : {';', '\t', '|'}) {
    SCOPED_TRACE(std::string(1, delimiter));
    const std::string d(1, delimiter);
    WriteFile(path, "t" + d + " y" + d + "\"a" + d + "b\"\n0" + d + "1.5" + d + " -2 \n1" + d +
                        "2.5" + d + "3\n");
    CsvOptions options;
    options.delimiter = delimiter;
    std::vector<std::string> header;
    const auto rows = ReadAll(path, options, &header);
    EXPECT_EQ(header, (std::vector<std::string>{"t", "y", "a" + d + "b"}));
    ASSERT_EQ(rows.size(), 2u);
    EXPECT_EQ(rows[0], (std::vector<double>{0.0, 1.5, -2.0}));
    EXPECT_EQ(rows[1], (std::vector<double>{1.0, 2.5, 3.0}));
  }
  // A semicolon file read with commas: one column per line, and the row's number is refused.
  WriteFile(path, "t;y\n0;1.5\n");
  EXPECT_EQ(ErrorOf(path, {}), path.string() + ":2: column 1 ('t;y'): '0;1.5' is not a number");
}

TEST(CsvReader, MissingValuesAreNaNWhereAllowedAndAnErrorNamingTheKeyElsewhere) {
  TempDir dir;
  const auto path = dir / "in.csv";
  WriteFile(path, "a,b,c\n1,,3\nNA,\"\",n/a\n");
  CsvOptions options;
  options.missing_allowed = true;
  options.missing_values = {"NA", "n/a"};
  const auto rows = ReadAll(path, options);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0][0], 1.0);
  EXPECT_TRUE(std::isnan(rows[0][1]));
  EXPECT_EQ(rows[0][2], 3.0);
  for (const double v : rows[1]) EXPECT_TRUE(std::isnan(v));
  options.missing_allowed = false;
  options.missing_key = "[plant] missing";
  EXPECT_EQ(ErrorOf(path, options),
            path.string() +
                ":2: column 2 ('b') is empty, a missing value; set [plant] missing to replay rows "
                "with missing values");
  WriteFile(path, "a,b,c\n1,2,3\n4,NA,6\n");
  EXPECT_EQ(ErrorOf(path, options),
            path.string() +
                ":3: column 2 ('b') holds 'NA', a missing value; set [plant] missing to replay "
                "rows with missing values");
  // A token not listed is not a number.
  options.missing_values = {};
  EXPECT_EQ(ErrorOf(path, options), path.string() + ":3: column 2 ('b'): 'NA' is not a number");
}

// Seconds since the epoch by counting days one by one from 1970-01-01, for the check below.
TEST(Iso8601, EveryDayFrom1900To2100IsItsDayCountTimesADay) {
  const auto leap = [](int y) { return (y % 4 == 0 && y % 100 != 0) || y % 400 == 0; };
  const int days_in[] = {31, 28, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31};
  // Days from 1900-01-01 to 1970-01-01, counted year by year.
  std::int64_t day = 0;
  for (int y = 1900; y < 1970; ++y) day -= leap(y) ? 366 : 365;
  char text[40];
  for (int y = 1900; y <= 2100; ++y) {
    for (int m = 1; m <= 12; ++m) {
      const int last = days_in[m - 1] + (m == 2 && leap(y) ? 1 : 0);
      for (int d = 1; d <= last + 1; ++d) {
        std::snprintf(text, sizeof text, "%04d-%02d-%02d", y, m, d);
        double seconds = 0.0;
        if (d > last) {
          EXPECT_FALSE(ParseIso8601(text, seconds)) << text;  // no such day
          continue;
        }
        ASSERT_TRUE(ParseIso8601(text, seconds)) << text;
        ASSERT_EQ(seconds, static_cast<double>(day * 86400)) << text;
        ++day;
      }
    }
  }
}

TEST(Iso8601, TimesZonesAndFractions) {
  struct Case {
    const char* text;
    double seconds;  // from Python's datetime.timestamp()
  };
  const Case cases[] = {
      {"1970-01-01T00:00:00Z", 0.0},
      {"1969-12-31T23:59:59Z", -1.0},
      {"2000-01-01T00:00:00Z", 946684800.0},
      {"2024-02-29T12:34:56.25+01:00", 1709206496.25},
      {"2024-02-29 12:34:56,25+0100", 1709206496.25},
      {"2026-12-22T08:15-05:30", 1797947100.0},
      {"2026-12-22T13:45+00", 1797947100.0},
      {"2026-12-22T13:45:00", 1797947100.0},  // no zone: UTC
  };
  for (const Case& c : cases) {
    double seconds = 0.0;
    ASSERT_TRUE(ParseIso8601(c.text, seconds)) << c.text;
    EXPECT_EQ(seconds, c.seconds) << c.text;
  }
  for (const char* bad :
       {"2026-12-22T24:00", "2026-12-22T12:60", "2026-12-22T12:00:60", "2026-13-01", "2026-00-10",
        "2026-12-22T", "2026-12-22T12", "2026-12-22T12:00:00.", "2026-12-22T12:00+24:00",
        "26-12-22", "2026-12-22T12:00:00Zx", "2026-12-22T12:00+01:", "2026/12/22", ""}) {
    double seconds = 0.0;
    EXPECT_FALSE(ParseIso8601(bad, seconds)) << bad;
  }
}

TEST(CsvReader, TheTimeColumnTakesIso8601AndOtherColumnsDoNot) {
  TempDir dir;
  const auto path = dir / "in.csv";
  WriteFile(path, "time,y\n2026-12-22T13:45:00Z,1\n2026-12-22T13:45:00.5Z,2\n1797947101,3\n");
  CsvOptions options;
  options.time_column = "time";
  const auto rows = ReadAll(path, options);
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[0][0], 1797947100.0);
  EXPECT_EQ(rows[1][0], 1797947100.5);
  EXPECT_EQ(rows[2][0], 1797947101.0);
  WriteFile(path, "time,y\n2026-12-22T13:45:00Z,2026-12-22\n");
  EXPECT_EQ(ErrorOf(path, options),
            path.string() + ":2: column 2 ('y'): '2026-12-22' is not a number");
  WriteFile(path, "time,y\n2026-12-32T13:45:00Z,1\n");
  EXPECT_EQ(ErrorOf(path, options),
            path.string() +
                ":2: column 1 ('time'): '2026-12-32T13:45:00Z' is neither a number of seconds nor "
                "an ISO 8601 date-time");
}

// --- CsvWriter --------------------------------------------------------------------------------

TEST(CsvWriter, WritesHeaderAndShortestNumbers) {
  TempDir dir;
  const auto path = dir / "out.csv";
  CsvWriter writer(path, {"time", "x"});
  writer.Write(std::vector<double>{0.1, 100});
  writer.Write(std::vector<double>{1e300, -2.5});
  writer.Close();
  EXPECT_EQ(ReadText(path), "time,x\n0.1,100\n1e+300,-2.5\n");
}

TEST(CsvWriter, RoundTripsRandomDoublesBitExact) {
  TempDir dir;
  const auto path = dir / "out.csv";
  constexpr std::size_t kColumns = 7;
  constexpr int kRows = 40000;  // Several MiB: crosses both buffers many times.
  std::mt19937_64 random(20240611);
  std::vector<std::vector<double>> rows;
  rows.push_back({std::numeric_limits<double>::denorm_min(), std::numeric_limits<double>::min(),
                  std::numeric_limits<double>::max(), std::numeric_limits<double>::lowest(),
                  std::numeric_limits<double>::epsilon(), 0.0, -0.0});
  std::uniform_real_distribution<double> uniform(-1e3, 1e3);
  while (rows.size() < kRows) {
    std::vector<double> row(kColumns);
    for (std::size_t i = 0; i < kColumns; ++i) {
      double value;
      do {
        // Half arbitrary bit patterns (every exponent), half ordinary magnitudes.
        value = i % 2 == 0 ? std::bit_cast<double>(random()) : uniform(random);
      } while (!std::isfinite(value));
      row[i] = value;
    }
    rows.push_back(row);
  }
  const std::vector<std::string> header = {"a", "b", "c", "d", "e", "f", "g"};
  {
    CsvWriter writer(path, header);
    for (const auto& row : rows) writer.Write(row);
    writer.Close();
  }
  ASSERT_GT(std::filesystem::file_size(path), 3 * kBufferSize);

  CsvReader reader(path);
  EXPECT_EQ(reader.header(), header);
  std::vector<double> values(kColumns);
  for (std::size_t r = 0; r < rows.size(); ++r) {
    ASSERT_TRUE(reader.Next(values)) << "row " << r;
    for (std::size_t i = 0; i < kColumns; ++i) {
      ASSERT_EQ(std::bit_cast<std::uint64_t>(values[i]), std::bit_cast<std::uint64_t>(rows[r][i]))
          << "row " << r << " column " << i;
    }
  }
  EXPECT_FALSE(reader.Next(values));
}

TEST(CsvWriter, WritesHeaderLongerThanBuffer) {
  TempDir dir;
  const auto path = dir / "out.csv";
  std::vector<std::string> header;
  for (std::size_t i = 1; i < CsvReader::kMaxColumns; ++i) {
    header.push_back("column" + std::to_string(i));
  }
  header.push_back(std::string(2 * kBufferSize, 'n'));  // One name bigger than the buffer.
  std::vector<double> row(header.size(), 0.5);
  {
    CsvWriter writer(path, header);
    writer.Write(row);
    writer.Close();
  }
  CsvReader reader(path, 8 * kBufferSize);
  EXPECT_EQ(reader.header(), header);
  std::vector<double> values(header.size());
  ASSERT_TRUE(reader.Next(values));
  EXPECT_EQ(values, row);
}

TEST(CsvWriter, EqualRowsGiveEqualBytes) {
  TempDir dir;
  for (const char* name : {"one.csv", "two.csv"}) {
    CsvWriter writer(dir / name, {"a", "b"});
    writer.Write(std::vector<double>{1.0 / 3.0, 2e-310});
    writer.Close();
  }
  EXPECT_EQ(ReadText(dir / "one.csv"), ReadText(dir / "two.csv"));
}

TEST(CsvWriter, DestructorClosesWithoutClose) {
  TempDir dir;
  const auto path = dir / "out.csv";
  {
    CsvWriter writer(path, {"a"});
    writer.Write(std::vector<double>{1});
    writer.Write(std::vector<double>{2});
  }
  EXPECT_EQ(ReadText(path), "a\n1\n2\n");
}

TEST(CsvWriter, CloseTwiceIsHarmless) {
  TempDir dir;
  const auto path = dir / "out.csv";
  CsvWriter writer(path, {"a"});
  writer.Close();
  EXPECT_NO_THROW(writer.Close());
  EXPECT_EQ(ReadText(path), "a\n");
}

TEST(CsvWriter, ThrowsWhenDirectoryMissing) {
  TempDir dir;
  const auto path = dir / "no" / "such" / "out.csv";
  try {
    CsvWriter writer(path, {"a"});
    FAIL() << "no RunError";
  } catch (const RunError& error) {
    EXPECT_EQ(std::string(error.what()),
              "cannot open '" + path.string() + "' for writing: No such file or directory");
  }
}

TEST(CsvWriter, CloseReportsFullDisk) {
  if (!std::filesystem::exists("/dev/full")) GTEST_SKIP() << "no /dev/full";
  CsvWriter writer("/dev/full", {"a", "b"});
  writer.Write(std::vector<double>{1, 2});
  try {
    writer.Close();
    FAIL() << "no RunError";
  } catch (const RunError& error) {
    EXPECT_EQ(std::string(error.what()), "cannot write '/dev/full': No space left on device");
  }
}

TEST(CsvWriter, WriteReportsFullDiskWhenBufferFills) {
  if (!std::filesystem::exists("/dev/full")) GTEST_SKIP() << "no /dev/full";
  CsvWriter writer("/dev/full", {"a"});
  const std::vector<double> row = {0.123456789012345};
  EXPECT_THROW(
      {
        for (std::size_t i = 0; i < kBufferSize; ++i) writer.Write(row);
      },
      RunError);
}

TEST(CsvWriter, RejectsHeaderNameWithComma) {
  TempDir dir;
  const auto path = dir / "out.csv";
  try {
    CsvWriter writer(path, {"a", "b,c"});
    FAIL() << "no RunError";
  } catch (const RunError& error) {
    EXPECT_EQ(std::string(error.what()), "cannot write '" + path.string() +
                                             "': column 2 name 'b,c' contains a comma or a line "
                                             "break");
  }
  EXPECT_FALSE(std::filesystem::exists(path));
}

TEST(CsvWriter, WriteWithWrongSizeIsAnInternalError) {
  TempDir dir;
  CsvWriter writer(dir / "out.csv", {"a", "b"});
  EXPECT_DEATH(writer.Write(std::vector<double>{1}), "internal error");
}

}  // namespace
}  // namespace fdi
