#pragma once

// Scenario files of simulated plants (docs/input-formats.md): `key = value` lines with a duration,
// a sample period, a seed, the plant's own keys (set-points, staircases, initial settings) and
// repeated `fault =` and `drift =` lines. Per run, the ranges `lo..hi` of a fault's start,
// duration and size are drawn, and `faults_per_run` lines. A plant names its keys, its faults and
// its drifting parameters in a Syntax; Reader checks a file against it and reads the common part.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <random>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "fdi/export.hpp"

namespace fdi::scenario {

/// A reference signal: steps `t:v, ...` (held from t on), or a seeded random staircase.
struct Profile {
  struct Step {
    double t;
    double value;
  };
  bool given = false;
  bool random = false;
  std::vector<Step> steps;
  double level_lo = 0.0, level_hi = 0.0;    // random: levels drawn uniformly in [lo, hi]
  double dwell_min = 0.0, dwell_max = 0.0;  // random: each level held for a uniform dwell [s]

  /// The steps of the staircase for one run (the given steps when not random): the plant holds
  /// its initial setting for a first dwell, then a new level after each dwell.
  FDI_EXPORT std::vector<Step> Draw(std::mt19937_64& rng, double duration) const;
};

/// Set-points held between their steps and read at increasing times: the step lists of several
/// signals merged into one list of change times, so that a read between two changes costs one
/// comparison.
class FDI_EXPORT Schedule {
 public:
  Schedule() = default;
  /// Signal i holds `initial[i]` until its first step in `steps[i]`, then the value of each step
  /// from its time on.
  Schedule(const std::vector<double>& initial,
           const std::vector<std::vector<Profile::Step>>& steps);
  /// The values at time t (a step at t counts, to within 1e-9 s); t must not go back between two
  /// calls.
  std::span<const double> At(double t) {
    if (t + 1e-9 >= next_t_) Advance(t);
    return {values_.data() + now_ * signals_, signals_};
  }

 private:
  void Advance(double t);

  std::size_t signals_ = 0;
  std::vector<double> times_;   // the change times
  std::vector<double> values_;  // the values before the first change, then after each
  std::size_t now_ = 0;         // the changes passed
  double next_t_ = HUGE_VAL;
};

/// A closed interval [lo, hi] a value of a run is drawn from, uniformly.
struct Range {
  double lo = 0.0;
  double hi = 0.0;
};

/// One `fault =` line. A field written `lo..hi` has its range set, and `start`, `duration` or
/// `size` hold its lo until Common::FaultsOfRun draws the value of a run.
struct FaultSpec {
  std::string name;
  double start = 0.0;
  double duration = 0.0;
  double size = 0.0;
  std::optional<Range> start_range, duration_range, size_range;
  bool random_sign = false;  // sign=random: the size's sign is drawn per run, + or - alike
  /// The fault's own keys (FaultKind::options), each with its value: the line's, or the default.
  std::map<std::string, std::string> options;
  std::string origin;  // "file:line"

  /// The value of the option `key` (every option of the fault's kind has one).
  FDI_EXPORT const std::string& Option(const std::string& key) const;
  double end() const { return start + duration; }
  bool ActiveAt(double t) const { return t >= start && t < start + duration; }
};

/// One `drift =` line: a plant parameter that changes slowly, linearly by the relative `change`
/// from `start` over `duration` seconds, and holds its new value after. Ranges as for faults.
struct DriftSpec {
  std::string parameter;  // one of the Syntax's drift parameters
  double start = 0.0;
  double duration = 0.0;
  double change = 0.0;  // relative: 0.25 is +25 %
  std::optional<Range> start_range, duration_range, change_range;
  std::string origin;  // "file:line"

  /// The parameter's factor on its nominal value at time t: 1 + change * clamp((t - start) /
  /// duration, 0, 1).
  double FactorAt(double t) const {
    const double x = (t - start) / duration;
    return 1.0 + change * (x <= 0.0 ? 0.0 : x >= 1.0 ? 1.0 : x);
  }
};

/// A key a fault line may carry after its size, `key=value`.
struct FaultOption {
  std::string key;
  std::string fallback;  // the value when the line leaves it out
  std::string usage;     // what the value is, for messages: "offset|loss", "SECONDS"
  /// Whether a value is right; `rule` says what is, in the message when not.
  std::function<bool(const std::string&)> valid;
  std::string rule;  // "kind must be offset or loss"
};

/// A fault a plant simulates: its name in `fault =` lines, its size when a line leaves it out,
/// and its own keys.
struct FaultKind {
  std::string name;
  double size = 0.0;
  std::vector<FaultOption> options;
};

/// What a plant's scenario files hold beyond the common keys (duration, sample_period, seed,
/// fault, faults_per_run, and drift when it has drift parameters).
struct Syntax {
  std::vector<std::string> keys;  // the plant's own keys
  std::vector<FaultKind> faults;
  /// The parameters a `drift =` line may name, with what they are (none: no drift lines).
  std::vector<std::pair<std::string, std::string>> drift_parameters;
};

/// The part of a scenario every plant has.
struct Common {
  std::string name;
  double duration = 0.0;
  double sample_period = 1.0;
  std::uint64_t seed = 1;
  std::vector<FaultSpec> faults;
  std::optional<std::size_t> faults_per_run;  // unset: every fault line is active in every run
  std::vector<DriftSpec> drifts;

  /// The samples of a run: duration / sample_period, rounded.
  std::int64_t samples() const { return std::llround(duration / sample_period); }
  /// The faults of the run with seed `run_seed`, in the order of their lines, each with its
  /// ranges and sign drawn (the ranges of the copies are unset): first each line's values, in
  /// line order (start, duration, size, sign), then `faults_per_run` distinct lines, every subset
  /// alike. The draws come from their own generator, seeded from RunSeed(seed, run_seed), so they
  /// do not depend on the noise or the staircases. Without ranges, signs or `faults_per_run` it
  /// returns `faults` unchanged.
  FDI_EXPORT std::vector<FaultSpec> FaultsOfRun(std::uint64_t run_seed) const;
  /// The drifts of the run with seed `run_seed`, each with its ranges drawn (in line order:
  /// start, duration, change), from a generator of their own, so that adding a drift line moves
  /// neither the faults, the noise nor the staircases of a run.
  FDI_EXPORT std::vector<DriftSpec> DriftsOfRun(std::uint64_t run_seed) const;
  /// The controller ticks of `controller_period` seconds in one sample: sample_period must be a
  /// multiple of it, at most 1e6 of them (ConfigError naming the file otherwise).
  FDI_EXPORT int TicksPerSample(double controller_period) const;
  /// The fault names of the lines, each once, in the order they first appear: a plant declares
  /// one flag channel per name, whether or not a run draws it.
  FDI_EXPORT std::vector<std::string> FaultNames() const;
};

/// Limits of a scenario file (docs/input-formats.md): its size, a line, its fault = lines, the
/// samples of a run (duration / sample_period) and the levels of a random staircase (duration
/// over the shortest dwell).
inline constexpr std::uint64_t kMaxScenarioBytes = std::uint64_t{16} << 20;
inline constexpr std::size_t kMaxScenarioLineBytes = std::size_t{64} << 10;
inline constexpr std::size_t kMaxFaultLines = 10000;
inline constexpr double kMaxSamples = 1e12;
inline constexpr double kMaxLevels = 1e6;

/// Reads a scenario: top-level `key = value` lines or a `[scenario]` section; `#` comments;
/// UTF-8 text without control characters but the tab (a leading byte order mark is skipped).
/// The constructor checks every key against the syntax and reads the common part; the plant
/// then reads its own keys with the methods. Errors are fdi::ConfigError naming `name:line`,
/// the key and the value.
class FDI_EXPORT Reader {
 public:
  Reader(std::string_view text, const std::string& name, const Syntax& syntax);

  const Common& common() const { return common_; }
  const std::string& name() const { return common_.name; }

  bool Has(const std::string& key) const { return lines_.contains(key); }
  /// The key's value as written (the key must be set).
  const std::string& Value(const std::string& key) const;
  /// A number in [min, max]; `fallback` when the key is not set.
  double Number(const std::string& key, double min, double max, double fallback) const;
  /// A number in [min, max] the file must set: `why` says what for, when it does not.
  double Required(const std::string& key, double min, double max, const std::string& why) const;
  /// One of `values`; `fallback` when the key is not set.
  std::string Choice(const std::string& key, const std::vector<std::string>& values,
                     const std::string& fallback) const;
  /// A reference signal `key` with values in [min, max], its steps before the end of the run;
  /// `key = random` reads `levels = lo hi` and `dwell = min max`. Unset when the key is not set.
  Profile Staircase(const std::string& key, const std::string& levels, const std::string& dwell,
                    double min, double max) const;
  /// Refuses `key` when set and not `used`: it is read only with `owner`.
  void Stray(const std::string& key, bool used, const std::string& owner) const;
  /// Refuses each key of `keys` that is set: `why` ends the message ("belongs to mode =
  /// separate, and this scenario is in mode = combinator.").
  void Refuse(const std::vector<std::string>& keys, const std::string& why) const;
  /// An error at the key's line (at the file when it is not set).
  [[noreturn]] void Fail(const std::string& key, const std::string& what) const;

 private:
  struct Line {
    std::string value;
    std::string where;
  };
  const Line& At(const std::string& key) const;

  std::map<std::string, Line> lines_;
  Common common_;
};

}  // namespace fdi::scenario
