// Feeds a CSV file to fdi::CsvReader: the input is written to one temporary file of the process
// (rewritten for each input, removed at exit), then read as a data file is read: the header, a
// column looked up by name, and every row. The input's first byte picks the options: the
// delimiter, whether missing values are allowed, and whether the first column is a time column
// (ISO 8601 date-times); the rest is the file. The fuzz build gives the reader a buffer of 64
// bytes (FDI_CSV_BUFFER_SIZE), so that lines cross its refills.

#include <unistd.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "fdi/csv.hpp"
#include "fdi/error.hpp"
#include "fuzz/fuzz_support.hpp"

namespace {

using fdi::fuzz::Require;

// The temporary file, open for writing for the life of the process.
struct TempFile {
  std::string path;
  int fd = -1;
};

const TempFile& CsvFile() {
  static const TempFile file = [] {
    TempFile f{fdi::fuzz::TempTemplate("csv")};
    f.fd = mkstemp(f.path.data());
    if (f.fd < 0) {
      std::perror("mkstemp");
      std::abort();
    }
    return f;
  }();
  // Registered once `file` is built, so it runs before `file` is destroyed.
  [[maybe_unused]] static const int cleanup = std::atexit([] { std::remove(file.path.c_str()); });
  return file;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // Written in place, then cut to size: a file truncated to nothing and written again is flushed
  // to disk when closed (ext4), which would cost milliseconds per input.
  const TempFile& file = CsvFile();
  fdi::CsvOptions options;
  const std::uint8_t pick = size > 0 ? data[0] : 0;
  if (size > 0) {
    static constexpr char kDelimiters[] = {',', ';', '\t', '|'};
    options.delimiter = kDelimiters[pick & 3];
    options.missing_allowed = (pick & 4) != 0;
    if (options.missing_allowed) options.missing_values = {"NA", "nan"};
    ++data;
    --size;
  }
  Require(pwrite(file.fd, data, size, 0) == static_cast<ssize_t>(size) &&
              ftruncate(file.fd, static_cast<off_t>(size)) == 0,
          "the temporary CSV file is written");
  try {
    if ((pick & 8) != 0) {
      // The first column's name, as the reader will split it: the time column.
      fdi::CsvReader probe(file.path, options);
      options.time_column = probe.header().front();
    }
    fdi::CsvReader reader(file.path, options);
    const auto& header = reader.header();
    Require(!header.empty(), "a header has a column");
    Require(reader.Column(header.back()) == static_cast<int>(header.size()) - 1,
            "a column is found by its name");
    Require(reader.Column("") == -1, "no column has an empty name");
    std::vector<double> values(header.size());
    std::int64_t last = reader.line();
    while (reader.Next(values)) {
      Require(reader.line() > last, "rows come in line order");
      last = reader.line();
      for (const double v : values) {
        Require(std::isfinite(v) || (options.missing_allowed && std::isnan(v)),
                "values are finite, or NaN where missing values are allowed");
      }
    }
    (void)reader.RequireColumn(header.front(), "fuzz");
  } catch (const fdi::Error&) {
  }
  return 0;
}
