#include "fdi/csv.hpp"

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <cstring>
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

std::string_view Trim(std::string_view text) {
  std::size_t first = 0;
  while (first < text.size() && IsBlankChar(text[first])) ++first;
  std::size_t last = text.size();
  while (last > first && IsBlankChar(text[last - 1])) --last;
  return text.substr(first, last - first);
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

}  // namespace

// --- CsvReader --------------------------------------------------------------------------------

CsvReader::CsvReader(std::filesystem::path file, std::size_t max_line_bytes, std::string limit_key)
    : file_(std::move(file)), max_line_bytes_(max_line_bytes), limit_key_(std::move(limit_key)) {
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

    const std::string where = at + "header column ";
    std::unordered_map<std::string_view, std::size_t> seen;
    std::size_t start = 0;
    while (true) {
      const std::size_t comma = line.find(',', start);
      const std::size_t stop = comma == std::string_view::npos ? line.size() : comma;
      const std::string_view name = Trim(line.substr(start, stop - start));
      const std::size_t column = header_.size() + 1;
      if (name.empty()) throw DataError(where + std::to_string(column) + " has an empty name");
      if (name.find('\t') != std::string_view::npos) {
        throw DataError(where + std::to_string(column) + " " + Quoted(name) +
                        " holds a tab; columns are separated by commas");
      }
      if (name.find('"') != std::string_view::npos) {
        throw DataError(where + std::to_string(column) + " " + Quoted(name) +
                        " holds a '\"'; names are written without quotes");
      }
      if (column > kMaxColumns) {
        throw DataError(at + "the header has more than " + std::to_string(kMaxColumns) +
                        " columns, the most a CSV file may have");
      }
      header_.emplace_back(name);
      const auto [it, inserted] = seen.emplace(name, column);
      if (!inserted) {
        throw DataError(where + std::to_string(column) + " " + Quoted(name) +
                        " repeats the name of column " + std::to_string(it->second));
      }
      if (comma == std::string_view::npos) break;
      start = comma + 1;
    }
  } catch (...) {
    std::fclose(stream_);
    stream_ = nullptr;
    throw;
  }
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
                        ": the line is longer than " + ByteSize(max_line_bytes_);
  message += limit_key_.empty() ? ", the longest line fdi reads of a CSV file"
                                : "; raise " + limit_key_ + " to read longer lines";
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
        if (carry_.size() + length > max_line_bytes_ + 1) LineTooLong();
        begin_ += length + 1;
        if (carry_.empty()) {
          line = std::string_view(start, length);
        } else {
          carry_.append(start, length);
          line = carry_;
        }
        break;
      }
      if (carry_.size() + available > max_line_bytes_ + 1) LineTooLong();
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
  if (line.size() > max_line_bytes_) LineTooLong();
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

  const std::size_t columns = header_.size();
  auto ragged = [&] {
    std::size_t fields = 1;
    for (const char c : line) fields += c == ',' ? 1 : 0;
    return DataError(file_.string() + ":" + std::to_string(line_) + ": row has " +
                     std::to_string(fields) + " fields, the header has " + std::to_string(columns));
  };
  const char* cursor = line.data();
  const char* const line_end = cursor + line.size();
  std::size_t k = 0;
  while (true) {
    const void* comma = std::memchr(cursor, ',', static_cast<std::size_t>(line_end - cursor));
    const char* field_end = comma != nullptr ? static_cast<const char*>(comma) : line_end;
    if (k == columns) throw ragged();
    const char* first = cursor;
    while (first < field_end && IsBlankChar(*first)) ++first;
    const char* last = field_end;
    while (last > first && IsBlankChar(last[-1])) --last;
    const std::string_view text(first, static_cast<std::size_t>(last - first));
    auto where = [&] {
      return file_.string() + ":" + std::to_string(line_) + ": column " + std::to_string(k + 1) +
             " (" + Quoted(header_[k]) + ")";
    };
    if (text.empty()) throw DataError(where() + " is empty");
    switch (ParseDouble(text, values[k])) {
      case ParseResult::kOk: break;
      case ParseResult::kNotANumber:
        throw DataError(where() + ": " + Quoted(text) + " is not a number");
      case ParseResult::kNotFinite:
        throw DataError(where() + ": value " + Quoted(text) + " is not finite");
    }
    ++k;
    if (comma == nullptr) break;
    cursor = field_end + 1;
  }
  if (k != columns) throw ragged();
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
