// Tests of the scenario files of docs/ship-benchmark.md (scenario.hpp): what a file sets, the
// errors a user can make in one (each naming file:line), [scenario] sections, the seeded random
// staircases, and the faults a run draws (ranges, signs, faults_per_run).

#include "scenario.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <map>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "fdi/error.hpp"
#include "fdi_test_support.hpp"

namespace fdi::ship {
namespace {

using ::fdi::test::ConfigErrorOf;
using ::testing::HasSubstr;
using ::testing::Not;
using namespace std::string_literals;

std::string ErrorOfScenario(const std::string& text) {
  return ConfigErrorOf([&] { ParseScenario(text, "s.ini"); });
}

// The example of docs/ship-benchmark.md, "Scenario files", with its comments.
const char* const kPaperExample =
    "duration = 6900          # seconds\n"
    "sample_period = 1.0      # seconds between logged samples\n"
    "seed = 1\n"
    "mode = combinator\n"
    "initial_lever = 0.7      # start in the steady state of this lever\n"
    "lever = 600:0.9, 1500:0.6, 2300:0.8, 3800:0.95, 4600:0.7, 5300:0.85\n"
    "fault = shaft_speed_high 2800 500 0.25\n"
    "fault = engine_gain 6000 500 -0.20\n";

TEST(Scenario, ReadsTheExampleOfTheBenchmark) {
  const Scenario s = ParseScenario(kPaperExample, "paper.ini");
  EXPECT_EQ(s.name, "paper.ini");
  EXPECT_EQ(s.duration, 6900.0);
  EXPECT_EQ(s.sample_period, 1.0);
  EXPECT_EQ(s.seed, 1u);
  EXPECT_FALSE(s.separate);
  ASSERT_TRUE(s.initial_lever.has_value());
  EXPECT_EQ(*s.initial_lever, 0.7);
  EXPECT_TRUE(s.lever.given);
  EXPECT_FALSE(s.lever.random);
  const std::vector<std::pair<double, double>> steps = {{600, 0.9},   {1500, 0.6}, {2300, 0.8},
                                                        {3800, 0.95}, {4600, 0.7}, {5300, 0.85}};
  ASSERT_EQ(s.lever.steps.size(), steps.size());
  for (std::size_t i = 0; i < steps.size(); ++i) {
    EXPECT_EQ(s.lever.steps[i].t, steps[i].first);
    EXPECT_EQ(s.lever.steps[i].value, steps[i].second);
  }
  ASSERT_EQ(s.faults.size(), 2u);
  EXPECT_EQ(s.faults[0].name, "shaft_speed_high");
  EXPECT_EQ(s.faults[0].start, 2800.0);
  EXPECT_EQ(s.faults[0].duration, 500.0);
  EXPECT_EQ(s.faults[0].size, 0.25);
  EXPECT_EQ(s.faults[0].origin, "paper.ini:7");
  EXPECT_EQ(s.faults[1].name, "engine_gain");
  EXPECT_EQ(s.faults[1].start, 6000.0);
  EXPECT_EQ(s.faults[1].duration, 500.0);
  EXPECT_EQ(s.faults[1].size, -0.20);
  EXPECT_EQ(s.faults[1].origin, "paper.ini:8");
}

TEST(Scenario, ReadsTheExampleFilesShippedWithTheProject) {
  // The three example scenarios parse (they live in examples/ship, two folders up from here).
  const std::filesystem::path here = std::filesystem::path(__FILE__).parent_path();
  for (const char* file :
       {"paper_test.ini", "paper_train_combinator.ini", "paper_train_separate.ini"}) {
    const auto path = here / ".." / ".." / "examples" / "ship" / file;
    SCOPED_TRACE(path.string());
    ASSERT_TRUE(std::filesystem::exists(path));
    const Scenario s = ParseScenario(::fdi::test::ReadText(path), path.string());
    EXPECT_GT(s.duration, 0.0);
  }
}

TEST(Scenario, DefaultsSamplePeriodSeedAndMode) {
  const Scenario s = ParseScenario("duration = 100\ninitial_lever = 0.5\n", "s.ini");
  EXPECT_EQ(s.sample_period, 1.0);
  EXPECT_EQ(s.seed, 1u);
  EXPECT_FALSE(s.separate);
  EXPECT_FALSE(s.lever.given);
  EXPECT_TRUE(s.faults.empty());
}

TEST(Scenario, ReadsSeparateModeSetPoints) {
  const Scenario s = ParseScenario(
      "duration = 100\nmode = separate\ninitial_pitch = 0.8\ninitial_shaft_speed = 2.1\n"
      "pitch = 10:0.6\nshaft_speed = 20:1.9, 30:2.0\n",
      "s.ini");
  EXPECT_TRUE(s.separate);
  EXPECT_EQ(*s.initial_pitch, 0.8);
  EXPECT_EQ(*s.initial_shaft_speed, 2.1);
  ASSERT_EQ(s.pitch.steps.size(), 1u);
  EXPECT_EQ(s.pitch.steps[0].t, 10.0);
  EXPECT_EQ(s.pitch.steps[0].value, 0.6);
  ASSERT_EQ(s.shaft_speed.steps.size(), 2u);
  EXPECT_EQ(s.shaft_speed.steps[1].t, 30.0);
  EXPECT_EQ(s.shaft_speed.steps[1].value, 2.0);
  EXPECT_FALSE(s.initial_lever.has_value());
}

TEST(Scenario, FaultsTakeTheirDefaultSizeWhenItIsLeftOut) {
  // docs/ship-benchmark.md, "Faults": the default sizes.
  const Scenario s = ParseScenario(
      "duration = 100\ninitial_lever = 0.5\n"
      "fault = shaft_speed_high 1 2\nfault = shaft_speed_low 1 2\nfault = engine_gain 1 2\n"
      "fault = pitch_sensor 1 2\nfault = pitch_leak 1 2\n",
      "s.ini");
  ASSERT_EQ(s.faults.size(), 5u);
  EXPECT_EQ(s.faults[0].size, 0.25);
  EXPECT_EQ(s.faults[1].size, -0.25);
  EXPECT_EQ(s.faults[2].size, -0.20);
  EXPECT_EQ(s.faults[3].size, 0.1);
  EXPECT_EQ(s.faults[4].size, 0.01);
  EXPECT_EQ(s.faults[1].Option("kind"), "offset");
  EXPECT_EQ(s.faults[4].Option("rise"), "100");
}

TEST(Scenario, FaultsReadKindAndRise) {
  const Scenario s = ParseScenario(
      "duration = 100\ninitial_lever = 0.5\n"
      "fault = shaft_speed_low 10 20 kind=loss\nfault = pitch_leak 30 40 0.02 rise=50\n",
      "s.ini");
  ASSERT_EQ(s.faults.size(), 2u);
  EXPECT_EQ(s.faults[0].Option("kind"), "loss");
  EXPECT_EQ(s.faults[0].size, -0.25);
  EXPECT_EQ(s.faults[1].size, 0.02);
  EXPECT_EQ(s.faults[1].Option("rise"), "50");
  EXPECT_EQ(s.faults[1].start, 30.0);
  EXPECT_EQ(s.faults[1].duration, 40.0);
}

TEST(Scenario, ReadsTheScenarioSectionAndSkipsOthers) {
  const Scenario s = ParseScenario(
      "[plant]\nplugin = ship_propulsion\nduration = 1\n"
      "[scenario]\nduration = 250\ninitial_lever = 0.6\n"
      "[model.speed]\nplugin = linear\nfault = nonsense\n",
      "chain.ini");
  EXPECT_EQ(s.duration, 250.0);
  EXPECT_EQ(*s.initial_lever, 0.6);
  EXPECT_TRUE(s.faults.empty());
}

TEST(Scenario, UnknownKeyNamesFileLineAndSuggestsTheNearest) {
  const std::string error = ErrorOfScenario("duration = 100\ninitial_levr = 0.5\n");
  EXPECT_THAT(error, HasSubstr("s.ini:2"));
  EXPECT_THAT(error, HasSubstr("unknown scenario key 'initial_levr'"));
  EXPECT_THAT(error, HasSubstr("did you mean 'initial_lever'?"));
}

TEST(Scenario, UnknownKeyFarFromEveryKeyHasNoSuggestion) {
  const std::string error = ErrorOfScenario("duration = 100\nxyzzyplugh = 1\n");
  EXPECT_THAT(error, HasSubstr("s.ini:2"));
  EXPECT_THAT(error, HasSubstr("unknown scenario key 'xyzzyplugh'"));
  EXPECT_THAT(error, Not(HasSubstr("did you mean")));
}

TEST(Scenario, DuplicateKeyNamesBothLines) {
  const std::string error =
      ErrorOfScenario("duration = 100\ninitial_lever = 0.5\n\nduration = 200\n");
  EXPECT_THAT(error, HasSubstr("s.ini:4"));
  EXPECT_THAT(error, HasSubstr("'duration' is set twice (first at s.ini:1)"));
}

TEST(Scenario, BadNumberNamesKeyAndValue) {
  const std::string error = ErrorOfScenario("initial_lever = 0.5\nduration = ten\n");
  EXPECT_THAT(error, HasSubstr("s.ini:2"));
  EXPECT_THAT(error, HasSubstr("'duration' = 'ten' is not a number"));
}

TEST(Scenario, LevelsAndDwellsWithoutARandomStaircaseAreRefused) {
  EXPECT_THAT(ErrorOfScenario("duration = 100\ninitial_lever = 0.5\nlever = 10:0.6\n"
                              "lever_levels = 0.3 0.9\n"),
              HasSubstr("s.ini:4: scenario key 'lever_levels' is read only with lever = random"));
  // The shared dwell is used when either set-point is random, refused when neither is.
  const std::string separate =
      "duration = 100\nmode = separate\ninitial_pitch = 0.8\ninitial_shaft_speed = 2\n";
  EXPECT_NO_THROW(ParseScenario(separate + "pitch = 10:0.9\nshaft_speed = random\n"
                                           "shaft_speed_levels = 1.8 2.2\ndwell = 10 20\n",
                                "s.ini"));
  EXPECT_THAT(ErrorOfScenario(separate + "pitch = 10:0.9\ndwell = 10 20\n"),
              HasSubstr("s.ini:6: scenario key 'dwell' is read only with pitch or shaft_speed = "
                        "random"));
}

TEST(Scenario, LeverOutsideItsRangeIsRefused) {
  const std::string error = ErrorOfScenario("duration = 100\ninitial_lever = 1.5\n");
  EXPECT_THAT(error, HasSubstr("s.ini:2"));
  EXPECT_THAT(error, HasSubstr("'initial_lever' = '1.5' is not a number in [0, 1]"));
}

TEST(Scenario, BadSeedIsRefused) {
  const std::string error = ErrorOfScenario("duration = 100\ninitial_lever = 0.5\nseed = -3\n");
  EXPECT_THAT(error, HasSubstr("s.ini:3"));
  EXPECT_THAT(error, HasSubstr("'seed' = '-3' is not an integer >= 0"));
}

TEST(Scenario, BadModeIsRefused) {
  const std::string error = ErrorOfScenario("duration = 100\nmode = manual\n");
  EXPECT_THAT(error, HasSubstr("s.ini:2"));
  EXPECT_THAT(error, HasSubstr("'mode' = 'manual' is not combinator or separate"));
}

TEST(Scenario, StepTimesThatDoNotIncreaseAreRefused) {
  const std::string error =
      ErrorOfScenario("duration = 100\ninitial_lever = 0.5\nlever = 50:0.6, 50:0.7\n");
  EXPECT_THAT(error, HasSubstr("s.ini:3"));
  EXPECT_THAT(error, HasSubstr("step times must increase"));
  EXPECT_THAT(error, HasSubstr("'50:0.7'"));
}

TEST(Scenario, StepTimesThatGoBackAreRefused) {
  const std::string error =
      ErrorOfScenario("duration = 100\ninitial_lever = 0.5\nlever = 60:0.6, 20:0.7\n");
  EXPECT_THAT(error, HasSubstr("s.ini:3"));
  EXPECT_THAT(error, HasSubstr("step times must increase from 0 on; '20:0.7' does not"));
}

TEST(Scenario, StepWithoutColonIsRefused) {
  const std::string error =
      ErrorOfScenario("duration = 100\ninitial_lever = 0.5\nlever = 60 0.6\n");
  EXPECT_THAT(error, HasSubstr("s.ini:3"));
  EXPECT_THAT(error, HasSubstr("'60 0.6' is not a step 'time:value'"));
}

TEST(Scenario, RandomLeverWithoutLevelsIsRefused) {
  const std::string error =
      ErrorOfScenario("duration = 100\ninitial_lever = 0.5\nlever = random\nlever_dwell = 10 20\n");
  EXPECT_THAT(error, HasSubstr("s.ini:3"));
  EXPECT_THAT(error,
              HasSubstr("lever = random needs 'lever_levels = lo hi' and 'lever_dwell = min max'"));
}

TEST(Scenario, RandomLeverWithoutDwellIsRefused) {
  const std::string error = ErrorOfScenario(
      "duration = 100\ninitial_lever = 0.5\nlever = random\nlever_levels = 0.3 0.9\n");
  EXPECT_THAT(error, HasSubstr("s.ini:3"));
  EXPECT_THAT(error, HasSubstr("lever = random needs"));
}

TEST(Scenario, RandomPitchWithoutSharedDwellIsRefused) {
  const std::string error = ErrorOfScenario(
      "duration = 100\nmode = separate\ninitial_pitch = 0.8\ninitial_shaft_speed = 2\n"
      "pitch = random\npitch_levels = 0.4 1.1\n");
  EXPECT_THAT(error, HasSubstr("s.ini:5"));
  EXPECT_THAT(error,
              HasSubstr("pitch = random needs 'pitch_levels = lo hi' and 'dwell = min max'"));
}

TEST(Scenario, LevelsInTheWrongOrderAreRefused) {
  const std::string error = ErrorOfScenario(
      "duration = 100\ninitial_lever = 0.5\nlever = random\nlever_levels = 0.9 0.3\n"
      "lever_dwell = 10 20\n");
  EXPECT_THAT(error, HasSubstr("s.ini:4"));
  EXPECT_THAT(error, HasSubstr("'lever_levels' = '0.9 0.3' is not two numbers 'lo hi'"));
}

TEST(Scenario, CombinatorKeyInSeparateModeIsRefused) {
  const std::string error = ErrorOfScenario(
      "duration = 100\nmode = separate\ninitial_pitch = 0.8\ninitial_shaft_speed = 2\n"
      "initial_lever = 0.5\n");
  EXPECT_THAT(error, HasSubstr("s.ini:5"));
  EXPECT_THAT(error, HasSubstr("'initial_lever' belongs to mode = combinator"));
  EXPECT_THAT(error, HasSubstr("this scenario is in mode = separate"));
}

TEST(Scenario, SeparateKeyInCombinatorModeIsRefused) {
  const std::string error =
      ErrorOfScenario("duration = 100\ninitial_lever = 0.5\npitch = 10:0.9\n");
  EXPECT_THAT(error, HasSubstr("s.ini:3"));
  EXPECT_THAT(error, HasSubstr("'pitch' belongs to mode = separate"));
  EXPECT_THAT(error, HasSubstr("this scenario is in mode = combinator"));
}

TEST(Scenario, MissingInitialLeverIsRefused) {
  const std::string error = ErrorOfScenario("duration = 100\nlever = 10:0.9\n");
  EXPECT_THAT(error, HasSubstr("s.ini"));
  EXPECT_THAT(error, HasSubstr("mode = combinator needs 'initial_lever'"));
}

TEST(Scenario, MissingInitialShaftSpeedIsRefused) {
  const std::string error =
      ErrorOfScenario("duration = 100\nmode = separate\ninitial_pitch = 0.8\n");
  EXPECT_THAT(error, HasSubstr("s.ini"));
  EXPECT_THAT(error, HasSubstr("needs 'initial_pitch' and 'initial_shaft_speed'"));
}

TEST(Scenario, MissingDurationIsRefused) {
  const std::string error = ErrorOfScenario("initial_lever = 0.5\n");
  EXPECT_THAT(error, HasSubstr("s.ini"));
  EXPECT_THAT(error, HasSubstr("needs 'duration = SECONDS'"));
}

TEST(Scenario, UnknownFaultListsTheFaults) {
  const std::string error =
      ErrorOfScenario("duration = 100\ninitial_lever = 0.5\nfault = rudder_jam 10 20\n");
  EXPECT_THAT(error, HasSubstr("s.ini:3"));
  EXPECT_THAT(error, HasSubstr("unknown fault 'rudder_jam'"));
  EXPECT_THAT(error, HasSubstr("the faults are: shaft_speed_high shaft_speed_low engine_gain "
                               "pitch_sensor pitch_leak"));
}

TEST(Scenario, FaultWithTooFewFieldsIsRefused) {
  const std::string error =
      ErrorOfScenario("duration = 100\ninitial_lever = 0.5\nfault = engine_gain 10\n");
  EXPECT_THAT(error, HasSubstr("s.ini:3"));
  EXPECT_THAT(error, HasSubstr("fault = 'engine_gain 10': too few fields"));
  EXPECT_THAT(error, HasSubstr("write fault = NAME START DURATION [SIZE]"));
}

TEST(Scenario, FaultWithABadKindIsRefused) {
  const std::string error = ErrorOfScenario(
      "duration = 100\ninitial_lever = 0.5\nfault = shaft_speed_low 10 20 kind=lost\n");
  EXPECT_THAT(error, HasSubstr("s.ini:3"));
  EXPECT_THAT(error, HasSubstr("kind must be offset or loss"));
}

TEST(Scenario, KindOnAFaultWithoutKindsIsRefused) {
  const std::string error =
      ErrorOfScenario("duration = 100\ninitial_lever = 0.5\nfault = engine_gain 10 20 kind=loss\n");
  EXPECT_THAT(error, HasSubstr("s.ini:3"));
  EXPECT_THAT(error, HasSubstr("fault engine_gain takes no key 'kind'"));
}

TEST(Scenario, FaultWithABadDurationIsRefused) {
  const std::string error =
      ErrorOfScenario("duration = 100\ninitial_lever = 0.5\nfault = engine_gain 10 0\n");
  EXPECT_THAT(error, HasSubstr("s.ini:3"));
  EXPECT_THAT(error, HasSubstr("DURATION '0' is not a time > 0"));
}

TEST(Scenario, FaultWithABadSizeIsRefused) {
  const std::string error =
      ErrorOfScenario("duration = 100\ninitial_lever = 0.5\nfault = engine_gain 10 20 big\n");
  EXPECT_THAT(error, HasSubstr("s.ini:3"));
  EXPECT_THAT(error, HasSubstr("SIZE 'big' is not a number"));
}

TEST(Scenario, LineWithoutEqualsIsRefused) {
  const std::string error = ErrorOfScenario("duration = 100\ninitial_lever 0.5\n");
  EXPECT_THAT(error, HasSubstr("s.ini:2"));
  EXPECT_THAT(error, HasSubstr("'initial_lever 0.5' is not a 'key = value' line"));
}

TEST(Scenario, KnownFaultsAreTheFiveOfTheBenchmark) {
  const std::vector<std::pair<std::string, double>> expected = {{"shaft_speed_high", 0.25},
                                                                {"shaft_speed_low", -0.25},
                                                                {"engine_gain", -0.20},
                                                                {"pitch_sensor", 0.1},
                                                                {"pitch_leak", 0.01}};
  EXPECT_EQ(KnownFaults(), expected);
}

// A random lever staircase over a long run, so that many levels are drawn.
Scenario RandomLever() {
  return ParseScenario(
      "duration = 200000\ninitial_lever = 0.7\nlever = random\nlever_levels = 0.35 1.0\n"
      "lever_dwell = 300 900\n",
      "s.ini");
}

TEST(Scenario, RandomStaircaseDrawsLevelsWithinTheirRange) {
  const Scenario s = RandomLever();
  EXPECT_TRUE(s.lever.random);
  std::mt19937_64 rng(5);
  const std::vector<Profile::Step> steps = s.lever.Draw(rng, s.duration);
  ASSERT_GT(steps.size(), 200u);
  double lo = 1.0, hi = 0.0;
  for (const Profile::Step& step : steps) {
    EXPECT_GE(step.value, 0.35);
    EXPECT_LE(step.value, 1.0);
    lo = std::min(lo, step.value);
    hi = std::max(hi, step.value);
  }
  // Uniform over the range: over hundreds of draws the extremes come near both ends.
  EXPECT_LT(lo, 0.40);
  EXPECT_GT(hi, 0.95);
}

TEST(Scenario, RandomStaircaseDwellsWithinTheirRangeAndCoversTheRun) {
  const Scenario s = RandomLever();
  std::mt19937_64 rng(5);
  const std::vector<Profile::Step> steps = s.lever.Draw(rng, s.duration);
  ASSERT_GT(steps.size(), 200u);
  // The initial setting is held for a first dwell, then each level for its own.
  EXPECT_GE(steps.front().t, 300.0 - 1e-9);
  EXPECT_LE(steps.front().t, 900.0 + 1e-9);
  for (std::size_t i = 1; i < steps.size(); ++i) {
    const double dwell = steps[i].t - steps[i - 1].t;
    EXPECT_GE(dwell, 300.0 - 1e-9) << "step " << i;
    EXPECT_LE(dwell, 900.0 + 1e-9) << "step " << i;
  }
  EXPECT_LT(steps.back().t, s.duration);
  EXPECT_GT(steps.back().t, s.duration - 900.0 - 1e-9);
}

TEST(Scenario, RandomStaircaseIsTheSameForTheSameSeed) {
  const Scenario s = RandomLever();
  std::mt19937_64 a(42), b(42), c(43);
  const auto first = s.lever.Draw(a, s.duration);
  const auto second = s.lever.Draw(b, s.duration);
  const auto other = s.lever.Draw(c, s.duration);
  ASSERT_EQ(first.size(), second.size());
  for (std::size_t i = 0; i < first.size(); ++i) {
    EXPECT_EQ(first[i].t, second[i].t);
    EXPECT_EQ(first[i].value, second[i].value);
  }
  ASSERT_FALSE(other.empty());
  EXPECT_NE(first[0].value, other[0].value);
}

TEST(Scenario, GivenStepsAreDrawnAsWritten) {
  const Scenario s =
      ParseScenario("duration = 100\ninitial_lever = 0.5\nlever = 10:0.9, 20:0.4\n", "s.ini");
  std::mt19937_64 rng(1);
  const auto steps = s.lever.Draw(rng, s.duration);
  ASSERT_EQ(steps.size(), 2u);
  EXPECT_EQ(steps[0].t, 10.0);
  EXPECT_EQ(steps[1].value, 0.4);
}

// ---- Faults drawn per run: ranges, signs and faults_per_run. ----

constexpr int kRuns = 2000;  // run seeds 1 .. kRuns

// Four fault lines with ranges, one drawn per run (the lines of examples/bench/ship_random.ini).
const char* const kMonteCarlo =
    "duration = 3600\ninitial_lever = 0.7\nlever = random\nlever_levels = 0.4 0.95\n"
    "lever_dwell = 200 600\nfaults_per_run = 1\n"
    "fault = engine_gain 800..2800 300..600 -0.30..-0.10\n"
    "fault = shaft_speed_high 800..2800 300..600 0.1..0.3\n"
    "fault = shaft_speed_low 800..2800 300..600 -0.3..-0.1\n"
    "fault = pitch_sensor 800..2800 300..600 0.05..0.15 sign=random\n";

// Checks that `values` (kRuns draws) lie in [lo, hi] and look uniform there: extremes near both
// ends, the mean near the middle, each tenth of the range about a tenth of the draws.
void ExpectUniform(const std::vector<double>& values, double lo, double hi,
                   const std::string& what) {
  SCOPED_TRACE(what);
  ASSERT_EQ(values.size(), static_cast<std::size_t>(kRuns));
  const double n = static_cast<double>(values.size()), width = hi - lo;
  for (const double v : values) {
    ASSERT_GE(v, lo);
    ASSERT_LE(v, hi);
  }
  // P(min > lo + 0.005 w) = 0.995^2000 = 4.4e-5, and likewise for the max.
  EXPECT_LT(*std::min_element(values.begin(), values.end()), lo + 0.005 * width);
  EXPECT_GT(*std::max_element(values.begin(), values.end()), hi - 0.005 * width);
  // The mean of n uniform draws has the standard deviation w / sqrt(12 n): within 5 of them.
  double sum = 0.0;
  for (const double v : values) sum += v;
  EXPECT_NEAR(sum / n, 0.5 * (lo + hi), 5.0 * width / std::sqrt(12.0 * n));
  // Ten bins, each a binomial count with p = 0.1: within 5 standard deviations of n / 10.
  std::vector<int> bins(10, 0);
  for (const double v : values)
    ++bins[std::min<std::size_t>(9, static_cast<std::size_t>((v - lo) / width * 10.0))];
  for (std::size_t b = 0; b < bins.size(); ++b) {
    EXPECT_NEAR(bins[b], 0.1 * n, 5.0 * std::sqrt(n * 0.1 * 0.9)) << "bin " << b;
  }
}

TEST(Scenario, FaultFieldsReadRangesAndSign) {
  const Scenario s = ParseScenario(
      "duration = 5000\ninitial_lever = 0.5\n"
      "fault = engine_gain 1000..4000 300..600 -0.30..-0.10\n"
      "fault = pitch_sensor 100 50..60 0.1 sign=random\n"
      "fault = shaft_speed_low 10..20 30 kind=loss\n",
      "s.ini");
  ASSERT_EQ(s.faults.size(), 3u);
  const FaultSpec& gain = s.faults[0];
  ASSERT_TRUE(gain.start_range && gain.duration_range && gain.size_range);
  EXPECT_EQ(gain.start_range->lo, 1000.0);
  EXPECT_EQ(gain.start_range->hi, 4000.0);
  EXPECT_EQ(gain.duration_range->lo, 300.0);
  EXPECT_EQ(gain.duration_range->hi, 600.0);
  EXPECT_EQ(gain.size_range->lo, -0.30);
  EXPECT_EQ(gain.size_range->hi, -0.10);
  EXPECT_FALSE(gain.random_sign);
  // A range's field holds its lo until a run draws it.
  EXPECT_EQ(gain.start, 1000.0);
  EXPECT_EQ(gain.size, -0.30);
  const FaultSpec& pitch = s.faults[1];
  EXPECT_FALSE(pitch.start_range.has_value());
  EXPECT_EQ(pitch.start, 100.0);
  ASSERT_TRUE(pitch.duration_range.has_value());
  EXPECT_EQ(pitch.duration_range->hi, 60.0);
  EXPECT_FALSE(pitch.size_range.has_value());
  EXPECT_EQ(pitch.size, 0.1);
  EXPECT_TRUE(pitch.random_sign);
  const FaultSpec& loss = s.faults[2];
  ASSERT_TRUE(loss.start_range.has_value());
  EXPECT_EQ(loss.start_range->hi, 20.0);
  EXPECT_FALSE(loss.size_range.has_value());
  EXPECT_EQ(loss.size, -0.25);  // the default size, fixed
  EXPECT_EQ(loss.Option("kind"), "loss");
  EXPECT_FALSE(s.faults_per_run.has_value());
}

TEST(Scenario, FaultsWithoutRangesRunAsWrittenForEverySeed) {
  const Scenario s = ParseScenario(kPaperExample, "paper.ini");
  EXPECT_FALSE(s.faults[0].start_range || s.faults[0].duration_range || s.faults[0].size_range);
  for (const std::uint64_t seed : {1ull, 2ull, 12345ull}) {
    const std::vector<FaultSpec> run = s.FaultsOfRun(seed);
    ASSERT_EQ(run.size(), s.faults.size());
    for (std::size_t i = 0; i < run.size(); ++i) {
      EXPECT_EQ(run[i].name, s.faults[i].name);
      EXPECT_EQ(run[i].start, s.faults[i].start);
      EXPECT_EQ(run[i].duration, s.faults[i].duration);
      EXPECT_EQ(run[i].size, s.faults[i].size);
      EXPECT_EQ(run[i].origin, s.faults[i].origin);
    }
  }
}

TEST(Scenario, DrawnStartsDurationsAndSizesAreUniformInTheirRanges) {
  // Every line drawn in every run (no faults_per_run), so each field has kRuns draws.
  const Scenario s = ParseScenario(
      "duration = 3600\ninitial_lever = 0.7\n"
      "fault = engine_gain 800..2800 300..600 -0.30..-0.10\n"
      "fault = shaft_speed_high 1000..1001 5..500 0.1..0.3\n",
      "s.ini");
  std::vector<double> start, duration, size, start2, duration2, size2;
  for (int seed = 1; seed <= kRuns; ++seed) {
    const std::vector<FaultSpec> run = s.FaultsOfRun(static_cast<std::uint64_t>(seed));
    ASSERT_EQ(run.size(), 2u);
    EXPECT_FALSE(run[0].start_range || run[0].duration_range || run[0].size_range);
    start.push_back(run[0].start);
    duration.push_back(run[0].duration);
    size.push_back(run[0].size);
    start2.push_back(run[1].start);
    duration2.push_back(run[1].duration);
    size2.push_back(run[1].size);
  }
  ExpectUniform(start, 800.0, 2800.0, "engine_gain START");
  ExpectUniform(duration, 300.0, 600.0, "engine_gain DURATION");
  ExpectUniform(size, -0.30, -0.10, "engine_gain SIZE");
  ExpectUniform(start2, 1000.0, 1001.0, "shaft_speed_high START");
  ExpectUniform(duration2, 5.0, 500.0, "shaft_speed_high DURATION");
  ExpectUniform(size2, 0.1, 0.3, "shaft_speed_high SIZE");
}

TEST(Scenario, RandomSignDrawsEachSignAboutHalfTheTime) {
  const Scenario s = ParseScenario(
      "duration = 3600\ninitial_lever = 0.7\n"
      "fault = pitch_sensor 800..2800 300..600 0.05..0.15 sign=random\n"
      "fault = pitch_sensor 100 50 0.1 sign=random\n",
      "s.ini");
  std::vector<double> magnitude;
  int positive = 0, fixed_positive = 0;
  for (int seed = 1; seed <= kRuns; ++seed) {
    const std::vector<FaultSpec> run = s.FaultsOfRun(static_cast<std::uint64_t>(seed));
    ASSERT_EQ(run.size(), 2u);
    EXPECT_FALSE(run[0].random_sign);
    magnitude.push_back(std::abs(run[0].size));
    positive += run[0].size > 0.0 ? 1 : 0;
    // A fixed size with a random sign is that size, one way or the other.
    ASSERT_EQ(std::abs(run[1].size), 0.1);
    fixed_positive += run[1].size > 0.0 ? 1 : 0;
  }
  ExpectUniform(magnitude, 0.05, 0.15, "|SIZE|");
  // Binomial with p = 1/2: within 5 standard deviations, sqrt(n / 4).
  const double n = kRuns, bound = 5.0 * std::sqrt(n / 4.0);
  EXPECT_NEAR(positive, n / 2.0, bound);
  EXPECT_NEAR(fixed_positive, n / 2.0, bound);
}

TEST(Scenario, OneFaultPerRunDrawsEachLineAboutEquallyOften) {
  const Scenario s = ParseScenario(kMonteCarlo, "mc.ini");
  ASSERT_TRUE(s.faults_per_run.has_value());
  EXPECT_EQ(*s.faults_per_run, 1u);
  std::map<std::string, int> count;
  for (int seed = 1; seed <= kRuns; ++seed) {
    const std::vector<FaultSpec> run = s.FaultsOfRun(static_cast<std::uint64_t>(seed));
    ASSERT_EQ(run.size(), 1u) << "seed " << seed;
    ++count[run[0].origin];
  }
  // Each of the 4 lines with p = 1/4: a binomial count within 5 standard deviations.
  ASSERT_EQ(count.size(), 4u);
  const double n = kRuns, p = 0.25;
  for (const char* line : {"mc.ini:7", "mc.ini:8", "mc.ini:9", "mc.ini:10"}) {
    EXPECT_NEAR(count[line], n * p, 5.0 * std::sqrt(n * p * (1.0 - p))) << line;
  }
}

TEST(Scenario, SeveralFaultsPerRunAreDistinctLinesAndEveryPairAlike) {
  const Scenario s = ParseScenario(kMonteCarlo, "mc.ini");
  Scenario two = s;
  two.faults_per_run = 2;
  std::map<std::pair<std::string, std::string>, int> pairs;
  for (int seed = 1; seed <= kRuns; ++seed) {
    const std::vector<FaultSpec> run = two.FaultsOfRun(static_cast<std::uint64_t>(seed));
    ASSERT_EQ(run.size(), 2u);
    // Distinct lines, in the order of the file.
    const auto line = [](const FaultSpec& f) { return std::stoi(f.origin.substr(7)); };
    ASSERT_LT(line(run[0]), line(run[1])) << run[0].origin << " " << run[1].origin;
    ++pairs[{run[0].origin, run[1].origin}];
  }
  // 6 pairs of 4 lines, each with p = 1/6.
  ASSERT_EQ(pairs.size(), 6u);
  const double n = kRuns, p = 1.0 / 6.0;
  for (const auto& [pair, count] : pairs) {
    EXPECT_NEAR(count, n * p, 5.0 * std::sqrt(n * p * (1.0 - p)))
        << pair.first << " + " << pair.second;
  }
  // faults_per_run equal to the number of lines keeps all of them, each drawn.
  Scenario all = s;
  all.faults_per_run = 4;
  const std::vector<FaultSpec> run = all.FaultsOfRun(3);
  ASSERT_EQ(run.size(), 4u);
  for (std::size_t i = 0; i < run.size(); ++i) {
    EXPECT_EQ(run[i].origin, s.faults[i].origin);
    EXPECT_GE(run[i].start, 800.0);
    EXPECT_LE(run[i].start, 2800.0);
  }
}

TEST(Scenario, SameSeedsDrawTheSameFaults) {
  // Two scenarios parsed apart, and one asked twice: the draws depend on the seeds alone.
  const Scenario a = ParseScenario(kMonteCarlo, "mc.ini");
  const Scenario b = ParseScenario(kMonteCarlo, "mc.ini");
  for (int seed = 1; seed <= 200; ++seed) {
    const auto u = static_cast<std::uint64_t>(seed);
    const std::vector<FaultSpec> first = a.FaultsOfRun(u), again = a.FaultsOfRun(u),
                                 other = b.FaultsOfRun(u);
    ASSERT_EQ(first.size(), 1u);
    for (const auto* run : {&again, &other}) {
      ASSERT_EQ(run->size(), 1u);
      EXPECT_EQ((*run)[0].origin, first[0].origin);
      EXPECT_EQ((*run)[0].start, first[0].start);
      EXPECT_EQ((*run)[0].duration, first[0].duration);
      EXPECT_EQ((*run)[0].size, first[0].size);
    }
  }
}

TEST(Scenario, DifferentSeedsDrawDifferentFaults) {
  const Scenario s = ParseScenario(kMonteCarlo, "mc.ini");
  // Every run seed a different start (53-bit draws: a repeat among 2000 would be a bug).
  std::set<double> starts;
  for (int seed = 1; seed <= kRuns; ++seed) {
    starts.insert(s.FaultsOfRun(static_cast<std::uint64_t>(seed))[0].start);
  }
  EXPECT_EQ(starts.size(), static_cast<std::size_t>(kRuns));
  // The scenario's seed counts too.
  const Scenario other = ParseScenario("seed = 2\n" + std::string(kMonteCarlo), "mc.ini");
  int same = 0;
  for (int seed = 1; seed <= 100; ++seed) {
    const auto u = static_cast<std::uint64_t>(seed);
    same += s.FaultsOfRun(u)[0].start == other.FaultsOfRun(u)[0].start ? 1 : 0;
  }
  EXPECT_EQ(same, 0);
}

TEST(Scenario, ReadsTheMonteCarloExampleOfTheBench) {
  // examples/bench/ship_random.ini, as plants/ship_propulsion/README.md describes it.
  const auto path = std::filesystem::path(__FILE__).parent_path() / ".." / ".." / "examples" /
                    "bench" / "ship_random.ini";
  ASSERT_TRUE(std::filesystem::exists(path)) << path;
  const Scenario s = ParseScenario(::fdi::test::ReadText(path), path.string());
  EXPECT_EQ(s.duration, 3600.0);
  EXPECT_FALSE(s.separate);
  EXPECT_TRUE(s.lever.random);
  EXPECT_EQ(s.lever.level_lo, 0.4);
  EXPECT_EQ(s.lever.level_hi, 0.95);
  EXPECT_EQ(s.lever.dwell_min, 200.0);
  EXPECT_EQ(s.lever.dwell_max, 600.0);
  ASSERT_TRUE(s.faults_per_run.has_value());
  EXPECT_EQ(*s.faults_per_run, 1u);
  struct Want {
    const char* name;
    double size_lo, size_hi;
    bool random_sign;
  };
  const Want want[] = {{"engine_gain", -0.30, -0.10, false},
                       {"shaft_speed_high", 0.1, 0.3, false},
                       {"shaft_speed_low", -0.3, -0.1, false},
                       {"pitch_sensor", 0.05, 0.15, true}};
  ASSERT_EQ(s.faults.size(), std::size(want));
  for (std::size_t i = 0; i < s.faults.size(); ++i) {
    const FaultSpec& f = s.faults[i];
    SCOPED_TRACE(f.name);
    EXPECT_EQ(f.name, want[i].name);
    ASSERT_TRUE(f.start_range && f.duration_range && f.size_range);
    EXPECT_EQ(f.start_range->lo, 800.0);
    EXPECT_EQ(f.start_range->hi, 2800.0);
    EXPECT_EQ(f.duration_range->lo, 300.0);
    EXPECT_EQ(f.duration_range->hi, 600.0);
    EXPECT_EQ(f.size_range->lo, want[i].size_lo);
    EXPECT_EQ(f.size_range->hi, want[i].size_hi);
    EXPECT_EQ(f.random_sign, want[i].random_sign);
  }
}

// ---- Errors in ranges and faults_per_run, each naming file:line and the value. ----

std::string ErrorOfFault(const std::string& fault) {
  return ErrorOfScenario("duration = 3600\ninitial_lever = 0.5\nfault = " + fault + "\n");
}

TEST(Scenario, RangeWithLoAboveHiIsRefused) {
  std::string error = ErrorOfFault("engine_gain 2800..800 300 -0.2");
  EXPECT_THAT(error, HasSubstr("s.ini:3: fault = 'engine_gain 2800..800 300 -0.2'"));
  EXPECT_THAT(error, HasSubstr("START '2800..800' is a range with lo > hi"));
  error = ErrorOfFault("engine_gain 800 600..300");
  EXPECT_THAT(error, HasSubstr("s.ini:3"));
  EXPECT_THAT(error, HasSubstr("DURATION '600..300' is a range with lo > hi"));
  error = ErrorOfFault("engine_gain 800 300 -0.10..-0.30");
  EXPECT_THAT(error, HasSubstr("s.ini:3"));
  EXPECT_THAT(error, HasSubstr("SIZE '-0.10..-0.30' is a range with lo > hi"));
}

TEST(Scenario, MalformedRangesAreRefused) {
  for (const char* start :
       {"800..", "..2800", "800..1000..2000", "800...2800", "a..b", "800-2800", "800 ..2800"}) {
    SCOPED_TRACE(start);
    const std::string error = ErrorOfFault(std::string("engine_gain ") + start + " 300 -0.2");
    EXPECT_THAT(error, HasSubstr("s.ini:3: fault = 'engine_gain " + std::string(start)));
    if (std::string(start) == "800 ..2800") {
      // Spaces split the fields: "..2800" is then the DURATION.
      EXPECT_THAT(error, HasSubstr("DURATION '..2800' is not a time > 0"));
    } else {
      EXPECT_THAT(error, HasSubstr("START '" + std::string(start) +
                                   "' is not a time >= 0 or a range 'lo..hi' of them"));
    }
  }
  const std::string size = ErrorOfFault("pitch_sensor 800 300 0.1..big");
  EXPECT_THAT(size, HasSubstr("s.ini:3"));
  EXPECT_THAT(size, HasSubstr("SIZE '0.1..big' is not a number or a range 'lo..hi' of them"));
}

TEST(Scenario, RangeWiderThanTheLargestNumberIsRefused) {
  // hi - lo overflows: a run would draw an infinite or NaN size.
  const std::string error = ErrorOfFault("engine_gain 800 300 -1e308..1e308");
  EXPECT_THAT(error, HasSubstr("s.ini:3: fault = 'engine_gain 800 300 -1e308..1e308'"));
  EXPECT_THAT(error, HasSubstr("SIZE '-1e308..1e308' is a range wider than the largest number"));
  const Scenario s = ParseScenario(
      "duration = 3600\ninitial_lever = 0.5\nfault = engine_gain 800 300 -1e308..7e307\n", "s.ini");
  for (std::uint64_t seed = 0; seed < 20; ++seed) {
    EXPECT_TRUE(std::isfinite(s.FaultsOfRun(seed).front().size)) << seed;
  }
}

TEST(Scenario, RangesOutsideWhatAFaultTakesAreRefused) {
  EXPECT_THAT(ErrorOfFault("engine_gain -10..100 300"),
              HasSubstr("s.ini:3: fault = 'engine_gain -10..100 300': START '-10..100' is not a "
                        "time >= 0"));
  EXPECT_THAT(ErrorOfFault("engine_gain 100 0..300"),
              HasSubstr("s.ini:3: fault = 'engine_gain 100 0..300': DURATION '0..300' is not a "
                        "time > 0"));
}

TEST(Scenario, StartRangeReachingTheEndOfTheScenarioIsRefused) {
  // A 3600 s scenario: a start drawn from 3600 s on would leave the run without its fault.
  for (const char* start : {"1000..4000", "1000..3600"}) {
    SCOPED_TRACE(start);
    const std::string error = ErrorOfFault(std::string("engine_gain ") + start + " 300..600");
    EXPECT_THAT(error, HasSubstr("s.ini:3: fault = 'engine_gain " + std::string(start)));
    EXPECT_THAT(error, HasSubstr("START '" + std::string(start) +
                                 "' reaches the end of the scenario (duration 3600 s)"));
  }
  EXPECT_NO_THROW(ParseScenario(
      "duration = 3600\ninitial_lever = 0.5\nfault = engine_gain 1000..3599 300\n", "s.ini"));
}

TEST(Scenario, BadSignIsRefused) {
  const std::string error = ErrorOfFault("pitch_sensor 800 300 0.1 sign=plus");
  EXPECT_THAT(error, HasSubstr("s.ini:3: fault = 'pitch_sensor 800 300 0.1 sign=plus'"));
  EXPECT_THAT(error, HasSubstr("sign must be random"));
  // The other keys name sign=random among the keys a fault takes.
  EXPECT_THAT(ErrorOfFault("engine_gain 800 300 rise=5"),
              HasSubstr("fault engine_gain takes no key 'rise' (it takes sign=random)"));
  EXPECT_THAT(ErrorOfFault("pitch_leak 800 300 kind=loss"),
              HasSubstr("fault pitch_leak takes no key 'kind' (it takes rise=SECONDS and "
                        "sign=random)"));
}

TEST(Scenario, FaultsPerRunOutsideTheFaultLinesIsRefused) {
  const std::string two =
      "duration = 3600\ninitial_lever = 0.5\nfault = engine_gain 800 300\n"
      "fault = pitch_sensor 900 300\n";
  for (const char* n : {"0", "3", "-1", "one", "1.5"}) {
    SCOPED_TRACE(n);
    const std::string error = ErrorOfScenario(two + "faults_per_run = " + n + "\n");
    EXPECT_THAT(error, HasSubstr("s.ini:5: scenario key 'faults_per_run' = '" + std::string(n) +
                                 "' is not an integer in [1, 2] (the scenario has 2 fault = "
                                 "lines)"));
  }
  const std::string none =
      ErrorOfScenario("duration = 3600\nfaults_per_run = 1\ninitial_lever = 0.5\n");
  EXPECT_THAT(none, HasSubstr("s.ini:2: scenario key 'faults_per_run' = '1' draws from the "
                              "scenario's fault = lines, and it has none"));
  EXPECT_EQ(*ParseScenario(two + "faults_per_run = 2\n", "s.ini").faults_per_run, 2u);
}

// ---- The rules of the text, the limits, and what would otherwise be dropped silently. ----

TEST(Scenario, EachRuleOfAScenarioIsAnErrorNamingFileLineAndValue) {
  struct Case {
    std::string text;  // after "duration = 3600\ninitial_lever = 0.5\n"
    std::string message;
  };
  const Case cases[] = {
      {"fault = engine_gain 3600 300\n",
       "s.ini:3: fault = 'engine_gain 3600 300': START '3600' is at or after the end of the "
       "scenario (duration 3600 s), so the fault would never start; keep START below the "
       "duration (write fault = NAME START DURATION [SIZE] [key=value ...]; START, DURATION and "
       "SIZE may be ranges lo..hi, drawn per run)."},
      {"fault = engine_gain 1e4 300 -0.2\n",
       "s.ini:3: fault = 'engine_gain 1e4 300 -0.2': START '1e4' is at or after the end of the "
       "scenario (duration 3600 s), so the fault would never start; keep START below the "
       "duration (write fault = NAME START DURATION [SIZE] [key=value ...]; START, DURATION and "
       "SIZE may be ranges lo..hi, drawn per run)."},
      {"lever = 600:0.9, 3600:0.6\n",
       "s.ini:3: scenario key 'lever': the step at 3600 s is at or after the end of the scenario "
       "(duration 3600 s), so it is never reached."},
      {"lever = 600:0.9, 1500:0.6,\n",
       "s.ini:3: scenario key 'lever' = '600:0.9, 1500:0.6,' ends in ','; write the steps "
       "'time:value' separated by commas."},
      {"fault = shaft_speed_low 10 20 kind=loss kind=offset\n",
       "s.ini:3: fault = 'shaft_speed_low 10 20 kind=loss kind=offset': 'kind' is given twice "
       "(write fault = NAME START DURATION [SIZE] [key=value ...]; START, DURATION and SIZE may "
       "be ranges lo..hi, drawn per run)."},
      {"fault = pitch_sensor 10 20 sign=random sign=random\n",
       "s.ini:3: fault = 'pitch_sensor 10 20 sign=random sign=random': 'sign' is given twice "
       "(write fault = NAME START DURATION [SIZE] [key=value ...]; START, DURATION and SIZE may "
       "be ranges lo..hi, drawn per run)."},
      {"seed = 1\0 2\n"s, "s.ini:3: the line holds a NUL byte (\\x00) at column 9."},
      {"seed = 1\r2\n",
       "s.ini:3: the line holds a carriage return (\\r) at column 9 that does "
       "not end the line (lines end in LF or CR LF)."},
      {"seed = \x1b[2J\n", "s.ini:3: the line holds the control character \\x1b at column 8."},
      {"# \xff\n", "s.ini:3: the line is not valid UTF-8 at column 3 (byte \\xff)."},
  };
  for (const Case& c : cases) {
    EXPECT_EQ(ErrorOfScenario("duration = 3600\ninitial_lever = 0.5\n" + c.text), c.message)
        << c.message;
  }
}

TEST(Scenario, DurationMustMakeAtLeastOneSampleAndNotTooMany) {
  EXPECT_EQ(ErrorOfScenario("duration = 0.4\ninitial_lever = 0.5\n"),
            "s.ini:1: scenario key 'duration' = '0.4' makes 0.4 samples of sample_period 1 s; a "
            "run has from 1 to 1e+12 samples.");
  EXPECT_EQ(ErrorOfScenario("duration = 1e12\nsample_period = 1e-3\ninitial_lever = 0.5\n"),
            "s.ini:1: scenario key 'duration' = '1e12' makes 1e+15 samples of sample_period "
            "0.001 s; a run has from 1 to 1e+12 samples.");
  EXPECT_EQ(ParseScenario("duration = 1\ninitial_lever = 0.5\n", "s.ini").duration, 1.0);
}

TEST(Scenario, RandomStaircaseOfTooManyLevelsIsRefused) {
  EXPECT_EQ(ErrorOfScenario("duration = 1e7\ninitial_lever = 0.5\nlever = random\n"
                            "lever_levels = 0.3 0.9\nlever_dwell = 1 20\n"),
            "s.ini:5: scenario key 'lever_dwell' = '1 20': dwells from 1 s over the duration "
            "1e+07 s make up to 1e+07 levels, more than the 1000000 a random staircase may have; "
            "raise the shortest dwell.");
  EXPECT_NO_THROW(
      ParseScenario("duration = 1e7\ninitial_lever = 0.5\nlever = random\n"
                    "lever_levels = 0.3 0.9\nlever_dwell = 10 20\n",
                    "s.ini"));
}

TEST(Scenario, AByteOrderMarkAndCrLfLineEndsAreRead) {
  const Scenario s = ParseScenario(
      "\xEF\xBB\xBF"
      "duration = 100\r\ninitial_lever = 0.5\r\nfault = engine_gain 10 20\r\n",
      "s.ini");
  EXPECT_EQ(s.duration, 100.0);
  ASSERT_EQ(s.faults.size(), 1u);
  EXPECT_EQ(s.faults[0].origin, "s.ini:3");
}

TEST(Scenario, ALineLongerThanItsLimitIsRefused) {
  const std::string at = "# " + std::string(kMaxScenarioLineBytes - 2, 'x') + "\r\n";
  EXPECT_NO_THROW(ParseScenario("duration = 100\ninitial_lever = 0.5\n" + at, "s.ini"));
  EXPECT_EQ(ErrorOfScenario("duration = 100\n# " + std::string(kMaxScenarioLineBytes, 'x') + "\n"),
            "s.ini:2: the line is longer than 64 KiB, the longest line a scenario may have.");
}

TEST(Scenario, MoreFaultLinesThanItsLimitAreRefused) {
  std::string text = "duration = 3600\ninitial_lever = 0.5\n";
  for (std::size_t i = 0; i < kMaxFaultLines; ++i) text += "fault = engine_gain 10 20\n";
  EXPECT_EQ(ParseScenario(text, "s.ini").faults.size(), kMaxFaultLines);
  EXPECT_EQ(ErrorOfScenario(text + "fault = engine_gain 10 20\n"),
            "s.ini:10003: a fault = line beyond the 10000 a scenario may have.");
}

TEST(Scenario, MessagesShowLongValuesCut) {
  const std::string error = ErrorOfScenario("duration = " + std::string(1000, '9') + "x\n");
  EXPECT_EQ(error, "s.ini:1: scenario key 'duration' = '" + std::string(200, '9') +
                       "...' is not a number in [1e-09, 1e+12].");
}

TEST(Scenario, ReadsDriftLines) {
  const Scenario s = ParseScenario(
      "duration = 36000\ninitial_lever = 0.5\ndrift = k_r 0 36000 0.25\n"
      "drift = k_y 1000..2000 20000 -0.05..-0.02\n",
      "s.ini");
  ASSERT_EQ(s.drifts.size(), 2u);
  EXPECT_EQ(s.drifts[0].parameter, "k_r");
  EXPECT_EQ(s.drifts[0].duration, 36000.0);
  EXPECT_EQ(s.drifts[0].change, 0.25);
  EXPECT_EQ(s.drifts[0].origin, "s.ini:3");
  EXPECT_FALSE(s.drifts[0].start_range);
  ASSERT_TRUE(s.drifts[1].start_range && s.drifts[1].change_range);
  EXPECT_EQ(s.drifts[1].change_range->lo, -0.05);
  EXPECT_EQ(s.drifts[1].change_range->hi, -0.02);
}

TEST(Scenario, ADriftIsLinearFromItsStartOverItsDurationAndHeldAfter) {
  DriftSpec d;
  d.start = 100;
  d.duration = 1000;
  d.change = 0.25;
  EXPECT_EQ(d.FactorAt(0), 1.0);
  EXPECT_EQ(d.FactorAt(100), 1.0);
  EXPECT_DOUBLE_EQ(d.FactorAt(600), 1.125);
  EXPECT_DOUBLE_EQ(d.FactorAt(1100), 1.25);
  EXPECT_DOUBLE_EQ(d.FactorAt(1e9), 1.25);
}

TEST(Scenario, BadDriftLinesAreRefusedNamingTheLine) {
  const std::string head = "duration = 1000\ninitial_lever = 0.5\n";
  EXPECT_THAT(ErrorOfScenario(head + "drift = hull 0 100 0.1\n"),
              HasSubstr("s.ini:3: drift = 'hull 0 100 0.1': unknown parameter 'hull'; a drift "
                        "changes one of: k_r k_t k_q k_y"));
  EXPECT_THAT(ErrorOfScenario(head + "drift = k_r 0 100\n"), HasSubstr("too few fields"));
  EXPECT_THAT(ErrorOfScenario(head + "drift = k_r 0 100 0.1 0.2\n"), HasSubstr("too many fields"));
  EXPECT_THAT(ErrorOfScenario(head + "drift = k_r 0 100 -1\n"),
              HasSubstr("CHANGE '-1' is not a relative change > -1"));
  EXPECT_THAT(ErrorOfScenario(head + "drift = k_r 0 100 -2..0.1\n"),
              HasSubstr("CHANGE '-2..0.1' is not a relative change > -1"));
  EXPECT_THAT(ErrorOfScenario(head + "drift = k_r 0 0 0.1\n"),
              HasSubstr("DURATION '0' is not a time > 0"));
  EXPECT_THAT(ErrorOfScenario(head + "drift = k_r 1000 10 0.1\n"),
              HasSubstr("START '1000' is not a time >= 0"));
  EXPECT_THAT(ErrorOfScenario(head + "drift = k_r 0..2000 10 0.1\n"),
              HasSubstr("START '0..2000' is not a time >= 0"));
  EXPECT_THAT(ErrorOfScenario(head + "drift = k_r 0 10 0.2..0.1\n"),
              HasSubstr("is a range with lo > hi"));
}

TEST(Scenario, DriftRangesAreDrawnPerRunWithinThemAndRepeatWithTheSeed) {
  const Scenario s = ParseScenario(
      "duration = 36000\ninitial_lever = 0.5\ndrift = k_r 0..1000 20000..30000 0.1..0.3\n",
      "s.ini");
  double lo = 1.0, hi = 0.0;
  for (std::uint64_t seed = 1; seed <= 200; ++seed) {
    const auto d = s.DriftsOfRun(seed);
    ASSERT_EQ(d.size(), 1u);
    EXPECT_FALSE(d[0].change_range);
    ASSERT_GE(d[0].start, 0.0);
    ASSERT_LT(d[0].start, 1000.0);
    ASSERT_GE(d[0].duration, 20000.0);
    ASSERT_LT(d[0].duration, 30000.0);
    lo = std::min(lo, d[0].change);
    hi = std::max(hi, d[0].change);
    EXPECT_EQ(s.DriftsOfRun(seed)[0].change, d[0].change);
  }
  // 200 uniform draws cover most of [0.1, 0.3].
  EXPECT_LT(lo, 0.11);
  EXPECT_GT(hi, 0.29);
}

TEST(Scenario, DriftLinesDoNotMoveTheFaultsARunDraws) {
  const std::string faults =
      "duration = 36000\ninitial_lever = 0.5\nfault = engine_gain 100..20000 500..900 "
      "-0.3..-0.1\nfault = pitch_leak 100..20000 500 0.01\nfaults_per_run = 1\n";
  const Scenario plain = ParseScenario(faults, "s.ini");
  const Scenario drifting = ParseScenario(faults + "drift = k_r 0..100 30000 0.1..0.3\n", "s.ini");
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    const auto a = plain.FaultsOfRun(seed), b = drifting.FaultsOfRun(seed);
    ASSERT_EQ(a.size(), b.size());
    for (std::size_t i = 0; i < a.size(); ++i) {
      EXPECT_EQ(a[i].name, b[i].name);
      EXPECT_EQ(a[i].start, b[i].start);
      EXPECT_EQ(a[i].size, b[i].size);
    }
  }
}

}  // namespace
}  // namespace fdi::ship
