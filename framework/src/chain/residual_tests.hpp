#pragma once

#include <vector>

#include "fdi/config.hpp"
#include "fdi/decision.hpp"
#include "stages.hpp"
#include "wiring.hpp"

namespace fdi::chain {

/// The decision of the `[test.NAME]` sections and `[decision]`, resolved against the wired chain:
/// each test's residual, limits, detector and gates become bus channels, and the decision's own
/// channels
/// (`<test>.alarm` for each test, then `blind`) are added to `w`. Resolved sections are appended
/// to `resolved`; holds are counted in samples of `sample_period`.
Decision MakeDecision(const Config& config, const std::vector<Slot>& slots, Wiring& w,
                      double sample_period, std::vector<Params>& resolved);

}  // namespace fdi::chain
