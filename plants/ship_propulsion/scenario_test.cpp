// Tests of the scenario files of SHIP_BENCHMARK.md (scenario.hpp): what a file sets, the errors
// a user can make in one (each naming file:line), [scenario] sections, and the seeded random
// staircases.

#include "scenario.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <random>
#include <string>
#include <vector>

#include "fdi/error.hpp"
#include "fdi_test_support.hpp"

namespace fdi::ship {
namespace {

using ::fdi::testing::ConfigErrorOf;
using ::testing::HasSubstr;
using ::testing::Not;

std::string ErrorOfScenario(const std::string& text) {
  return ConfigErrorOf([&] { ParseScenario(text, "s.ini"); });
}

// The example of SHIP_BENCHMARK.md, "Scenario files", with its comments.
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
    const Scenario s = ParseScenario(::fdi::testing::ReadText(path), path.string());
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
  // SHIP_BENCHMARK.md, "Faults": the default sizes.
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
  EXPECT_EQ(s.faults[1].kind, "offset");
  EXPECT_EQ(s.faults[4].rise, 100.0);
}

TEST(Scenario, FaultsReadKindAndRise) {
  const Scenario s = ParseScenario(
      "duration = 100\ninitial_lever = 0.5\n"
      "fault = shaft_speed_low 10 20 kind=loss\nfault = pitch_leak 30 40 0.02 rise=50\n",
      "s.ini");
  ASSERT_EQ(s.faults.size(), 2u);
  EXPECT_EQ(s.faults[0].kind, "loss");
  EXPECT_EQ(s.faults[0].size, -0.25);
  EXPECT_EQ(s.faults[1].size, 0.02);
  EXPECT_EQ(s.faults[1].rise, 50.0);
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

}  // namespace
}  // namespace fdi::ship
