// csv_replay: replays a recorded CSV file as a plant, so a chain runs on a user's own data.
//
// The file has a header row of channel names and one row per sample, its fields separated by
// `delimiter` and quoted or not. An optional time column (default `t`) holds seconds or ISO 8601
// date-times; it gives the start time and, unless `sample_period` is set, the sample period (its
// first step). Columns named `fault_<name>` are ground-truth fault flags (optional), each value 0
// or 1; every other column is a measured channel.
//
// Rows must keep the period: a step of one period is the next sample, a step of several is a gap
// (the rows between are missing), anything else is an error naming the line, unless `resample`
// is set: then each sample at t_0 + k T is interpolated linearly between the rows around it (a
// fault flag takes the row at or before it), and rows further apart than `max_gap` make a gap.
// A missing value (an empty field or one of `missing_values`) and a gap are handled by `missing`:
// an error naming the line (the default), `hold` (the last values stand in), or `skip` (the row
// is dropped, and the chain starts its warm-up afresh after the gap). The file is streamed:
// memory does not grow with its length, and a line longer than `max_line_bytes` is an error.

#include <cmath>
#include <optional>

#include "fdi/csv.hpp"
#include "fdi/plugin.hpp"
#include "fdi/text.hpp"

namespace fdi::plugins {

class CsvReplay final : public Plant {
 public:
  static void DeclareParams(ParamSchema& s) {
    s.Required("file", ParamType::kPath, "",
               "The CSV file to replay (header row of channel names)");
    s.Add("time_column", "t", "",
          "Column with the sample times, in seconds or as ISO 8601 date-times; when the file has "
          "no such column, set sample_period");
    s.Optional("sample_period", ParamType::kDouble, "s",
               "Time between samples (default: the first step of the time column, which must "
               "then keep it; required with resample)")
        .Min(1e-9);
    s.Add("channels", ParamType::kList, "", "",
          "Columns to replay (default: all but the time column)");
    s.Add("delimiter", ",", "",
          "The character between fields: one character, or tab (a quote, a space or a line "
          "break cannot be one)");
    s.Add("missing", "error", "",
          "A missing value or a gap in the time column: error (name the line), hold (the last "
          "values stand in) or skip (drop the row; the chain's warm-up starts afresh after the "
          "gap)")
        .Choices({"error", "hold", "skip"});
    s.Add("missing_values", ParamType::kList, "NA NaN nan", "",
          "Fields read as a missing value, besides an empty one");
    s.Add("resample", false, "",
          "Interpolate the rows to samples every sample_period (linearly; fault flags from the "
          "row at or before), instead of refusing rows off the period");
    s.Optional("max_gap", ParamType::kDouble, "s",
               "resample: rows further apart than this make a gap (default: 2 sample periods)")
        .Min(1e-9);
    s.Add("max_line_bytes", static_cast<int>(CsvReader::kMaxLineBytes), "bytes",
          "The longest line of the file (a longer one is an error)")
        .Min(64)
        .Max(1 << 30);
  }

  explicit CsvReplay(const Params& p) : Plant(p), file_(p.GetPath("file")) {
    options_.max_line_bytes = static_cast<std::size_t>(p.GetInt("max_line_bytes"));
    options_.limit_key = Key("max_line_bytes");
    options_.delimiter = Delimiter(p.GetString("delimiter"));
    options_.time_column = p.GetString("time_column");
    const std::string missing = p.GetString("missing");
    policy_ = missing == "hold"   ? Policy::kHold
              : missing == "skip" ? Policy::kSkip
                                  : Policy::kError;
    options_.missing_allowed = policy_ != Policy::kError;
    options_.missing_values = p.GetList("missing_values");
    options_.missing_key = Key("missing") + " = hold or skip";
    resample_ = p.GetBool("resample");

    CsvReader reader(file_, options_);
    time_column_ = reader.Column(options_.time_column);
    std::vector<std::string> wanted = p.GetList("channels");
    if (wanted.empty()) {
      for (std::size_t c = 0; c < reader.header().size(); ++c) {
        if (static_cast<int>(c) != time_column_) wanted.push_back(reader.header()[c]);
      }
    }
    for (const auto& name : wanted) {
      columns_.push_back(reader.RequireColumn(name, Key("channels")));
      const bool flag = name.starts_with(kFaultFlagPrefix);
      if (flag) flags_.push_back(columns_.size() - 1);
      DeclareOutput(name, flag ? ChannelKind::kFaultFlag : ChannelKind::kMeasured);
    }
    if (p.Has("sample_period")) period_ = p.GetDouble("sample_period");
    if (resample_ && (period_ == 0.0 || time_column_ < 0)) {
      throw ConfigError(Key("resample") + " = true needs a time column ('" + options_.time_column +
                        "' in '" + file_.string() +
                        "') and sample_period, the period to resample to.");
    }
    max_gap_ = p.Has("max_gap") ? p.GetDouble("max_gap") : 2.0 * period_;
    if (p.Has("max_gap") && !resample_) {
      throw ConfigError(Key("max_gap") + " applies to resampling; set " + Key("resample") +
                        " = true, or leave max_gap out.");
    }
    if (time_column_ < 0) {
      if (period_ == 0.0) {
        throw ConfigError("[" + section() + "]: '" + file_.string() + "' has no time column '" +
                          options_.time_column + "'; set sample_period (the time between rows).");
      }
      return;
    }
    // With a time column: it gives the start time, and the period when sample_period is not set.
    Open();
    Row first, second;
    if (!Read(first)) throw DataError("'" + file_.string() + "' has no data rows.");
    start_time_ = first.t;
    const bool more = Read(second);
    if (period_ > 0.0) {
      const std::int64_t steps = more && !resample_ ? Periods(second.t, first.t, second.line) : 1;
      if (steps > 1 && policy_ == Policy::kError) GapError(second, first.t, steps - 1);
    } else {
      if (!more) {
        throw DataError("'" + file_.string() +
                        "' has a single row, so its time column cannot give the sample period; "
                        "set sample_period.");
      }
      period_ = SnapPeriod(second.t - start_time_, start_time_);
      if (!(period_ > 0.0)) {
        throw DataError(file_.string() + ":" + std::to_string(second.line) + ": time " +
                        parse::Format(second.t) + " does not come after " +
                        parse::Format(start_time_) + " on line " + std::to_string(first.line) +
                        ".");
      }
    }
    reader_.reset();
  }

 private:
  enum class Policy { kError, kHold, kSkip };

  // One usable row of the file: its time, the replayed columns, its line.
  struct Row {
    double t = 0.0;
    std::vector<double> values;
    std::int64_t line = 0;
  };

  std::string Key(const std::string& key) const { return "[" + section() + "] " + key; }

  // Opens the file afresh, to read the replayed columns (and the time column) only.
  void Open() {
    reader_.reset();
    reader_.emplace(file_, options_);
    reader_->Select(columns_);
  }

  char Delimiter(const std::string& text) const {
    if (text == "tab" || text == "\\t") return '\t';
    if (text.size() != 1 || text[0] == '"' || text[0] == ' ' || text[0] == '\n' ||
        text[0] == '\r') {
      throw ConfigError(Key("delimiter") + " = " + Quote(text) +
                        ": give one character other than a quote or a space (',', ';', '|'), "
                        "or tab.");
    }
    return text[0];
  }

  // Reads the next usable row into `row`: a row with a missing value is dropped (skip) or takes
  // the last row's values where it misses them (hold). False at the end of the file.
  bool Read(Row& row) {
    row_.resize(reader_->header().size());
    while (reader_->Next(row_)) {
      row.line = reader_->line();
      row.values.resize(columns_.size());
      bool complete = true;
      for (std::size_t i = 0; i < columns_.size(); ++i) {
        row.values[i] = row_[static_cast<std::size_t>(columns_[i])];
        complete = complete && !std::isnan(row.values[i]);
      }
      row.t = time_column_ >= 0 ? row_[static_cast<std::size_t>(time_column_)] : 0.0;
      if (std::isnan(row.t)) {
        if (policy_ == Policy::kSkip) {
          ++dropped_;
          continue;
        }
        throw DataError(file_.string() + ":" + std::to_string(row.line) +
                        ": the time is missing; a time cannot be held (set " + Key("missing") +
                        " = skip to drop the row).");
      }
      if (!complete) {
        if (policy_ == Policy::kSkip) {
          ++dropped_;
          continue;
        }
        for (std::size_t i = 0; i < columns_.size(); ++i) {
          if (!std::isnan(row.values[i])) continue;
          if (!has_last_) {
            const auto column = static_cast<std::size_t>(columns_[i]);
            throw DataError(file_.string() + ":" + std::to_string(row.line) + ": column " +
                            std::to_string(column + 1) + " (" + Quote(reader_->header()[column]) +
                            ") is missing in the first row, so there is no value to hold.");
          }
          row.values[i] = last_[i];
        }
      }
      CheckFlags(row);
      last_ = row.values;
      has_last_ = true;
      return true;
    }
    return false;
  }

  void CheckFlags(const Row& row) const {
    for (const std::size_t i : flags_) {
      if (row.values[i] != 0.0 && row.values[i] != 1.0) {
        const auto column = static_cast<std::size_t>(columns_[i]);
        throw DataError(file_.string() + ":" + std::to_string(row.line) + ": column " +
                        std::to_string(column + 1) + " (" + Quote(reader_->header()[column]) +
                        ") holds " + parse::Format(row.values[i]) +
                        "; a fault flag is 0 (no fault) or 1 (the fault is present).");
      }
    }
  }

  // The sample periods from `previous` to `t`: 1 for the next sample, more across a gap. The
  // tolerance allows 1e-6 of a period plus the rounding of large time stamps (epoch seconds carry
  // only ~1e-7 s); a step off the period is an error.
  std::int64_t Periods(double t, double previous, std::int64_t line) const {
    const double steps = std::round((t - previous) / period_);
    const double expected = previous + steps * period_;
    if (steps < 1.0 || std::abs(t - expected) > 1e-6 * period_ + 4.0 * Ulp(t)) {
      const double next = previous + period_;
      throw DataError(file_.string() + ":" + std::to_string(line) + ": time " + parse::Format(t) +
                      (t <= previous ? " does not come after " + parse::Format(previous)
                                     : " breaks the sample period " + parse::Format(period_) +
                                           " s (expected " + parse::Format(next) + ")") +
                      "; set " + Key("resample") +
                      " = true to resample the recording to a fixed period.");
    }
    return static_cast<std::int64_t>(steps);
  }

  [[noreturn]] void GapError(const Row& row, double previous, std::int64_t missing) const {
    throw DataError(file_.string() + ":" + std::to_string(row.line) + ": time " +
                    parse::Format(row.t) + " comes " + parse::Format(row.t - previous) +
                    " s after " + parse::Format(previous) + ": a gap of " +
                    std::to_string(missing) +
                    (missing == 1 ? " missing sample" : " missing samples") + "; set " +
                    Key("missing") + " = hold or skip to replay across gaps.");
  }

  static double Ulp(double t) { return std::nextafter(std::abs(t), HUGE_VAL) - std::abs(t); }

  // The first step of large time stamps is off by their rounding: take the decimal with the
  // fewest digits within two ulps of t0 (0.00099992752 s at t0 = 1.7e9 s is 0.001 s).
  static double SnapPeriod(double step, double t0) {
    if (!(step > 0.0) || !std::isfinite(step)) return step;  // refused by the caller
    const double tolerance = 2.0 * Ulp(t0);
    for (int digits = 1; digits <= 17; ++digits) {
      const double scale =
          std::pow(10.0, digits - 1 - static_cast<int>(std::floor(std::log10(step))));
      const double rounded = std::round(step * scale) / scale;
      if (std::abs(rounded - step) <= tolerance) return rounded;
    }
    return step;
  }

  void DoStart(std::uint64_t /*seed*/) override {
    Open();
    has_last_ = false;
    held_ = 0;
    gap_ = 0;
    grid_ = 0;
    has_next_ = false;
  }

  bool DoStep(std::span<double> out) override {
    gap_ = 0;
    return resample_ ? StepResampled(out) : StepRows(out);
  }

  // Each row a sample; a gap of whole periods is held, skipped or refused.
  bool StepRows(std::span<double> out) {
    if (held_ > 0) {  // a held sample of a gap, then the row after it
      --held_;
      Write(held_ > 0 ? previous_ : next_, out);
      return true;
    }
    dropped_ = 0;
    if (!Read(incoming_)) return false;
    if (time_column_ < 0) {
      gap_ = dropped_;  // rows are consecutive samples: each dropped row is a missing one
    } else if (has_next_) {
      const std::int64_t missing = Periods(incoming_.t, next_.t, incoming_.line) - 1;
      if (missing > 0 && policy_ == Policy::kError) GapError(incoming_, next_.t, missing);
      if (missing > 0 && policy_ == Policy::kHold) {
        std::swap(previous_, next_);
        std::swap(next_, incoming_);
        held_ = missing;  // this sample and missing - 1 more hold the last row, then the new one
        Write(previous_, out);
        return true;
      }
      gap_ = missing;
    }
    has_next_ = true;
    std::swap(next_, incoming_);
    Write(next_, out);
    return true;
  }

  // Samples on the grid t_0 + k T, interpolated between the rows around each.
  bool StepResampled(std::span<double> out) {
    if (!has_next_) {
      if (!Read(next_)) return false;
      previous_ = next_;
      has_next_ = true;
    }
    double g = start_time_ + static_cast<double>(grid_) * period_;
    while (next_.t < g) {  // rows until next_ is at or after g
      if (!Read(incoming_)) return false;
      if (!(incoming_.t > next_.t)) {
        throw DataError(file_.string() + ":" + std::to_string(incoming_.line) + ": time " +
                        parse::Format(incoming_.t) + " does not come after " +
                        parse::Format(next_.t) + " on line " + std::to_string(next_.line) + ".");
      }
      std::swap(previous_, next_);
      std::swap(next_, incoming_);
      if (next_.t - previous_.t > max_gap_ && g < next_.t) {
        // The grid points from g to next_ lie in the gap.
        const auto first_after =
            static_cast<std::int64_t>(std::ceil((next_.t - start_time_) / period_ - 1e-9));
        const std::int64_t missing = first_after - grid_;
        if (policy_ == Policy::kError) GapError(next_, previous_.t, missing);
        if (policy_ == Policy::kSkip) {
          gap_ = missing;
          grid_ = first_after;
          g = start_time_ + static_cast<double>(grid_) * period_;
          previous_ = next_;  // nothing is interpolated across the gap
        }
      }
    }
    const double span = next_.t - previous_.t;
    if (span > max_gap_) {
      Write(g < next_.t ? previous_ : next_, out);  // hold across the gap
    } else {
      const double w = span > 0.0 ? (g - previous_.t) / span : 1.0;
      for (std::size_t i = 0; i < columns_.size(); ++i) {
        out[i] = previous_.values[i] + w * (next_.values[i] - previous_.values[i]);
      }
      for (const std::size_t i : flags_) {
        out[i] = g < next_.t ? previous_.values[i] : next_.values[i];
      }
    }
    ++grid_;
    return true;
  }

  void Write(const Row& row, std::span<double> out) const {
    for (std::size_t i = 0; i < columns_.size(); ++i) out[i] = row.values[i];
  }

  double DoSamplePeriod() const override { return period_; }
  double DoStartTime() const override { return start_time_; }
  std::int64_t DoGap() const override { return gap_; }

  std::filesystem::path file_;
  CsvOptions options_;
  Policy policy_ = Policy::kError;
  bool resample_ = false;
  double max_gap_ = 0.0;
  int time_column_ = -1;
  std::vector<int> columns_;
  std::vector<std::size_t> flags_;  // the places in columns_ of fault flags
  std::vector<double> row_;         // the file's row as read
  std::vector<double> last_;        // the last usable row's values, for hold
  bool has_last_ = false;
  double start_time_ = 0.0;
  double period_ = 0.0;
  std::optional<CsvReader> reader_;
  Row previous_, next_, incoming_;  // rows: before and at (or after) the sample to come, read
  bool has_next_ = false;
  std::int64_t held_ = 0;     // held samples still to write in a gap
  std::int64_t gap_ = 0;      // the gap before the sample last written
  std::int64_t grid_ = 0;     // resample: the index of the next grid point
  std::int64_t dropped_ = 0;  // rows dropped by the last Read
};

}  // namespace fdi::plugins

FDI_PLUGIN(fdi::plugins::CsvReplay, "1.1.0",
           "Replays a recorded CSV (header of channel names; optional time and fault_<name> "
           "columns; quoted fields, any delimiter, ISO 8601 times, missing values and gaps held "
           "or skipped, irregular rows resampled) as a plant")
