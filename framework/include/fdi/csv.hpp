#pragma once

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "fdi/export.hpp"

namespace fdi {

/// The longest line a CsvReader reads by default.
inline constexpr std::size_t kCsvMaxLineBytes = std::size_t{1} << 20;

/// How a CsvReader reads its file, beyond the defaults (comma separated, every field a number).
struct CsvOptions {
  /// The largest line, and the key that sets it ("[plant] max_line_bytes") for the message of a
  /// longer line (empty when the limit is fixed).
  std::size_t max_line_bytes = kCsvMaxLineBytes;
  std::string limit_key;
  /// The character between fields: a comma, a semicolon, a tab, a '|'...
  char delimiter = ',';
  /// The column whose fields may also be ISO 8601 date-times (read as seconds since
  /// 1970-01-01T00:00:00Z); empty for none.
  std::string time_column;
  /// Whether a missing value (an empty field, or one of `missing_values`) is read as NaN; when
  /// not, it is an error, whose message names `missing_key` (the key that allows them).
  bool missing_allowed = false;
  std::vector<std::string> missing_values;
  std::string missing_key;
};

/// Streams a numeric CSV file: a header row of channel names, then one row of numbers per sample,
/// separated by the options' delimiter. A field may be quoted ("1.5", "speed, m/s"; "" inside
/// quotes is one quote), and may not span lines. Reads through a fixed buffer, so memory does
/// not grow with the file. Every problem is a DataError naming the file, the line and the column
/// (number and name): a bad or non-finite number, a missing value where none is allowed, an
/// unclosed quote, a ragged row, a duplicate or empty header name, a header that is not UTF-8
/// text, more than kMaxColumns columns, a line longer than `max_line_bytes` (refused while it is
/// read, so a file of one endless line does not fill the memory).
class FDI_EXPORT CsvReader {
 public:
  static constexpr std::size_t kMaxLineBytes = kCsvMaxLineBytes;
  static constexpr std::size_t kMaxColumns = 200000;

  explicit CsvReader(std::filesystem::path file, CsvOptions options = {});
  /// `limit_key` names the key that sets `max_line_bytes` ("[plant] max_line_bytes"), for the
  /// message of a longer line; empty when the limit is fixed.
  CsvReader(std::filesystem::path file, std::size_t max_line_bytes, std::string limit_key = "");
  ~CsvReader();
  CsvReader(const CsvReader&) = delete;
  CsvReader& operator=(const CsvReader&) = delete;

  const std::vector<std::string>& header() const { return header_; }
  const std::filesystem::path& file() const { return file_; }
  /// Index of a header column, or -1.
  int Column(std::string_view name) const;
  /// Index of a header column; throws DataError listing the columns present when absent.
  int RequireColumn(std::string_view name, std::string_view needed_by) const;

  /// Reads only these columns from now on (and the time column): the others are counted, not
  /// read, and their values are left alone. By default every column is read.
  void Select(const std::vector<int>& columns);

  /// Reads the next data row into `values` (size header().size()); false at the end of the file.
  /// A missing value, where the options allow them, is NaN.
  bool Next(std::span<double> values);
  /// The line number of the row last read (1 is the header).
  std::int64_t line() const { return line_; }

 private:
  bool ReadLine(std::string_view& line);

  [[noreturn]] void LineTooLong() const;

  // One field of a line: its text inside the quotes, if any, and without the blanks around it.
  struct Field {
    std::string_view text;
    bool quoted = false;
  };
  // Splits `line` into fields_; throws DataError for a quote that does not close.
  void Split(std::string_view line);
  [[noreturn]] void Missing(std::size_t column, std::string_view text) const;

  std::filesystem::path file_;
  CsvOptions options_;
  std::FILE* stream_ = nullptr;
  std::vector<char> buffer_;
  std::size_t begin_ = 0;
  std::size_t end_ = 0;
  bool eof_ = false;
  std::string carry_;
  std::vector<std::string> header_;
  std::vector<Field> fields_;
  std::vector<char> read_;  // per column: whether Next reads it
  int time_column_ = -1;
  std::int64_t line_ = 0;
};

/// Reads an ISO 8601 date-time, `YYYY-MM-DD`, then optionally `Thh:mm`, `:ss`, a fraction of
/// a second and a zone (`Z`, `+hh:mm`, `+hhmm` or `+hh`; none is UTC), as seconds since
/// 1970-01-01T00:00:00Z. A space may stand for the `T`. False for anything else, or an
/// impossible date or time.
FDI_EXPORT bool ParseIso8601(std::string_view text, double& seconds);

/// Writes a numeric CSV: the header at construction, then rows. Numbers are written in the
/// shortest form that reads back to the same double, so equal runs give equal bytes.
class FDI_EXPORT CsvWriter {
 public:
  CsvWriter(std::filesystem::path file, const std::vector<std::string>& header);
  ~CsvWriter();
  CsvWriter(const CsvWriter&) = delete;
  CsvWriter& operator=(const CsvWriter&) = delete;

  void Write(std::span<const double> values);
  /// The bytes written so far, header included.
  std::uint64_t bytes() const;
  /// Flushes and closes; throws RunError when the disk refused a write.
  void Close();

 private:
  void Flush();

  std::filesystem::path file_;
  std::FILE* stream_ = nullptr;
  std::size_t columns_ = 0;
  std::vector<char> buffer_;
  std::size_t used_ = 0;
};

}  // namespace fdi
