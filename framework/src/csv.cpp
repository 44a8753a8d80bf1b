#include "fdi/csv.hpp"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <string>
#include <system_error>
#include <unordered_map>
#include <utility>

#include "fdi/error.hpp"
#include "fdi/text.hpp"

namespace fdi {

namespace {

// The read and write buffer. A build may choose another size (at least kMaxValueChars): the
// fuzzer's takes a small one, so that short inputs reach the refills.
#ifdef FDI_CSV_BUFFER_SIZE
constexpr std::size_t kBufferSize = FDI_CSV_BUFFER_SIZE;
#else
constexpr std::size_t kBufferSize = std::size_t{1} << 20;
#endif
// The longest shortest-round-trip double, "-2.2250738585072014e-308", is 24 characters; with
// the separator a value never needs more than this.
constexpr std::size_t kMaxValueChars = 32;
static_assert(kBufferSize >= kMaxValueChars);
// Field text longer than this is shortened in error messages.
constexpr std::size_t kMaxQuotedChars = 64;

std::string ErrnoMessage(int error) {
  return std::generic_category().message(error);
}

bool IsBlankChar(char c) {
  return c == ' ' || c == '\t';
}

bool IsBlank(std::string_view line) {
  for (char c : line) {
    if (!IsBlankChar(c)) return false;
  }
  return true;
}

std::string Quoted(std::string_view text) {
  return Quote(text, kMaxQuotedChars);
}

enum class ParseResult { kOk, kNotANumber, kNotFinite };

// Parses the whole of `text` (already trimmed, not empty) as a finite double.
ParseResult ParseDouble(std::string_view text, double& value) {
  const char* first = text.data();
  const char* last = first + text.size();
  // from_chars rejects a leading '+', which other writers use; accept exactly one.
  if (*first == '+' && last - first > 1 && first[1] != '-' && first[1] != '+') ++first;
  const std::from_chars_result result = std::from_chars(first, last, value);
  if (result.ptr != last) return ParseResult::kNotANumber;
  if (result.ec == std::errc::result_out_of_range) {
    // from_chars leaves `value` alone on overflow and on underflow. Underflow is the nearest
    // double (zero or subnormal); overflow would be infinite. This path is rare, so strtod on
    // a copy tells them apart.
    const std::string copy(first, last);
    errno = 0;
    value = std::strtod(copy.c_str(), nullptr);
    return std::isfinite(value) ? ParseResult::kOk : ParseResult::kNotFinite;
  }
  if (result.ec != std::errc()) return ParseResult::kNotANumber;
  return std::isfinite(value) ? ParseResult::kOk : ParseResult::kNotFinite;
}

std::string DelimiterName(char delimiter) {
  return delimiter == '\t' ? std::string("tabs") : "'" + std::string(1, delimiter) + "'";
}

// Days from 1970-01-01 to the proleptic Gregorian date y-m-d (H. Hinnant's days_from_civil).
std::int64_t DaysFromCivil(std::int64_t y, unsigned m, unsigned d) {
  y -= m <= 2 ? 1 : 0;
  const std::int64_t era = (y >= 0 ? y : y - 399) / 400;
  const auto yoe = static_cast<unsigned>(y - era * 400);
  const unsigned doy = (153 * (m + (m > 2 ? -3 : 9)) + 2) / 5 + d - 1;
  const unsigned doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
  return era * 146097 + static_cast<std::int64_t>(doe) - 719468;
}

unsigned DaysInMonth(std::int64_t y, unsigned m) {
  static constexpr unsigned kDays[] = {31, 28, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31};
  const bool leap = (y % 4 == 0 && y % 100 != 0) || y % 400 == 0;
  return m == 2 && leap ? 29 : kDays[m - 1];
}

// Reads exactly `digits` decimal digits at `at`, advancing it.
bool Digits(std::string_view text, std::size_t& at, int digits, unsigned& value) {
  if (at + static_cast<std::size_t>(digits) > text.size()) return false;
  value = 0;
  for (int i = 0; i < digits; ++i) {
    const char c = text[at++];
    if (c < '0' || c > '9') return false;
    value = value * 10 + static_cast<unsigned>(c - '0');
  }
  return true;
}
}  // namespace

// --- CsvReader --------------------------------------------------------------------------------

bool ParseIso8601(std::string_view text, double& seconds) {
  std::size_t at = 0;
  unsigned year = 0, month = 0, day = 0, hour = 0, minute = 0, second = 0;
  if (!Digits(text, at, 4, year) || at >= text.size() || text[at++] != '-' ||
      !Digits(text, at, 2, month) || at >= text.size() || text[at++] != '-' ||
      !Digits(text, at, 2, day)) {
    return false;
  }
  if (month < 1 || month > 12 || day < 1 || day > DaysInMonth(year, month)) return false;
  double fraction = 0.0;
  std::int64_t offset = 0;  // s east of UTC
  if (at < text.size() && (text[at] == 'T' || text[at] == 't' || text[at] == ' ')) {
    ++at;
    if (!Digits(text, at, 2, hour) || at >= text.size() || text[at++] != ':' ||
        !Digits(text, at, 2, minute)) {
      return false;
    }
    if (at < text.size() && text[at] == ':') {
      ++at;
      if (!Digits(text, at, 2, second)) return false;
      if (at < text.size() && (text[at] == '.' || text[at] == ',')) {
        ++at;
        double scale = 0.1;
        const std::size_t first = at;
        for (; at < text.size() && text[at] >= '0' && text[at] <= '9'; ++at, scale /= 10.0) {
          fraction += scale * (text[at] - '0');
        }
        if (at == first) return false;
      }
    }
    if (hour > 23 || minute > 59 || second > 59) return false;
    if (at < text.size() && (text[at] == 'Z' || text[at] == 'z')) {
      ++at;
    } else if (at < text.size() && (text[at] == '+' || text[at] == '-')) {
      const int sign = text[at++] == '-' ? -1 : 1;
      unsigned oh = 0, om = 0;
      if (!Digits(text, at, 2, oh)) return false;
      const bool colon = at < text.size() && text[at] == ':';
      if (colon) ++at;
      if ((colon || at < text.size()) && !Digits(text, at, 2, om)) return false;
      if (oh > 23 || om > 59) return false;
      offset = sign * (static_cast<std::int64_t>(oh) * 3600 + om * 60);
    }
  }
  if (at != text.size()) return false;
  const std::int64_t whole =
      DaysFromCivil(year, month, day) * 86400 + hour * 3600 + minute * 60 + second - offset;
  seconds = static_cast<double>(whole) + fraction;
  return true;
}

CsvReader::CsvReader(std::filesystem::path file, std::size_t max_line_bytes, std::string limit_key)
    : CsvReader(std::move(file), [&] {
        CsvOptions options;
        options.max_line_bytes = max_line_bytes;
        options.limit_key = std::move(limit_key);
        return options;
      }()) {}

CsvReader::CsvReader(std::filesystem::path file, CsvOptions options)
    : file_(std::move(file)), options_(std::move(options)) {
  const char delimiter = options_.delimiter;
  FDI_DEMAND(delimiter != '"' && delimiter != '\n' && delimiter != '\r' && delimiter != ' ' &&
                 delimiter != '\0',
             "a CSV delimiter is not a quote, a space or a line break");
  stream_ = std::fopen(file_.c_str(), "rb");
  if (stream_ == nullptr) {
    const int error = errno;
    throw DataError("cannot open CSV file '" + file_.string() + "': " + ErrnoMessage(error));
  }
  try {
    buffer_.resize(kBufferSize);
    std::string_view line;
    bool found = false;
    while (ReadLine(line)) {
      if (!IsBlank(line)) {
        found = true;
        break;
      }
    }
    if (!found) {
      throw DataError(file_.string() +
                      ":1: the file is empty; expected a header row of column names");
    }
    // A UTF-8 byte order mark, as some spreadsheet programs write.
    line = StripBom(line);
    const std::string at = file_.string() + ":" + std::to_string(line_) + ": ";
    if (const std::string problem = LineProblem(line); !problem.empty()) {
      throw DataError(at + "the header " + problem);
    }
    Split(line);
    if (fields_.size() > kMaxColumns) {
      throw DataError(at + "the header has more than " + std::to_string(kMaxColumns) +
                      " columns, the most a CSV file may have");
    }
    const std::string where = at + "header column ";
    std::unordered_map<std::string, std::size_t> seen;
    for (const Field& field : fields_) {
      const std::size_t column = header_.size() + 1;
      std::string name(field.text);
      if (field.quoted) {
        // "" inside quotes is one quote.
        for (std::size_t q = name.find("\"\""); q != std::string::npos;
             q = name.find("\"\"", q + 1))
          name.erase(q, 1);
      }
      if (name.empty()) throw DataError(where + std::to_string(column) + " has an empty name");
      if (!field.quoted && name.find('\t') != std::string::npos) {
        throw DataError(where + std::to_string(column) + " " + Quoted(name) +
                        " holds a tab; columns are separated by " + DelimiterName(delimiter));
      }
      if (!field.quoted && name.find('"') != std::string::npos) {
        throw DataError(where + std::to_string(column) + " " + Quoted(name) +
                        " holds a '\"' but does not start with one; quote the whole name");
      }
      const auto [it, inserted] = seen.emplace(name, column);
      if (!inserted) {
        throw DataError(where + std::to_string(column) + " " + Quoted(name) +
                        " repeats the name of column " + std::to_string(it->second));
      }
      header_.push_back(std::move(name));
    }
    if (!options_.time_column.empty()) time_column_ = Column(options_.time_column);
    read_.assign(header_.size(), 1);
  } catch (...) {
    std::fclose(stream_);
    stream_ = nullptr;
    throw;
  }
}

void CsvReader::Split(std::string_view line) {
  fields_.clear();
  const char delimiter = options_.delimiter;
  const auto blank = [&](char c) { return c == ' ' || (c == '\t' && delimiter != '\t'); };
  const std::size_t end = line.size();
  const bool quotes = line.find('"') != std::string_view::npos;
  const auto problem = [&](const std::string& what) {
    return DataError(file_.string() + ":" + std::to_string(line_) + ": field " +
                     std::to_string(fields_.size() + 1) + " " + what);
  };
  std::size_t at = 0;
  while (true) {
    while (at < end && blank(line[at])) ++at;
    Field field;
    std::size_t stop = end;
    if (quotes && at < end && line[at] == '"') {
      const std::size_t first = ++at;
      for (;; ++at) {
        if (at == end) {
          throw problem(
              "opens a quote that does not close on its line (a field may not hold a "
              "line break)");
        }
        if (line[at] != '"') continue;
        if (at + 1 < end && line[at + 1] == '"') {
          ++at;  // "" is a quote inside the field
          continue;
        }
        break;
      }
      field.text = line.substr(first, at - first);
      field.quoted = true;
      ++at;
      while (at < end && blank(line[at])) ++at;
      if (at < end && line[at] != delimiter) {
        throw problem("has " + Quoted(line.substr(at)) + " after its closing quote");
      }
      stop = at;
    } else {
      stop = std::min(line.find(delimiter, at), end);
      std::size_t last = stop;
      while (last > at && blank(line[last - 1])) --last;
      field.text = line.substr(at, last - at);
    }
    fields_.push_back(field);
    if (stop >= end) break;
    at = stop + 1;
  }
}

void CsvReader::Select(const std::vector<int>& columns) {
  read_.assign(header_.size(), 0);
  for (const int c : columns) {
    FDI_DEMAND(c >= 0 && static_cast<std::size_t>(c) < header_.size(),
               "CsvReader::Select takes columns of the header");
    read_[static_cast<std::size_t>(c)] = 1;
  }
  if (time_column_ >= 0) read_[static_cast<std::size_t>(time_column_)] = 1;
}

void CsvReader::Missing(std::size_t column, std::string_view text) const {
  std::string message = file_.string() + ":" + std::to_string(line_) + ": column " +
                        std::to_string(column + 1) + " (" + Quoted(header_[column]) + ") " +
                        (text.empty() ? std::string("is empty") : "holds " + Quoted(text)) +
                        ", a missing value";
  if (!options_.missing_key.empty()) {
    message += "; set " + options_.missing_key + " to replay rows with missing values";
  }
  throw DataError(message);
}

CsvReader::~CsvReader() {
  if (stream_ != nullptr) std::fclose(stream_);
}

int CsvReader::Column(std::string_view name) const {
  for (std::size_t i = 0; i < header_.size(); ++i) {
    if (header_[i] == name) return static_cast<int>(i);
  }
  return -1;
}

int CsvReader::RequireColumn(std::string_view name, std::string_view needed_by) const {
  const int column = Column(name);
  if (column >= 0) return column;
  std::string message = file_.string() + ": no column '";
  message.append(name);
  message += "' (needed by ";
  message.append(needed_by);
  message += "); the columns are: ";
  for (std::size_t i = 0; i < header_.size(); ++i) {
    if (i > 0) message += ", ";
    message += header_[i];
  }
  throw DataError(message);
}

void CsvReader::LineTooLong() const {
  std::string message = file_.string() + ":" + std::to_string(line_ + 1) +
                        ": the line is longer than " + ByteSize(options_.max_line_bytes);
  message += options_.limit_key.empty() ? ", the longest line fdi reads of a CSV file"
                                        : "; raise " + options_.limit_key + " to read longer lines";
  throw DataError(message);
}

bool CsvReader::ReadLine(std::string_view& line) {
  // `carry_` holds a line that crosses the end of the buffer; the view returned last time may
  // point into it, and is dead now.
  carry_.clear();
  while (true) {
    if (begin_ < end_) {
      const char* start = buffer_.data() + begin_;
      const std::size_t available = end_ - begin_;
      const void* newline = std::memchr(start, '\n', available);
      if (newline != nullptr) {
        const std::size_t length =
            static_cast<std::size_t>(static_cast<const char*>(newline) - start);
        // One byte more for the carriage return of a CR LF line end.
        if (carry_.size() + length > options_.max_line_bytes + 1) LineTooLong();
        begin_ += length + 1;
        if (carry_.empty()) {
          line = std::string_view(start, length);
        } else {
          carry_.append(start, length);
          line = carry_;
        }
        break;
      }
      if (carry_.size() + available > options_.max_line_bytes + 1) LineTooLong();
      carry_.append(start, available);
      begin_ = end_;
    }
    if (eof_) {
      if (carry_.empty()) return false;
      line = carry_;  // The last line, without a final newline.
      break;
    }
    const std::size_t got = std::fread(buffer_.data(), 1, buffer_.size(), stream_);
    begin_ = 0;
    end_ = got;
    if (got < buffer_.size()) {
      if (std::ferror(stream_)) {
        const int error = errno;
        throw DataError("cannot read CSV file '" + file_.string() + "': " + ErrnoMessage(error));
      }
      eof_ = true;
    }
  }
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  if (line.size() > options_.max_line_bytes) LineTooLong();
  ++line_;
  return true;
}

bool CsvReader::Next(std::span<double> values) {
  FDI_DEMAND(values.size() == header_.size(), "CsvReader::Next needs one value per header column");
  const std::int64_t last_row = line_;
  std::string_view line;
  while (true) {
    if (!ReadLine(line)) {
      line_ = last_row;  // Trailing blank lines do not count as a row.
      return false;
    }
    if (line.empty()) continue;
    if (IsBlankChar(line.front()) && IsBlank(line)) continue;
    break;
  }
  Split(line);
  const std::size_t columns = header_.size();
  if (fields_.size() != columns) {
    throw DataError(file_.string() + ":" + std::to_string(line_) + ": row has " +
                    std::to_string(fields_.size()) + " fields, the header has " +
                    std::to_string(columns));
  }
  for (std::size_t k = 0; k < columns; ++k) {
    if (read_[k] == 0) continue;
    std::string_view text = fields_[k].text;
    if (fields_[k].quoted) {
      // Blanks inside the quotes around a number, as around one without them.
      while (!text.empty() && IsBlankChar(text.front())) text.remove_prefix(1);
      while (!text.empty() && IsBlankChar(text.back())) text.remove_suffix(1);
    }
    auto where = [&] {
      return file_.string() + ":" + std::to_string(line_) + ": column " + std::to_string(k + 1) +
             " (" + Quoted(header_[k]) + ")";
    };
    const bool missing =
        text.empty() || std::find(options_.missing_values.begin(), options_.missing_values.end(),
                                  text) != options_.missing_values.end();
    if (missing) {
      if (!options_.missing_allowed) Missing(k, text);
      values[k] = std::numeric_limits<double>::quiet_NaN();
      continue;
    }
    switch (ParseDouble(text, values[k])) {
      case ParseResult::kOk: break;
      case ParseResult::kNotANumber:
        if (static_cast<int>(k) == time_column_ && ParseIso8601(text, values[k])) break;
        throw DataError(where() + ": " + Quoted(text) +
                        (static_cast<int>(k) == time_column_
                             ? " is neither a number of seconds nor an ISO 8601 date-time"
                             : " is not a number"));
      case ParseResult::kNotFinite:
        throw DataError(where() + ": value " + Quoted(text) + " is not finite");
    }
  }
  return true;
}

// --- CsvWriter --------------------------------------------------------------------------------

CsvWriter::CsvWriter(std::filesystem::path file, const std::vector<std::string>& header)
    : file_(std::move(file)), columns_(header.size()) {
  for (std::size_t i = 0; i < header.size(); ++i) {
    if (header[i].find_first_of(",\r\n") != std::string::npos) {
      throw RunError("cannot write '" + file_.string() + "': column " + std::to_string(i + 1) +
                     " name " + Quoted(header[i]) + " contains a comma or a line break");
    }
  }
  stream_ = std::fopen(file_.c_str(), "wb");
  if (stream_ == nullptr) {
    const int error = errno;
    throw RunError("cannot open '" + file_.string() + "' for writing: " + ErrnoMessage(error));
  }
  buffer_.resize(kBufferSize);
  try {
    for (std::size_t i = 0; i < header.size(); ++i) {
      const std::string& name = header[i];
      if (used_ + name.size() + 1 > buffer_.size()) Flush();
      if (name.size() + 1 > buffer_.size()) {
        // A name bigger than the buffer goes straight to the file.
        if (std::fwrite(name.data(), 1, name.size(), stream_) != name.size()) {
          const int error = errno;
          throw RunError("cannot write '" + file_.string() + "': " + ErrnoMessage(error));
        }
      } else {
        std::memcpy(buffer_.data() + used_, name.data(), name.size());
        used_ += name.size();
      }
      buffer_[used_++] = i + 1 < header.size() ? ',' : '\n';
    }
    if (header.empty()) buffer_[used_++] = '\n';
  } catch (...) {
    std::fclose(stream_);
    stream_ = nullptr;
    throw;
  }
}

CsvWriter::~CsvWriter() {
  if (stream_ == nullptr) return;
  // Close() was not called: best effort, errors cannot be reported from here.
  if (used_ > 0) std::fwrite(buffer_.data(), 1, used_, stream_);
  std::fclose(stream_);
}

void CsvWriter::Write(std::span<const double> values) {
  FDI_DEMAND(stream_ != nullptr, "CsvWriter::Write after Close");
  FDI_DEMAND(values.size() == columns_, "CsvWriter::Write needs one value per header column");
  char* const data = buffer_.data();
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (used_ + kMaxValueChars > buffer_.size()) Flush();
    char* const out = data + used_;
    const std::to_chars_result result = std::to_chars(out, out + kMaxValueChars - 1, values[i]);
    *result.ptr = i + 1 < values.size() ? ',' : '\n';
    used_ += static_cast<std::size_t>(result.ptr - out) + 1;
  }
  if (values.empty()) {
    if (used_ + 1 > buffer_.size()) Flush();
    data[used_++] = '\n';
  }
}

std::uint64_t CsvWriter::bytes() const {
  const long flushed = stream_ != nullptr ? std::ftell(stream_) : 0;
  return static_cast<std::uint64_t>(flushed > 0 ? flushed : 0) + used_;
}

void CsvWriter::Flush() {
  if (used_ == 0) return;
  const std::size_t size = std::exchange(used_, 0);
  errno = 0;
  if (std::fwrite(buffer_.data(), 1, size, stream_) != size) {
    const int error = errno != 0 ? errno : EIO;
    throw RunError("cannot write '" + file_.string() + "': " + ErrnoMessage(error));
  }
}

void CsvWriter::Close() {
  if (stream_ == nullptr) return;
  std::FILE* const stream = std::exchange(stream_, nullptr);
  const std::size_t size = std::exchange(used_, 0);
  // The first failure wins; EIO stands in should the C library not have set errno.
  int error = 0;
  auto fail = [&error] {
    if (error == 0) error = errno != 0 ? errno : EIO;
  };
  errno = 0;
  if (size > 0 && std::fwrite(buffer_.data(), 1, size, stream) != size) fail();
  if (std::fflush(stream) != 0) fail();
  if (std::ferror(stream)) fail();
  if (std::fclose(stream) != 0) fail();
  if (error != 0) throw RunError("cannot write '" + file_.string() + "': " + ErrnoMessage(error));
}

}  // namespace fdi
