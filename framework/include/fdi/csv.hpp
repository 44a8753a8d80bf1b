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

/// Streams a numeric CSV file: a header row of channel names, then one row of numbers per sample,
/// comma separated. Reads through a fixed buffer, so memory does not grow with the file.
/// Every problem is a DataError naming the file, the line and the column (number and name):
/// a bad or non-finite number, an empty field, a ragged row, a duplicate or empty header name, a
/// header that is not UTF-8 text or holds a tab or a quote inside a name, more than kMaxColumns
/// columns, a line longer than `max_line_bytes` (refused while it is read, so a file of one
/// endless line does not fill the memory).
class FDI_EXPORT CsvReader {
 public:
  static constexpr std::size_t kMaxLineBytes = std::size_t{1} << 20;
  static constexpr std::size_t kMaxColumns = 200000;

  /// `limit_key` names the key that sets `max_line_bytes` ("[plant] max_line_bytes"), for the
  /// message of a longer line; empty when the limit is fixed.
  explicit CsvReader(std::filesystem::path file, std::size_t max_line_bytes = kMaxLineBytes,
                     std::string limit_key = "");
  ~CsvReader();
  CsvReader(const CsvReader&) = delete;
  CsvReader& operator=(const CsvReader&) = delete;

  const std::vector<std::string>& header() const { return header_; }
  const std::filesystem::path& file() const { return file_; }
  /// Index of a header column, or -1.
  int Column(std::string_view name) const;
  /// Index of a header column; throws DataError listing the columns present when absent.
  int RequireColumn(std::string_view name, std::string_view needed_by) const;

  /// Reads the next data row into `values` (size header().size()); false at the end of the file.
  bool Next(std::span<double> values);
  /// The line number of the row last read (1 is the header).
  std::int64_t line() const { return line_; }

 private:
  bool ReadLine(std::string_view& line);

  [[noreturn]] void LineTooLong() const;

  std::filesystem::path file_;
  std::size_t max_line_bytes_;
  std::string limit_key_;
  std::FILE* stream_ = nullptr;
  std::vector<char> buffer_;
  std::size_t begin_ = 0;
  std::size_t end_ = 0;
  bool eof_ = false;
  std::string carry_;
  std::vector<std::string> header_;
  std::int64_t line_ = 0;
};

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
