#pragma once

// Scenario files of the ship (docs/ship-benchmark.md): the common part of fdi/scenario.hpp
// (duration, sample period, seed, `fault =` and `drift =` lines, faults_per_run) with the ship's
// control mode, initial setting and reference step lists or random staircases.

#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "fdi/scenario.hpp"

namespace fdi::ship {

using scenario::DriftSpec;
using scenario::FaultSpec;
using scenario::kMaxFaultLines;
using scenario::kMaxLevels;
using scenario::kMaxSamples;
using scenario::kMaxScenarioBytes;
using scenario::kMaxScenarioLineBytes;
using scenario::Profile;
using scenario::Range;

struct Scenario : scenario::Common {
  bool separate = false;  // mode = separate (else combinator)
  std::optional<double> initial_lever, initial_pitch, initial_shaft_speed;
  Profile lever, pitch, shaft_speed;
};

/// The ship's keys, its five faults (shaft_speed_low takes kind=offset|loss, pitch_leak
/// rise=SECONDS) and its four drifting parameters.
const scenario::Syntax& ScenarioSyntax();

/// The faults a scenario may name, with their default sizes.
std::vector<std::pair<std::string, double>> KnownFaults();

/// The parameters a `drift =` line may name, with what they are.
const std::vector<std::pair<std::string, std::string>>& DriftParameters();

/// Parses a ship scenario (see scenario::Reader). Errors are fdi::ConfigError naming
/// `name:line`, the key and the value.
Scenario ParseScenario(std::string_view text, const std::string& name);

}  // namespace fdi::ship
