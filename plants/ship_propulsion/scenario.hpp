#pragma once

// Scenario files of SHIP_BENCHMARK.md: duration, sample period, seed, control mode, initial
// setting, reference step lists or random staircases, and repeated `fault =` lines.

#include <cstdint>
#include <optional>
#include <random>
#include <string>
#include <string_view>
#include <vector>

namespace fdi::ship {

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

  /// The steps of the staircase for one run (the given steps when not random).
  std::vector<Step> Draw(std::mt19937_64& rng, double duration) const;
};

struct FaultSpec {
  std::string name;
  double start = 0.0;
  double duration = 0.0;
  double size = 0.0;
  std::string kind = "offset";  // shaft_speed_low: offset or loss
  double rise = 100.0;          // pitch_leak: seconds to reach its full size
  std::string origin;           // "file:line"
};

struct Scenario {
  std::string name;
  double duration = 0.0;
  double sample_period = 1.0;
  std::uint64_t seed = 1;
  bool separate = false;  // mode = separate (else combinator)
  std::optional<double> initial_lever, initial_pitch, initial_shaft_speed;
  Profile lever, pitch, shaft_speed;
  std::vector<FaultSpec> faults;
};

/// The faults a scenario may name, with their default sizes.
const std::vector<std::pair<std::string, double>>& KnownFaults();

/// Parses a scenario: top-level `key = value` lines or a `[scenario]` section; `#` comments.
/// Errors are fdi::ConfigError naming `name:line`, the key and the value.
Scenario ParseScenario(std::string_view text, const std::string& name);

}  // namespace fdi::ship
