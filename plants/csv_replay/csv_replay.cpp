// csv_replay: replays a recorded CSV file as a plant, so a chain runs on a user's own data.
//
// The file has a header row of channel names and one row per sample. An optional time column
// (default `t`) gives the start time and, unless `sample_period` is set, the sample period (its
// first step); every step must keep the period (a gap or a jitter beyond 1e-6 of the period is an
// error naming the line). Without a time column, `sample_period` must be given. Columns named
// `fault_<name>` are ground-truth fault flags (optional), each value 0 or 1; every other column is
// a measured channel. The file is streamed: memory does not grow with its length, and a line
// longer than `max_line_bytes` is an error.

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
          "Column with the sample times [s]; when the file has no such column, set sample_period");
    s.Optional("sample_period", ParamType::kDouble, "s",
               "Time between rows (default: the first step of the time column, which must then "
               "keep it)")
        .Min(1e-9);
    s.Add("channels", ParamType::kList, "", "",
          "Columns to replay (default: all but the time column)");
    s.Add("max_line_bytes", static_cast<int>(CsvReader::kMaxLineBytes), "bytes",
          "The longest line of the file (a longer one is an error)")
        .Min(64)
        .Max(1 << 30);
  }

  explicit CsvReplay(const Params& p)
      : Plant(p),
        file_(p.GetPath("file")),
        max_line_bytes_(static_cast<std::size_t>(p.GetInt("max_line_bytes"))),
        limit_key_("[" + section() + "] max_line_bytes") {
    CsvReader reader(file_, max_line_bytes_, limit_key_);
    time_column_ = reader.Column(p.GetString("time_column"));
    std::vector<std::string> wanted = p.GetList("channels");
    if (wanted.empty()) {
      for (std::size_t c = 0; c < reader.header().size(); ++c) {
        if (static_cast<int>(c) != time_column_) wanted.push_back(reader.header()[c]);
      }
    }
    for (const auto& name : wanted) {
      columns_.push_back(reader.RequireColumn(name, "[" + section() + "] channels"));
      const bool flag = name.starts_with(kFaultFlagPrefix);
      if (flag) flags_.push_back(columns_.size() - 1);
      DeclareOutput(name, flag ? ChannelKind::kFaultFlag : ChannelKind::kMeasured);
    }
    row_.resize(reader.header().size());
    if (p.Has("sample_period")) period_ = p.GetDouble("sample_period");
    if (time_column_ < 0) {
      if (period_ == 0.0) {
        throw ConfigError("[" + section() + "]: '" + file_.string() + "' has no time column '" +
                          p.GetString("time_column") +
                          "'; set sample_period (the time between rows).");
      }
      return;
    }
    // With a time column: it gives the start time, and the period when sample_period is not set.
    if (!reader.Next(row_)) throw DataError("'" + file_.string() + "' has no data rows.");
    start_time_ = row_[static_cast<std::size_t>(time_column_)];
    const std::int64_t first_line = reader.line();
    const bool second = reader.Next(row_);
    if (period_ > 0.0) {
      if (second)
        CheckStep(row_[static_cast<std::size_t>(time_column_)], start_time_, reader.line());
      return;
    }
    if (!second) {
      throw DataError("'" + file_.string() +
                      "' has a single row, so its time column cannot give the sample period; "
                      "set sample_period.");
    }
    period_ = SnapPeriod(row_[static_cast<std::size_t>(time_column_)] - start_time_, start_time_);
    if (!(period_ > 0.0)) {
      throw DataError(file_.string() + ":" + std::to_string(reader.line()) + ": time " +
                      parse::Format(row_[static_cast<std::size_t>(time_column_)]) +
                      " does not come after " + parse::Format(start_time_) + " on line " +
                      std::to_string(first_line) + ".");
    }
  }

 private:
  // Each step must be one period; the tolerance allows 1e-6 of a period plus the rounding of
  // large time stamps (epoch seconds carry only ~1e-7 s).
  void CheckStep(double t, double previous, std::int64_t line) const {
    const double expected = previous + period_;
    if (std::abs(t - expected) > 1e-6 * period_ + 4.0 * Ulp(t)) {
      throw DataError(file_.string() + ":" + std::to_string(line) + ": time " + parse::Format(t) +
                      " breaks the sample period " + parse::Format(period_) + " s (expected " +
                      parse::Format(expected) + "); resample the recording to a fixed period.");
    }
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
    reader_.reset();
    reader_.emplace(file_, max_line_bytes_, limit_key_);
    k_ = 0;
  }

  bool DoStep(std::span<double> out) override {
    if (!reader_->Next(row_)) return false;
    if (time_column_ >= 0) {
      const double t = row_[static_cast<std::size_t>(time_column_)];
      CheckStep(t, k_ == 0 ? start_time_ - period_ : previous_, reader_->line());
      previous_ = t;
    }
    for (std::size_t i = 0; i < columns_.size(); ++i) {
      out[i] = row_[static_cast<std::size_t>(columns_[i])];
    }
    for (const std::size_t i : flags_) {
      if (out[i] != 0.0 && out[i] != 1.0) {
        const auto column = static_cast<std::size_t>(columns_[i]);
        throw DataError(file_.string() + ":" + std::to_string(reader_->line()) + ": column " +
                        std::to_string(column + 1) + " (" + Quote(reader_->header()[column]) +
                        ") holds " + parse::Format(out[i]) +
                        "; a fault flag is 0 (no fault) or 1 (the fault is present).");
      }
    }
    ++k_;
    return true;
  }

  double DoSamplePeriod() const override { return period_; }
  double DoStartTime() const override { return start_time_; }

  std::filesystem::path file_;
  std::size_t max_line_bytes_;
  std::string limit_key_;
  int time_column_ = -1;
  std::vector<int> columns_;
  std::vector<std::size_t> flags_;  // the places in columns_ of fault flags
  std::vector<double> row_;
  double start_time_ = 0.0;
  double period_ = 0.0;
  std::optional<CsvReader> reader_;
  std::int64_t k_ = 0;
  double previous_ = 0.0;
};

}  // namespace fdi::plugins

FDI_PLUGIN(fdi::plugins::CsvReplay, "1.0.0",
           "Replays a recorded CSV (header of channel names; optional time and fault_<name> "
           "columns) as a plant")
