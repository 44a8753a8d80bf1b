// Tests of the three_tank plant through the plugin registry: the operating point against the
// mass balances solved by hand, the integration against one with a hundred times smaller steps,
// the closed-loop effect of each fault of a scenario file against a separate simulation of the
// same plant (docs/three-tank.md), ramps and stuck sensors, the noise and its seeds, channels and
// flags, and the errors of a bad file or bad parameters.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "fdi/error.hpp"
#include "fdi/stage.hpp"
#include "fdi_test_support.hpp"

namespace fdi {
namespace {

using ::fdi::test::ConfigErrorOf;
using ::fdi::test::MakeStage;
using ::fdi::test::Record;
using ::fdi::test::TempDir;
using ::fdi::test::Trace;
using ::fdi::test::TwoPass;
using ::fdi::test::WriteText;
using ::testing::HasSubstr;

Instance<Plant> MakeTanks(const TempDir& dir, const std::string& scenario,
                          const std::string& extra = "noise = false\n") {
  WriteText(dir / "s.ini", scenario);
  return MakeStage<Plant>("[plant]\nplugin = three_tank\nscenario = s.ini\n" + extra, "plant",
                          dir.path());
}

Trace Simulate(const std::string& scenario, const std::string& extra = "noise = false\n",
               std::uint64_t seed = 1) {
  TempDir dir;
  const auto plant = MakeTanks(dir, scenario, extra);
  return Record(*plant, seed);
}

std::string Scenario(double duration, const std::string& more = "") {
  return "duration = " + std::to_string(duration) + "\nsample_period = 1\n" + more;
}

// The preset's constants, written out for the hand computations.
constexpr double kArea = 0.0154, kPipe = 5e-5, kAz13 = 0.46, kAz32 = 0.45, kAz20 = 0.60;
constexpr double kG = 9.81;

TEST(ThreeTank, RestsAtTheOperatingPointTheMassBalancesGive) {
  // T3 passes on what it gets: az13^2 (h1 - h3) = az32^2 (h3 - h2); pump 1 replaces Q13 and pump
  // 2 what the outlet takes beyond Q32.
  const double h1 = 0.5, h2 = 0.3;
  const double h3 = (kAz13 * kAz13 * h1 + kAz32 * kAz32 * h2) / (kAz13 * kAz13 + kAz32 * kAz32);
  const double q13 = kAz13 * kPipe * std::sqrt(2 * kG * (h1 - h3));
  const double q20 = kAz20 * kPipe * std::sqrt(2 * kG * h2);
  const Trace run = Simulate(Scenario(600));
  ASSERT_EQ(run.size(), 600u);
  for (std::size_t k = 0; k < run.size(); k += 97) {
    EXPECT_NEAR(run.At("h1", k), h1, 1e-12);
    EXPECT_NEAR(run.At("h2", k), h2, 1e-12);
    EXPECT_NEAR(run.At("h3", k), h3, 1e-9);
    EXPECT_NEAR(run.At("q1", k), q13, 1e-14);
    EXPECT_NEAR(run.At("q2", k), q20 - q13, 1e-14);
    EXPECT_NEAR(run.At("q13", k), q13, 1e-14);
    EXPECT_NEAR(run.At("q32", k), q13, 1e-14);
    EXPECT_NEAR(run.At("q20", k), q20, 1e-14);
    EXPECT_EQ(run.At("h1_m", k), run.At("h1", k));  // noise off
  }
  EXPECT_NEAR(h3, 0.4022, 1e-4);  // the operating point of docs/three-tank.md
  // Another start, other levels: the balances there, the loops holding them.
  const Trace other = Simulate(Scenario(300, "initial_h1 = 0.4\ninitial_h2 = 0.2\n"));
  const double g3 = (kAz13 * kAz13 * 0.4 + kAz32 * kAz32 * 0.2) / (kAz13 * kAz13 + kAz32 * kAz32);
  EXPECT_NEAR(other.At("h3", 299), g3, 1e-9);
  EXPECT_NEAR(other.At("h1", 299), 0.4, 1e-12);
  EXPECT_EQ(other.At("h1_ref", 0), 0.4);
}

TEST(ThreeTank, IntegratesLikeAHundredTimesSmallerStep) {
  // Set-point steps, a reversal of the flow through pipe 32 (a large leak in T3) and a clog.
  const std::string scenario =
      Scenario(3000,
               "h1 = 200:0.55, 1500:0.35\nh2 = 400:0.25, 1800:0.45\n"
               "fault = leak3 600 500 2e-5\nfault = clog13 2000 600 0.5\n");
  const Trace coarse = Simulate(scenario);
  const Trace fine = Simulate(scenario, "noise = false\nsubsteps = 100\n");
  double worst = 0.0, reversed = 0.0;
  for (std::size_t k = 0; k < coarse.size(); ++k) {
    for (const char* h : {"h1", "h2", "h3"}) {
      worst = std::max(worst, std::abs(coarse.At(h, k) - fine.At(h, k)));
    }
    reversed = std::min(reversed, fine.At("q32", k));
  }
  EXPECT_LT(reversed, 0.0);  // the leak drew water back from T2
  // 1.2e-6 m, where the flow through pipe 32 reverses: the linear zone's slope makes the plant
  // fast there. Elsewhere the two agree to 1e-9 m.
  EXPECT_LT(worst, 5e-6);  // 200 times below the sensor noise
}

// A fault from 500 s in a 4000-s noise-free run: the changes of the true levels and of the pump
// commands from before the fault to the end.
struct Change {
  double h1, h2, h3, q1, q2;
};

Change Effect(const std::string& fault) {
  const Trace run = Simulate(Scenario(4000, "fault = " + fault + "\n"));
  const std::size_t before = 499, end = run.size() - 1;
  const auto d = [&](const char* c) { return run.At(c, end) - run.At(c, before); };
  return {d("h1"), d("h2"), d("h3"), d("q1"), d("q2")};
}

TEST(ThreeTank, FaultsOfAScenarioMoveThePlantAsTheSeparateSimulationDoes) {
  // docs/three-tank.md, closed-loop fault effects (steady changes; the separate simulation
  // prints two or three digits): the loops take the leaks, the pump losses and the outlet clog
  // on the pumps; a leak in T3 and the pipe clogs move the uncontrolled h3.
  struct Case {
    std::string fault;
    Change want;
  };
  const Case cases[] = {
      {"leak1 500 4000 5e-6", {0, 0, 0, 1.57e-5, 0}},
      {"leak2 500 4000 5e-6", {0, 0, 0, 0, 1.21e-5}},
      {"leak3 500 4000 5e-6", {0, 0, -0.041, 6.1e-6, 7.2e-6}},
      {"clog13 500 4000 0.3", {0, 0, -0.0345, -5.9e-6, 5.9e-6}},
      {"clog32 500 4000 0.3", {0, 0, 0.034, -6.1e-6, 6.1e-6}},
      {"clog20 500 4000 0.2", {0, 0, 0, 0, -1.46e-5}},
      {"pump1 500 4000 0.2", {0, 0, 0, 8.0e-6, 0}},
      {"pump2 500 4000 0.2", {0, 0, 0, 0, 1.02e-5}},
      {"sensor1 500 4000 0.01", {-0.010, 0, -0.005, -8e-7, 8e-7}},
      {"sensor3 500 4000 0.01", {0, 0, 0, 0, 0}},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.fault);
    const Change got = Effect(c.fault);
    // Within 5 % of the printed change and half a unit of its last digit (1e-4 m, 1e-7 m^3/s).
    const auto near = [](double value, double want, double unit) {
      return std::abs(value - want) <= 0.05 * std::abs(want) + 0.5 * unit;
    };
    EXPECT_TRUE(near(got.h1, c.want.h1, 1e-4)) << got.h1;
    EXPECT_TRUE(near(got.h2, c.want.h2, 1e-4)) << got.h2;
    EXPECT_TRUE(near(got.h3, c.want.h3, 1e-4)) << got.h3;
    EXPECT_TRUE(near(got.q1, c.want.q1, 1e-7)) << got.q1;
    EXPECT_TRUE(near(got.q2, c.want.q2, 1e-7)) << got.q2;
  }
}

TEST(ThreeTank, AFaultRisesOverItsRiseTimeAndASensorCanStick) {
  const Trace run = Simulate(Scenario(1000,
                                      "fault = sensor3 100 500 0.02 rise=200\n"
                                      "fault = sensor2 300 200 kind=stuck\n"
                                      "h2 = 310:0.35\n"));
  for (std::size_t k = 0; k < run.size(); ++k) {
    const double t = static_cast<double>(k);
    const double bias = t < 100 || t >= 600 ? 0.0 : 0.02 * std::min(1.0, (t - 100) / 200);
    ASSERT_NEAR(run.At("h3_m", k) - run.At("h3", k), bias, 1e-15) << "t = " << t;
    EXPECT_EQ(run.At("fault_sensor3", k), t >= 100 && t < 600 ? 1.0 : 0.0);
  }
  // Stuck from 300 s at what it read then, while the true level climbs to the new set-point:
  // the loop, blind, drives h2 on.
  for (std::size_t k = 300; k < 500; ++k) EXPECT_EQ(run.At("h2_m", k), run.At("h2_m", 300));
  EXPECT_GT(run.At("h2", 499), 0.4);
  EXPECT_NEAR(run.At("h2_m", 500), run.At("h2", 500), 1e-15);  // reads again after
}

TEST(ThreeTank, NoiseHasItsSigmasThePumpsHoldTheirsAndSeedsRepeat) {
  const std::string scenario = Scenario(20000);
  const Trace a = Simulate(scenario, "", 3);
  const Trace b = Simulate(scenario, "", 3);
  const Trace c = Simulate(scenario, "", 4);
  EXPECT_EQ(a.rows, b.rows);
  EXPECT_NE(a.rows, c.rows);
  std::vector<double> level, pump;
  std::size_t changes = 0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    level.push_back(a.At("h2_m", k) - a.At("h2", k));
    pump.push_back(a.At("q1_delivered", k) - a.At("q1", k));
    if (k > 0 && std::abs(pump[k] - pump[k - 1]) > 1e-15) {  // more than rounding
      ++changes;
      EXPECT_EQ(k % 15, 0u) << "the pump noise holds 15 s";
    }
  }
  EXPECT_GT(changes, 1000u);
  EXPECT_NEAR(TwoPass(level).std, 1e-3, 0.03e-3);
  // One value per 15-s hold: 1333 of them.
  std::vector<double> held;
  for (std::size_t k = 0; k < pump.size(); k += 15) held.push_back(pump[k]);
  EXPECT_NEAR(TwoPass(held).std, 2e-7, 0.1e-7);
}

TEST(ThreeTank, RandomSetPointsStayInTheirLevelsAndAFlagPerFaultName) {
  const Trace run = Simulate(Scenario(5000,
                                      "h1 = random\nh1_levels = 0.4 0.55\nh2 = random\n"
                                      "h2_levels = 0.2 0.35\ndwell = 300 600\n"
                                      "fault = leak1 1000..3000 200\nfault = leak1 4000 100\n"
                                      "fault = pump2 100 50 0.3\nfaults_per_run = 2\n"),
                             "noise = false\n", 9);
  std::vector<std::string> flags;
  for (const std::string& name : run.names) {
    if (name.starts_with("fault_")) flags.push_back(name);
  }
  EXPECT_EQ(flags, (std::vector<std::string>{"fault_leak1", "fault_pump2"}));
  std::size_t steps = 0;
  for (std::size_t k = 1; k < run.size(); ++k) {
    const double r = run.At("h1_ref", k);
    if (r != run.At("h1_ref", k - 1)) {
      ++steps;
      EXPECT_GE(r, 0.4);
      EXPECT_LE(r, 0.55);
    }
    EXPECT_GE(run.At("h2_ref", k), k < 300 ? 0.3 : 0.2);
  }
  EXPECT_GE(steps, 5u);
  EXPECT_LE(steps, 17u);
}

TEST(ThreeTank, BadFilesAndParametersAreErrorsNamingWhatIsWrong) {
  TempDir dir;
  const auto error = [&](const std::string& scenario, const std::string& extra = "") {
    return ConfigErrorOf([&] { MakeTanks(dir, scenario, extra); });
  };
  EXPECT_THAT(error(Scenario(100, "fault = leak4 10 20\n")),
              HasSubstr("s.ini:3: fault = 'leak4 10 20': unknown fault 'leak4'; the faults are: "
                        "leak1 leak2 leak3 clog13 clog32 clog20 pump1 pump2 sensor1 sensor2 "
                        "sensor3"));
  EXPECT_THAT(error(Scenario(100, "fault = clog13 10 20 0.5..1.5\n")),
              HasSubstr("s.ini:3: fault clog13 takes a size in [0, 1] (the fraction lost)."));
  EXPECT_THAT(error(Scenario(100, "fault = leak2 10 20 -1e-6\n")),
              HasSubstr("s.ini:3: fault leak2 takes a size in [0, 0.001]"));
  EXPECT_THAT(error(Scenario(100, "fault = pump1 10 20 sign=random\n")),
              HasSubstr("not sign=random."));
  EXPECT_THAT(error(Scenario(100, "fault = sensor1 10 20 kind=drift\n")),
              HasSubstr("kind must be bias or stuck"));
  EXPECT_THAT(
      error(Scenario(100, "h1 = 10:0.7\n")),
      HasSubstr("s.ini: the h1 set-point 0.7 m is above the tanks' height h_max = 0.62 m."));
  EXPECT_THAT(error(Scenario(100, "initial_h2 = 0.6\n")),
              HasSubstr("the pumps cannot hold the initial levels h1 = 0.5 m, h2 = 0.6 m"));
  EXPECT_THAT(error(Scenario(100, "h1_levels = 0.1 0.2\n")),
              HasSubstr("s.ini:3: scenario key 'h1_levels' is read only with h1 = random"));
  EXPECT_THAT(error("duration = 100\nsample_period = 1.5\n"),
              HasSubstr("sample_period 1.5 s is not a multiple of the controller period 1 s."));
  EXPECT_THAT(error(Scenario(100), "h2_set = 0.05\n"),
              HasSubstr("[plant] (plugin three_tank): the pumps cannot hold the operating point "
                        "h1_set = 0.5 m, h2_set = 0.05 m: it needs Q1 = 4.779"));
}

}  // namespace
}  // namespace fdi
