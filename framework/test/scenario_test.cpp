// Tests of the scenario reader every simulated plant shares (fdi/scenario.hpp), on the syntax of
// a small plant of their own: its keys, a fault with an option of its own, drift lines, the
// schedule of merged set-points against a brute-force reading of the step lists, and the
// generators of a run.

#include "fdi/scenario.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <vector>

#include "fdi/error.hpp"
#include "fdi/random.hpp"
#include "fdi_test_support.hpp"

namespace fdi::scenario {
namespace {

using ::fdi::test::ConfigErrorOf;
using ::testing::HasSubstr;

// A plant with one set-point `level` (a staircase), a `mode`, and two faults: `valve` takes
// `shape=step|ramp`, `sensor` nothing; one drifting parameter.
const Syntax& Toy() {
  static const Syntax syntax = [] {
    Syntax s;
    s.keys = {"mode", "level", "level_levels", "dwell", "initial_level"};
    s.faults = {{"valve",
                 0.5,
                 {{"shape", "step", "step|ramp",
                   [](const std::string& v) { return v == "step" || v == "ramp"; },
                   "shape must be step or ramp"}}},
                {"sensor", -0.1, {}}};
    s.drift_parameters = {{"gain", "the actuator's gain"}};
    return s;
  }();
  return syntax;
}

std::string ErrorOf(const std::string& text) {
  return ConfigErrorOf([&] { Reader(text, "toy.ini", Toy()); });
}

TEST(ScenarioReader, ReadsTheCommonPartAndLeavesThePlantKeysToThePlant) {
  const Reader r(
      "duration = 100\nsample_period = 0.5\nseed = 7\nmode = fast\nlevel = 10:1, 20:2\n"
      "fault = valve 10 20\nfault = sensor 30 40 0.2\nfault = valve 50 5 0.7 shape=ramp\n"
      "drift = gain 0 100 -0.1\nfaults_per_run = 2\n",
      "toy.ini", Toy());
  const Common& c = r.common();
  EXPECT_EQ(c.duration, 100.0);
  EXPECT_EQ(c.sample_period, 0.5);
  EXPECT_EQ(c.samples(), 200);
  EXPECT_EQ(c.seed, 7u);
  ASSERT_EQ(c.faults.size(), 3u);
  EXPECT_EQ(c.faults[0].size, 0.5);  // the kind's default
  EXPECT_EQ(c.faults[0].Option("shape"), "step");
  EXPECT_EQ(c.faults[1].size, 0.2);
  EXPECT_EQ(c.faults[2].Option("shape"), "ramp");
  EXPECT_EQ(c.faults[0].origin, "toy.ini:6");
  EXPECT_EQ(c.FaultNames(), (std::vector<std::string>{"valve", "sensor"}));
  ASSERT_EQ(c.drifts.size(), 1u);
  EXPECT_EQ(c.drifts[0].change, -0.1);
  EXPECT_EQ(c.faults_per_run, 2u);
  EXPECT_EQ(r.Choice("mode", {"fast", "slow"}, "slow"), "fast");
  EXPECT_EQ(r.Number("initial_level", 0, 1, 0.25), 0.25);  // not set: the fallback
  const Profile level = r.Staircase("level", "level_levels", "dwell", 0, 5);
  ASSERT_EQ(level.steps.size(), 2u);
  EXPECT_EQ(level.steps[1].t, 20.0);
  EXPECT_EQ(level.steps[1].value, 2.0);
}

TEST(ScenarioReader, ErrorsNameTheLineTheKeyAndTheValue) {
  EXPECT_THAT(ErrorOf("duration = 100\nlevle = 3\n"),
              HasSubstr("toy.ini:2: unknown scenario key 'levle'; did you mean 'level'?"));
  EXPECT_THAT(
      ErrorOf("duration = 100\nfault = valve 10 20 shape=square\n"),
      HasSubstr("toy.ini:2: fault = 'valve 10 20 shape=square': shape must be step or ramp"));
  EXPECT_THAT(ErrorOf("duration = 100\nfault = sensor 10 20 shape=ramp\n"),
              HasSubstr("fault sensor takes no key 'shape' (it takes sign=random)"));
  EXPECT_THAT(ErrorOf("duration = 100\nfault = valve 10 20 size=1\n"),
              HasSubstr("(it takes shape=step|ramp and sign=random)"));
  EXPECT_THAT(ErrorOf("duration = 100\nfault = pump 10 20\n"),
              HasSubstr("unknown fault 'pump'; the faults are: valve sensor"));
  EXPECT_THAT(ErrorOf("duration = 100\ndrift = speed 0 10 0.1\n"),
              HasSubstr("unknown parameter 'speed'; a drift changes one of: gain"));
  EXPECT_THAT(ErrorOf("sample_period = 1\n"), HasSubstr("toy.ini: the scenario needs 'duration"));
  const Reader r("duration = 100\nmode = quick\nlevel = 50:9\n", "toy.ini", Toy());
  EXPECT_THAT(ConfigErrorOf([&] {
                r.Choice("mode", {"fast", "slow", "off"}, "off");
              }),
              HasSubstr("toy.ini:2: scenario key 'mode' = 'quick' is not fast, slow or off."));
  EXPECT_THAT(ConfigErrorOf([&] { r.Staircase("level", "level_levels", "dwell", 0, 5); }),
              HasSubstr("toy.ini:3: scenario key 'level': value 9 is outside [0, 5]."));
  EXPECT_THAT(ConfigErrorOf([&] { r.Required("initial_level", 0, 1, "it needs initial_level."); }),
              HasSubstr("toy.ini: it needs initial_level."));
  EXPECT_THAT(ConfigErrorOf([&] { r.Refuse({"level"}, "is for mode = slow."); }),
              HasSubstr("toy.ini:3: scenario key 'level' is for mode = slow."));
}

TEST(ScenarioReader, APlantWithoutDriftParametersTakesNoDriftLines) {
  Syntax none = Toy();
  none.drift_parameters.clear();
  EXPECT_THAT(
      ConfigErrorOf([&] { Reader("duration = 10\ndrift = gain 0 1 0.1\n", "t.ini", none); }),
      HasSubstr("t.ini:2: unknown scenario key 'drift'"));
}

// The values of each signal at time t read from its own step list, the last step at or before t.
std::vector<double> BruteForce(const std::vector<double>& initial,
                               const std::vector<std::vector<Profile::Step>>& steps, double t) {
  std::vector<double> values = initial;
  for (std::size_t i = 0; i < steps.size(); ++i) {
    for (const Profile::Step& s : steps[i]) {
      if (s.t <= t + 1e-9) values[i] = s.value;
    }
  }
  return values;
}

TEST(Schedule, ReadsEverySignalAsItsOwnStepListSays) {
  // Random staircases of three signals with their own dwells, some change times shared.
  std::mt19937_64 rng(5);
  Profile a, b;
  a.random = b.random = true;
  a.level_lo = 0.0, a.level_hi = 1.0, a.dwell_min = 3.0, a.dwell_max = 30.0;
  b.level_lo = 5.0, b.level_hi = 6.0, b.dwell_min = 1.0, b.dwell_max = 7.0;
  const auto sa = a.Draw(rng, 1000.0);
  const auto sb = b.Draw(rng, 1000.0);
  const std::vector<std::vector<Profile::Step>> steps = {sa, sb, {{0.0, -1.0}, {sa[3].t, -2.0}}};
  const std::vector<double> initial = {0.5, 5.5, 0.0};
  Schedule schedule(initial, steps);
  for (double t = 0.0; t < 1000.0; t += 0.25) {
    const auto got = schedule.At(t);
    const std::vector<double> want = BruteForce(initial, steps, t);
    ASSERT_EQ(std::vector<double>(got.begin(), got.end()), want) << "t = " << t;
  }
}

TEST(RunStreams, APurposeOfItsOwnMovesNoOtherPurposesNumbers) {
  const std::uint64_t run = RunSeed(3, 11);
  std::mt19937_64 a = StreamOf(run, 1), b = StreamOf(run, 2), a_again = StreamOf(run, 1);
  for (int i = 0; i < 100; ++i) b();  // drawing more for one purpose ...
  for (int i = 0; i < 100; ++i) {
    const auto x = a();
    EXPECT_EQ(x, a_again());  // ... leaves the other's numbers as they were
  }
  EXPECT_NE(StreamOf(run, 1)(), StreamOf(run, 2)());
  EXPECT_NE(RunSeed(3, 11), RunSeed(3, 12));
  EXPECT_NE(RunSeed(3, 11), RunSeed(4, 11));
}

}  // namespace
}  // namespace fdi::scenario
