// Feeds a ship scenario to fdi::ship::ParseScenario, then draws runs from what it accepts, as the
// plant starts a run: the faults of three run seeds (Scenario::FaultsOfRun) and the random
// staircases of each profile (Profile::Draw), checking what the draws promise. A staircase whose
// run holds more than kMaxDwells of its shortest dwell is not drawn: the drawing is linear in
// that count, which the file sets (1e12 s in dwells of 1e-9 s).

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <random>
#include <string>
#include <string_view>

#include "fdi/error.hpp"
#include "fdi/random.hpp"
#include "fuzz/fuzz_support.hpp"
#include "plants/ship_propulsion/scenario.hpp"

namespace {

using fdi::fuzz::Require;
using fdi::ship::FaultSpec;
using fdi::ship::Profile;
using fdi::ship::Scenario;

constexpr double kMaxDwells = 1e4;

void DrawFaults(const Scenario& s, std::uint64_t run_seed) {
  const auto faults = s.FaultsOfRun(run_seed);
  Require(faults.size() == (s.faults_per_run ? *s.faults_per_run : s.faults.size()),
          "a run draws faults_per_run faults, or every fault line");
  for (const FaultSpec& f : faults) {
    Require(!f.start_range && !f.duration_range && !f.size_range && !f.random_sign,
            "the faults of a run have their ranges and signs drawn");
    Require(std::isfinite(f.start) && std::isfinite(f.duration) && std::isfinite(f.size),
            "a run draws finite starts, durations and sizes");
    // The line the fault was drawn from: the same origin.
    const auto line = std::find_if(s.faults.begin(), s.faults.end(),
                                   [&](const FaultSpec& l) { return l.origin == f.origin; });
    Require(line != s.faults.end(), "a drawn fault comes from a fault line");
    if (line->start_range) {
      Require(f.start >= line->start_range->lo && f.start <= line->start_range->hi,
              "a drawn start lies in its range");
    }
  }
  const auto again = s.FaultsOfRun(run_seed);
  for (std::size_t i = 0; i < faults.size(); ++i) {
    Require(again[i].origin == faults[i].origin && again[i].start == faults[i].start &&
                again[i].duration == faults[i].duration && again[i].size == faults[i].size,
            "the same run seed draws the same faults");
  }
}

void DrawProfile(const Profile& p, double duration, std::mt19937_64& rng) {
  if (p.random && duration / p.dwell_min > kMaxDwells) return;
  const auto steps = p.Draw(rng, duration);
  if (!p.random) return;
  double last = 0.0;
  for (const Profile::Step& step : steps) {
    Require(step.t > last && step.t < duration, "staircase steps increase within the run");
    Require(step.value >= p.level_lo && step.value <= p.level_hi, "levels lie in their range");
    last = step.t;
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  Scenario s;
  try {
    s = fdi::ship::ParseScenario(text, "fuzz.ini");
  } catch (const fdi::Error&) {
    return 0;
  }
  for (const std::uint64_t run_seed : {std::uint64_t{0}, std::uint64_t{1}, ~std::uint64_t{0}}) {
    DrawFaults(s, run_seed);
    // The plant's profile generator of this run.
    std::mt19937_64 rng = fdi::StreamOf(fdi::RunSeed(s.seed, run_seed), 0x5bd1e995ULL);
    DrawProfile(s.lever, s.duration, rng);
    DrawProfile(s.pitch, s.duration, rng);
    DrawProfile(s.shaft_speed, s.duration, rng);
  }
  return 0;
}
