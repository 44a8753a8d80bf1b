// Tests of the ship_propulsion plant through the plugin registry: the closed loop's steady states
// (docs/ship-benchmark.md's table), the effect of each fault, separate mode, the accuracy of the
// RK4 integration against a 1 ms reference, seeds and noise, channels and config errors, and the
// faults a run draws from ranges and faults_per_run.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include "fdi/error.hpp"
#include "fdi/params.hpp"
#include "fdi/run.hpp"
#include "fdi/stage.hpp"
#include "fdi_test_support.hpp"
#include "scenario.hpp"
#include "ship_model.hpp"

namespace fdi {
namespace {

using ::fdi::test::ConfigErrorOf;
using ::fdi::test::ErrorOf;
using ::fdi::test::MakeStage;
using ::fdi::test::ReadText;
using ::fdi::test::Record;
using ::fdi::test::TempDir;
using ::fdi::test::Trace;
using ::fdi::test::WriteText;
using ::testing::HasSubstr;

// A ship plant on scenario text `scenario` (written to `dir`/s.ini) with extra plant keys.
Instance<Plant> MakeShip(const TempDir& dir, const std::string& scenario,
                         const std::string& extra = "noise = false\n") {
  WriteText(dir / "s.ini", scenario);
  return MakeStage<Plant>("[plant]\nplugin = ship_propulsion\nscenario = s.ini\n" + extra, "plant",
                          dir.path());
}

Trace Simulate(const std::string& scenario, const std::string& extra = "noise = false\n",
               std::uint64_t seed = 1) {
  TempDir dir;
  const auto plant = MakeShip(dir, scenario, extra);
  return Record(*plant, seed);
}

// A combinator-mode scenario starting at `lever`.
std::string Combinator(double lever, double duration, const std::string& more = "") {
  return "duration = " + std::to_string(duration) +
         "\nsample_period = 1\nmode = combinator\ninitial_lever = " + std::to_string(lever) + "\n" +
         more;
}

// docs/ship-benchmark.md, "Expected noise-free steady states of the closed loop".
struct Expected {
  double lever, n, theta, u, y;
};
const Expected kBenchmarkSteady[] = {{0.4, 1.73, 0.50, 3.37, 0.106},
                                     {0.6, 1.99, 0.75, 5.21, 0.290},
                                     {0.8, 2.24, 1.00, 7.18, 0.667},
                                     {1.0, 2.50, 1.00, 8.00, 0.829}};

TEST(ShipPropulsion, StartsAndStaysInTheSteadyStatesOfTheBenchmarkTable) {
  for (const Expected& e : kBenchmarkSteady) {
    SCOPED_TRACE("L = " + std::to_string(e.lever));
    const Trace run = Simulate(Combinator(e.lever, 600));
    ASSERT_EQ(run.size(), 600u);
    for (std::size_t k = 0; k < run.size(); k += 50) {
      SCOPED_TRACE("sample " + std::to_string(k));
      EXPECT_NEAR(run.At("n", k), e.n, 0.01 * e.n);
      EXPECT_NEAR(run.At("theta", k), e.theta, 0.01 * e.theta);
      EXPECT_NEAR(run.At("U", k), e.u, 0.01 * e.u);
      EXPECT_NEAR(run.At("Y", k), e.y, 0.01 * e.y);
    }
    // It starts there, so it stays: no drift over the run.
    for (const char* channel : {"n", "theta", "U", "Y", "Q_eng"}) {
      const double first = run.At(channel, 0);
      EXPECT_NEAR(run.At(channel, 599), first, 1e-6 * std::abs(first)) << channel;
    }
  }
}

TEST(ShipPropulsion, SteadyRunLogsTheCombinatorReferences) {
  const Trace run = Simulate(Combinator(0.6, 20));
  EXPECT_NEAR(run.At("lever", 10), 0.6, 1e-12);
  EXPECT_NEAR(run.At("theta_ref", 10), 0.75, 1e-12);
  EXPECT_NEAR(run.At("n_ref", 10), 1.6 + 0.9 * 0.3 / 0.7, 1e-12);
}

TEST(ShipPropulsion, TruthChannelsAreConsistentWithTheForces) {
  // Q_prop and T_prop are the propeller's torque and thrust at the logged state.
  const Trace run = Simulate(Combinator(0.8, 20));
  const ship::Parameters p;
  const double theta = run.At("theta", 5), n = run.At("n", 5), u = run.At("U", 5);
  // theta = 1.0 is a table row: a = 0.4740, b = -0.4220, c = 0.07049, d = -0.05681.
  const double va = 0.8 * u;
  ASSERT_NEAR(theta, 1.0, 1e-9);
  EXPECT_NEAR(run.At("T_prop", 5),
              1025.0 * 625.0 * 0.4740 * n * n + 1025.0 * 125.0 * -0.4220 * n * va,
              1e-6 * run.At("T_prop", 5));
  EXPECT_NEAR(run.At("Q_prop", 5),
              1025.0 * 3125.0 * 0.07049 * n * n + 1025.0 * 625.0 * -0.05681 * n * va,
              1e-6 * run.At("Q_prop", 5));
  // In the steady state the engine torque meets the propeller's, and thrust the resistance.
  EXPECT_NEAR(run.At("Q_eng", 5), run.At("Q_prop", 5), 1e-6 * run.At("Q_eng", 5));
  EXPECT_NEAR((1.0 - p.thrust_deduction) * run.At("T_prop", 5), p.k_r * u * u,
              1e-6 * p.k_r * u * u);
}

// ---- Faults: each compared with the same scenario without the fault, noise off. ----

TEST(ShipPropulsion, EngineGainFaultRaisesFuelIndex) {
  const Trace clean = Simulate(Combinator(0.85, 800));
  const Trace fault = Simulate(Combinator(0.85, 800, "fault = engine_gain 200 500 -0.2\n"));
  // Y K_y (1 + dK) holds the same torque: Y rises by 1 / 0.8 - 1 = 25 %.
  EXPECT_NEAR(fault.At("Y", 690) / clean.At("Y", 690) - 1.0, 0.25, 0.02);
  EXPECT_NEAR(fault.At("Y", 190) / clean.At("Y", 190) - 1.0, 0.0, 1e-9);  // before the fault
}

TEST(ShipPropulsion, EngineGainFaultKeepsShaftSpeedAndShipSpeed) {
  const Trace clean = Simulate(Combinator(0.85, 800));
  const Trace fault = Simulate(Combinator(0.85, 800, "fault = engine_gain 200 500 -0.2\n"));
  EXPECT_NEAR(fault.At("n", 690) / clean.At("n", 690), 1.0, 0.005);
  EXPECT_NEAR(fault.At("U", 690) / clean.At("U", 690), 1.0, 0.005);
}

TEST(ShipPropulsion, FaultFlagIsRaisedWhileTheFaultIsActive) {
  const Trace run = Simulate(Combinator(0.85, 800, "fault = engine_gain 200 500 -0.2\n"));
  for (std::size_t k = 0; k < run.size(); ++k) {
    const double expected = k >= 200 && k < 700 ? 1.0 : 0.0;
    ASSERT_EQ(run.At("fault_engine_gain", k), expected) << "sample " << k;
  }
}

TEST(ShipPropulsion, ShaftSpeedHighFaultLowersTheTrueShaftSpeed) {
  const Trace clean = Simulate(Combinator(0.85, 1700));
  const Trace fault = Simulate(Combinator(0.85, 1700, "fault = shaft_speed_high 100 1500 0.25\n"));
  // The governor holds n_m = n + 0.25 at n_ref.
  EXPECT_NEAR(clean.At("n", 1599) - fault.At("n", 1599), 0.25, 0.01);
  EXPECT_NEAR(fault.At("n_m", 1599), clean.At("n", 1599), 1e-3);
}

TEST(ShipPropulsion, ShaftSpeedHighFaultSlowsTheShipWithATimeConstantOfTensOfSeconds) {
  const Trace fault = Simulate(Combinator(0.85, 1700, "fault = shaft_speed_high 100 1500 0.25\n"));
  const std::vector<double> u = fault.Column("U");
  const double before = u[100];
  const double after = u[1599];    // 1500 s, many time constants later
  ASSERT_LT(after, before - 0.1);  // the ship slows
  // The 63 % time of U's response, interpolated between the 1 s samples.
  const double target = before - (1.0 - std::exp(-1.0)) * (before - after);
  double t63 = -1.0;
  for (std::size_t k = 101; k < u.size(); ++k) {
    if (u[k] <= target) {
      t63 = static_cast<double>(k - 1 - 100) + (u[k - 1] - target) / (u[k - 1] - u[k]);
      break;
    }
  }
  std::cout << "[ ship ] U's 63 % time after shaft_speed_high 0.25 at L = 0.85: " << t63 << " s\n";
  RecordProperty("u_63_percent_time_s", std::to_string(t63));
  EXPECT_GT(t63, 10.0);
  EXPECT_LT(t63, 100.0);
}

TEST(ShipPropulsion, ShaftSpeedLowFaultRaisesTheTrueShaftSpeed) {
  const Trace clean = Simulate(Combinator(0.7, 1000));
  const Trace fault = Simulate(Combinator(0.7, 1000, "fault = shaft_speed_low 100 800\n"));
  EXPECT_NEAR(fault.At("n", 890) - clean.At("n", 890), 0.25, 0.01);  // default size -0.25
  EXPECT_GT(fault.At("U", 890), clean.At("U", 890));
}

TEST(ShipPropulsion, ShaftSpeedLossDrivesFuelIndexToItsUpperLimit) {
  const Trace run = Simulate(Combinator(0.7, 400, "fault = shaft_speed_low 100 200 kind=loss\n"));
  EXPECT_LT(run.At("Y", 99), 1.0);
  for (std::size_t k = 100; k < 300; ++k) {
    ASSERT_EQ(run.At("Y", k), 1.0) << "sample " << k;
    ASSERT_EQ(run.At("Y_m", k), 1.0) << "sample " << k;
  }
}

TEST(ShipPropulsion, ShaftSpeedLossReadsZero) {
  const Trace run = Simulate(Combinator(0.7, 400, "fault = shaft_speed_low 100 200 kind=loss\n"));
  EXPECT_GT(run.At("n_m", 99), 1.0);
  for (std::size_t k = 100; k < 300; ++k) ASSERT_EQ(run.At("n_m", k), 0.0) << "sample " << k;
  EXPECT_GT(run.At("n_m", 300), 1.0);
}

TEST(ShipPropulsion, PitchSensorFaultLowersTheTruePitch) {
  const Trace clean = Simulate(Combinator(0.85, 500));
  const Trace fault = Simulate(Combinator(0.85, 500, "fault = pitch_sensor 100 300 0.1\n"));
  EXPECT_NEAR(clean.At("theta", 390) - fault.At("theta", 390), 0.1, 1e-3);
  // Once it is removed the pitch comes back.
  EXPECT_NEAR(clean.At("theta", 490) - fault.At("theta", 490), 0.0, 1e-3);
}

TEST(ShipPropulsion, PitchSensorFaultOffsetsTheMeasuredPitch) {
  const Trace run = Simulate(Combinator(0.85, 500, "fault = pitch_sensor 100 300 0.1\n"));
  for (std::size_t k = 0; k < run.size(); ++k) {
    const double offset = k >= 100 && k < 400 ? 0.1 : 0.0;
    ASSERT_NEAR(run.At("theta_m", k) - run.At("theta", k), offset, 1e-12) << "sample " << k;
  }
}

TEST(ShipPropulsion, PitchLeakGivesASteadyPitchDeficitOfLeakOverGain) {
  struct Case {
    std::string params;
    std::string fault;
    double deficit;  // leak / k_theta
  };
  const Case cases[] = {
      {"", "fault = pitch_leak 100 800\n", 0.01 / 0.5},
      {"k_theta = 0.25\n", "fault = pitch_leak 100 800 0.015 rise=50\n", 0.015 / 0.25}};
  for (const Case& c : cases) {
    SCOPED_TRACE(c.params + c.fault);
    const Trace clean = Simulate(Combinator(0.7, 1000), "noise = false\n" + c.params);
    const Trace fault = Simulate(Combinator(0.7, 1000, c.fault), "noise = false\n" + c.params);
    EXPECT_NEAR(clean.At("theta", 890) - fault.At("theta", 890), c.deficit, 0.02 * c.deficit);
  }
}

TEST(ShipPropulsion, PitchLeakRampsUpOverItsRiseTime) {
  const Trace clean = Simulate(Combinator(0.7, 500));
  const Trace fault = Simulate(Combinator(0.7, 500, "fault = pitch_leak 100 300 0.01 rise=100\n"));
  // The leak ramps as s t (s = 0.01 / 100 per s); the pitch loop d(deficit)/dt = s t - k deficit
  // with k = 0.5 gives deficit(t) = (s / k) (t - (1 - exp(-k t)) / k) while it ramps, then
  // approaches 0.01 / k = 0.02 with the loop's time constant 1 / k = 2 s.
  const double s = 0.01 / 100.0, k = 0.5;
  for (int t = 0; t <= 150; t += 5) {
    const double ramp = std::min(t, 100);
    double expected = s / k * (ramp - (1.0 - std::exp(-k * ramp)) / k);
    if (t > 100) {
      const double at_end = expected;
      expected = 0.02 + (at_end - 0.02) * std::exp(-k * (t - 100));
    }
    const std::size_t i = 100 + static_cast<std::size_t>(t);
    EXPECT_NEAR(clean.At("theta", i) - fault.At("theta", i), expected, 2e-4) << "t = " << t;
  }
  EXPECT_NEAR(clean.At("theta", 99), fault.At("theta", 99), 1e-12);  // before the fault
}

// ---- Separate mode. ----

std::string Separate(double duration, const std::string& more = "") {
  return "duration = " + std::to_string(duration) +
         "\nmode = separate\ninitial_pitch = 0.8\ninitial_shaft_speed = 2.1\n" + more;
}

TEST(ShipPropulsion, SeparateModeHoldsTheInitialPitchAndShaftSpeed) {
  const Trace run = Simulate(Separate(300));
  for (std::size_t k = 0; k < run.size(); ++k) {
    ASSERT_NEAR(run.At("theta", k), 0.8, 1e-9) << "sample " << k;
    ASSERT_NEAR(run.At("n", k), 2.1, 1e-9) << "sample " << k;
  }
}

TEST(ShipPropulsion, SeparateModeFollowsAStepInThePitchSetPoint) {
  const Trace run = Simulate(Separate(400, "pitch = 100:0.6\n"));
  EXPECT_NEAR(run.At("theta", 99), 0.8, 1e-9);
  EXPECT_NEAR(run.At("theta", 390), 0.6, 1e-3);
  EXPECT_NEAR(run.At("n", 390), 2.1, 1e-3);  // the governor holds the shaft speed
  EXPECT_NEAR(run.At("theta_ref", 390), 0.6, 1e-12);
}

TEST(ShipPropulsion, SeparateModeFollowsAStepInTheShaftSpeedSetPoint) {
  const Trace run = Simulate(Separate(400, "shaft_speed = 100:1.9\n"));
  EXPECT_NEAR(run.At("n", 99), 2.1, 1e-9);
  EXPECT_NEAR(run.At("n", 390), 1.9, 1e-3);
  EXPECT_NEAR(run.At("theta", 390), 0.8, 1e-3);  // the pitch stays
}

TEST(ShipPropulsion, SeparateModeSettlesInTheSteadyStateOfItsSetPoints) {
  const Trace run = Simulate(Separate(1500, "pitch = 100:0.6\nshaft_speed = 300:1.9\n"));
  // Against the closed form of the thrust balance at theta = 0.6 (a table row), n = 1.9:
  // k_R U^2 = (1 - t) (rho D^4 a n^2 + rho D^3 b n (1 - w) U), and Y = Q / K_y.
  const double a = 0.2583, b = -0.3718, c = 0.02557, d = -0.02985, n = 1.9;
  const double qa = 1.372e4, qb = -0.85 * 1025.0 * 125.0 * b * n * 0.8,
               qc = -0.85 * 1025.0 * 625.0 * a * n * n;
  const double u = (-qb + std::sqrt(qb * qb - 4.0 * qa * qc)) / (2.0 * qa);
  const double y = (1025.0 * 3125.0 * c * n * n + 1025.0 * 625.0 * d * n * 0.8 * u) / 1.0e6;
  EXPECT_NEAR(run.At("U", 1499), u, 1e-4 * u);
  EXPECT_NEAR(run.At("Y", 1499), y, 1e-4 * y);
}

// The closed-loop steady state at theta = 0.6 (a table row) and n = 1.9 of a plant whose hull
// resistance, thrust and torque coefficients and engine gain are the nominal ones times the
// given factors, in closed form: k_R U^2 = (1 - t) k_T (rho D^4 a n^2 + rho D^3 b n (1 - w) U),
// Y = k_Q Q(n, U) / (k_y K_y).
struct SteadyAtRow {
  double u, y;
};
SteadyAtRow SteadyAt06(double k_r, double k_t, double k_q, double k_y) {
  const double a = 0.2583, b = -0.3718, c = 0.02557, d = -0.02985, n = 1.9;
  const double qa = k_r * 1.372e4, qb = -0.85 * k_t * 1025.0 * 125.0 * b * n * 0.8,
               qc = -0.85 * k_t * 1025.0 * 625.0 * a * n * n;
  const double u = (-qb + std::sqrt(qb * qb - 4.0 * qa * qc)) / (2.0 * qa);
  const double y =
      k_q * (1025.0 * 3125.0 * c * n * n + 1025.0 * 625.0 * d * n * 0.8 * u) / (k_y * 1.0e6);
  return {u, y};
}

TEST(ShipPropulsion, EachDriftSettlesOnTheSteadyStateOfTheDriftedPlant) {
  const std::string run = "pitch = 10:0.6\nshaft_speed = 10:1.9\n";
  struct Case {
    const char* line;
    double k_r, k_t, k_q, k_y;
  };
  for (const Case& c :
       {Case{"drift = k_r 1000 1000 0.25\n", 1.25, 1, 1, 1},
        Case{"drift = k_t 1000 1000 -0.1\n", 1, 0.9, 1, 1},
        Case{"drift = k_q 1000 1000 0.1\n", 1, 1, 1.1, 1},
        Case{"drift = k_y 1000 1000 -0.05\n", 1, 1, 1, 0.95},
        Case{"drift = k_r 1000 500 0.1\ndrift = k_r 1300 500 0.1\n", 1.21, 1, 1, 1}}) {
    SCOPED_TRACE(c.line);
    const Trace trace = Simulate(Separate(4000, run + c.line));
    const SteadyAtRow expected = SteadyAt06(c.k_r, c.k_t, c.k_q, c.k_y);
    const SteadyAtRow nominal = SteadyAt06(1, 1, 1, 1);
    EXPECT_NEAR(trace.At("U", 999), nominal.u, 1e-4 * nominal.u);  // before the drift
    EXPECT_NEAR(trace.At("Y", 999), nominal.y, 1e-4 * nominal.y);
    EXPECT_NEAR(trace.At("U", 3999), expected.u, 1e-4 * expected.u);
    EXPECT_NEAR(trace.At("Y", 3999), expected.y, 1e-4 * expected.y);
    EXPECT_NEAR(trace.At("n", 3999), 1.9, 1e-6);  // the governor holds the shaft speed
  }
}

TEST(ShipPropulsion, DriftChannelsLogEachParametersFactor) {
  const Trace trace = Simulate(Separate(2000, "drift = k_r 100 1000 0.2\ndrift = k_q 0 500 0.1\n"));
  EXPECT_THAT(trace.names, ::testing::Contains("drift_k_r"));
  EXPECT_THAT(trace.names, ::testing::Not(::testing::Contains("drift_k_y")));
  EXPECT_EQ(trace.At("drift_k_r", 50), 1.0);
  EXPECT_DOUBLE_EQ(trace.At("drift_k_r", 600), 1.1);
  EXPECT_DOUBLE_EQ(trace.At("drift_k_r", 1500), 1.2);
  EXPECT_DOUBLE_EQ(trace.At("drift_k_q", 250), 1.05);
  // The torque and thrust channels are the drifted propeller's: settled, Q_prop = Q_eng and
  // (1 - t) T_prop = k_R U^2 with the drifted k_R.
  EXPECT_NEAR(trace.At("Q_prop", 1999), trace.At("Q_eng", 1999), 1e-5 * trace.At("Q_eng", 1999));
  EXPECT_NEAR(0.85 * trace.At("T_prop", 1999), 1.2 * 1.372e4 * std::pow(trace.At("U", 1999), 2),
              1e-4 * trace.At("T_prop", 1999));
}

TEST(ShipPropulsion, ADriftLeavesTheRunUntouchedBeforeItStarts) {
  const std::string scenario = Separate(600, "pitch = 50:0.7\n");
  const Trace plain = Simulate(scenario, "noise = true\n", 3);
  const Trace drifting = Simulate(scenario + "drift = k_r 300 200 0.3\n", "noise = true\n", 3);
  for (std::size_t k = 0; k <= 300; ++k) {
    ASSERT_EQ(plain.At("U_m", k), drifting.At("U_m", k)) << k;
    ASSERT_EQ(plain.At("Y_m", k), drifting.At("Y_m", k)) << k;
  }
  EXPECT_NE(plain.At("U_m", 599), drifting.At("U_m", 599));
}

TEST(ShipPropulsion, SeparateModeInterleavesTheStepsOfBothSetPoints) {
  // Pitch and shaft speed steps at their own times, two of them at the same time: each set-point
  // follows its own list. The pitch reference is not rate limited, n_ref settles 0.05 rev/s per s
  // after its steps (0.1 rev/s takes 2 s).
  const Trace run = Simulate(Separate(
      400, "pitch = 50:0.7, 150:0.9, 250:0.6\nshaft_speed = 100:2.0, 150:2.1, 300:1.95\n"));
  const std::pair<std::size_t, std::pair<double, double>> want[] = {
      {49, {0.8, 2.1}},  {60, {0.7, 2.1}},   {110, {0.7, 2.0}},
      {149, {0.7, 2.0}}, {160, {0.9, 2.1}},  {260, {0.6, 2.1}},
      {299, {0.6, 2.1}}, {310, {0.6, 1.95}}, {399, {0.6, 1.95}}};
  for (const auto& [k, refs] : want) {
    EXPECT_NEAR(run.At("theta_ref", k), refs.first, 1e-12) << "sample " << k;
    EXPECT_NEAR(run.At("n_ref", k), refs.second, 1e-12) << "sample " << k;
  }
}

TEST(ShipPropulsion, SeparateModeRateLimitsTheShaftSpeedReference) {
  const Trace run = Simulate(Separate(200, "shaft_speed = 100:1.9\n"));
  // 0.05 rev/s per s: 0.2 rev/s takes 4 s. Each logged sample is at most one 0.1 s tick off.
  for (std::size_t k = 0; k <= 4; ++k) {
    EXPECT_NEAR(run.At("n_ref", 100 + k), 2.1 - 0.05 * static_cast<double>(k), 0.0051)
        << "sample " << 100 + k;
  }
  EXPECT_NEAR(run.At("n_ref", 105), 1.9, 1e-12);
  EXPECT_NEAR(run.At("n_ref", 99), 2.1, 1e-12);
}

TEST(ShipPropulsion, CombinatorModeRateLimitsTheShaftSpeedReference) {
  // Lever 0.3 -> 1.0: n_ref from 1.6 to 2.5 rev/s in 18 s.
  const Trace run = Simulate(Combinator(0.3, 200, "lever = 50:1.0\n"));
  EXPECT_NEAR(run.At("n_ref", 49), 1.6, 1e-12);
  for (std::size_t k = 0; k <= 18; k += 3) {
    EXPECT_NEAR(run.At("n_ref", 50 + k), 1.6 + 0.05 * static_cast<double>(k), 0.0051)
        << "sample " << 50 + k;
  }
  EXPECT_NEAR(run.At("n_ref", 70), 2.5, 1e-12);
  EXPECT_NEAR(run.At("theta_ref", 50), 1.0, 1e-12);  // the pitch reference is not rate limited
}

TEST(ShipPropulsion, SeparateModeHasNoLeverChannel) {
  TempDir dir;
  const auto plant = MakeShip(dir, Separate(10));
  for (const auto& out : plant->outputs()) EXPECT_NE(out.name, "lever");
}

// ---- Accuracy of the integration. ----

// examples/ship, found from this file or from the working directory.
std::filesystem::path ExamplesDir() {
  const std::filesystem::path candidates[] = {
      std::filesystem::path(__FILE__).parent_path() / ".." / ".." / "examples" / "ship",
      std::filesystem::current_path() / "examples" / "ship",
      std::filesystem::current_path() / ".." / ".." / "examples" / "ship"};
  for (const auto& dir : candidates) {
    if (std::filesystem::exists(dir / "paper_test.ini")) return dir;
  }
  ADD_FAILURE() << "examples/ship/paper_test.ini not found";
  return candidates[0];
}

// The paper's test run, noise off, with `substeps` RK4 steps per tick (0: the default).
Trace PaperTest(int substeps) {
  const std::string key = substeps > 0 ? "substeps = " + std::to_string(substeps) + "\n" : "";
  const auto plant = MakeStage<Plant>(
      "[plant]\nplugin = ship_propulsion\nscenario = paper_test.ini\nnoise = false\n" + key,
      "plant", ExamplesDir());
  return Record(*plant);
}

const Trace& Reference() {
  static const Trace reference = PaperTest(100);  // 1 ms RK4
  return reference;
}

// max |a - b| / max |b| over the run, the largest over the channels compared.
double LargestRelativeError(const Trace& run, const Trace& reference, std::string* worst) {
  double largest = 0.0;
  for (const char* channel : {"theta", "n", "Q_eng", "U", "Y"}) {
    const std::vector<double> a = run.Column(channel), b = reference.Column(channel);
    double diff = 0.0, scale = 0.0;
    for (std::size_t k = 0; k < b.size(); ++k) {
      diff = std::max(diff, std::abs(a[k] - b[k]));
      scale = std::max(scale, std::abs(b[k]));
    }
    const double relative = diff / scale;
    if (relative > largest) {
      largest = relative;
      if (worst != nullptr) *worst = channel;
    }
  }
  return largest;
}

TEST(ShipPropulsion, DefaultSubstepsStayWithin1e4OfA1msReference) {
  const Trace run = PaperTest(0);
  const Trace& reference = Reference();
  ASSERT_EQ(run.size(), 6900u);
  ASSERT_EQ(reference.size(), 6900u);
  for (const char* channel : {"theta", "n", "Q_eng", "U", "Y"}) {
    const std::vector<double> a = run.Column(channel), b = reference.Column(channel);
    double diff = 0.0, scale = 0.0;
    for (std::size_t k = 0; k < b.size(); ++k) {
      diff = std::max(diff, std::abs(a[k] - b[k]));
      scale = std::max(scale, std::abs(b[k]));
    }
    EXPECT_LE(diff, 1e-4 * scale) << channel << ": relative error " << diff / scale;
  }
}

TEST(ShipPropulsion, MoreSubstepsComeCloserToTheReference) {
  const Trace& reference = Reference();
  std::map<int, double> error;
  for (const int substeps : {1, 2, 5}) {
    std::string worst;
    error[substeps] = LargestRelativeError(PaperTest(substeps), reference, &worst);
    std::cout << "[ ship ] substeps = " << substeps << ": largest relative error "
              << error[substeps] << " (" << worst << ") against substeps = 100\n";
    RecordProperty("relative_error_substeps_" + std::to_string(substeps),
                   std::to_string(error[substeps]));
  }
  EXPECT_LT(error[5], error[1]);
  EXPECT_LE(error[1], 1e-4);
}

// ---- Seeds and noise. ----

std::string RandomLeverScenario() {
  return "duration = 3000\ninitial_lever = 0.7\nlever = random\nlever_levels = 0.35 1.0\n"
         "lever_dwell = 300 900\nfault = shaft_speed_high 1000 200\n";
}

TEST(ShipPropulsion, SameSeedGivesByteIdenticalCsv) {
  TempDir dir;
  const std::string params = "noise = true\nt_ext_sigma = 18000\n";
  const auto first = MakeShip(dir, RandomLeverScenario(), params);
  const auto second = MakeShip(dir, RandomLeverScenario(), params);
  EXPECT_EQ(SimulateToCsv(*first, dir / "a.csv", false, 7, {}), 3000);
  EXPECT_EQ(SimulateToCsv(*second, dir / "b.csv", false, 7, {}), 3000);
  EXPECT_EQ(SimulateToCsv(*first, dir / "c.csv", false, 7, {}), 3000);  // restarted
  const std::string a = ReadText(dir / "a.csv");
  EXPECT_GT(a.size(), 100000u);
  EXPECT_EQ(a, ReadText(dir / "b.csv"));
  EXPECT_EQ(a, ReadText(dir / "c.csv"));
}

TEST(ShipPropulsion, DifferentSeedsGiveDifferentNoise) {
  const Trace a = Simulate(Combinator(0.7, 100), "noise = true\n", 1);
  const Trace b = Simulate(Combinator(0.7, 100), "noise = true\n", 2);
  for (const char* channel : {"theta_m", "n_m", "U_m", "Y_m"}) {
    EXPECT_NE(a.Column(channel), b.Column(channel)) << channel;
  }
}

TEST(ShipPropulsion, DifferentSeedsGiveDifferentRandomStaircases) {
  const Trace a = Simulate(RandomLeverScenario(), "noise = false\n", 1);
  const Trace b = Simulate(RandomLeverScenario(), "noise = false\n", 2);
  EXPECT_NE(a.Column("lever"), b.Column("lever"));
}

TEST(ShipPropulsion, ScenarioSeedChangesTheRandomStaircase) {
  const Trace a = Simulate("seed = 1\n" + RandomLeverScenario(), "noise = false\n", 1);
  const Trace b = Simulate("seed = 2\n" + RandomLeverScenario(), "noise = false\n", 1);
  const Trace c = Simulate("seed = 1\n" + RandomLeverScenario(), "noise = false\n", 1);
  EXPECT_NE(a.Column("lever"), b.Column("lever"));
  EXPECT_EQ(a.Column("lever"), c.Column("lever"));
}

TEST(ShipPropulsion, RandomLeverStaysWithinItsLevelsAndDwells) {
  const Trace run = Simulate(RandomLeverScenario() + "", "noise = false\n", 3);
  const std::vector<double> lever = run.Column("lever");
  std::vector<std::size_t> changes;
  for (std::size_t k = 0; k < lever.size(); ++k) {
    EXPECT_GE(lever[k], 0.35);
    EXPECT_LE(lever[k], 1.0);
    if (k > 0 && lever[k] != lever[k - 1]) changes.push_back(k);
  }
  ASSERT_GE(changes.size(), 2u);  // 3000 s of 300 to 900 s dwells
  for (std::size_t i = 1; i < changes.size(); ++i) {
    const auto dwell = static_cast<double>(changes[i] - changes[i - 1]);
    EXPECT_GE(dwell, 300.0 - 1.0);
    EXPECT_LE(dwell, 900.0 + 1.0);
  }
}

TEST(ShipPropulsion, NoiseOffMeasuredChannelsEqualTheTruth) {
  const Trace run =
      Simulate(Combinator(0.5, 1500, "lever = 100:0.9, 600:0.4, 1100:1.0\n"), "noise = false\n");
  for (std::size_t k = 0; k < run.size(); ++k) {
    ASSERT_EQ(run.At("theta_m", k), run.At("theta", k)) << "sample " << k;
    ASSERT_EQ(run.At("n_m", k), run.At("n", k)) << "sample " << k;
    ASSERT_EQ(run.At("U_m", k), run.At("U", k)) << "sample " << k;
    ASSERT_EQ(run.At("Y_m", k), run.At("Y", k)) << "sample " << k;
  }
}

const char* const kSigmas =
    "sigma_theta = 0.004\nsigma_n = 0.02\nsigma_u = 0.07\nsigma_y = 0.003\n";

TEST(ShipPropulsion, MeasuredChannelsDeclareTheirNoise) {
  TempDir dir;
  const auto plant = MakeShip(dir, Combinator(0.7, 10), std::string("noise = true\n") + kSigmas);
  const std::map<std::string, double> sigma = {
      {"theta_m", 0.004}, {"n_m", 0.02}, {"U_m", 0.07}, {"Y_m", 0.003}};
  int measured = 0;
  for (const auto& out : plant->outputs()) {
    if (out.kind != ChannelKind::kMeasured) continue;
    ++measured;
    ASSERT_TRUE(sigma.contains(out.name)) << out.name;
    EXPECT_EQ(out.noise_std, sigma.at(out.name)) << out.name;
  }
  EXPECT_EQ(measured, 4);
}

TEST(ShipPropulsion, NoiseOffDeclaresNoNoise) {
  TempDir dir;
  const auto plant = MakeShip(dir, Combinator(0.7, 10), std::string("noise = false\n") + kSigmas);
  for (const auto& out : plant->outputs()) EXPECT_EQ(out.noise_std, 0.0) << out.name;
}

TEST(ShipPropulsion, NoiseHasTheDeclaredStandardDeviation) {
  const Trace run = Simulate(Combinator(0.7, 20000), std::string("noise = true\n") + kSigmas, 9);
  const std::map<std::string, std::pair<std::string, double>> channels = {
      {"theta_m", {"theta", 0.004}},
      {"n_m", {"n", 0.02}},
      {"U_m", {"U", 0.07}},
      {"Y_m", {"Y", 0.003}}};
  for (const auto& [measured, truth] : channels) {
    const std::vector<double> m = run.Column(measured), x = run.Column(truth.first);
    double sum = 0.0, squares = 0.0;
    for (std::size_t k = 0; k < m.size(); ++k) sum += m[k] - x[k];
    const double mean = sum / static_cast<double>(m.size());
    for (std::size_t k = 0; k < m.size(); ++k)
      squares += (m[k] - x[k] - mean) * (m[k] - x[k] - mean);
    const double std = std::sqrt(squares / static_cast<double>(m.size() - 1));
    EXPECT_NEAR(std, truth.second, 0.03 * truth.second) << measured;
    EXPECT_NEAR(mean, 0.0, 5.0 * truth.second / std::sqrt(static_cast<double>(m.size())))
        << measured;
  }
}

TEST(ShipPropulsion, NoiseIsGaussian) {
  // The noise of the four channels, each divided by its sigma: 80000 draws of N(0, 1).
  const Trace run = Simulate(Combinator(0.7, 20000), std::string("noise = true\n") + kSigmas, 4);
  const std::vector<std::pair<std::string, std::pair<std::string, double>>> channels = {
      {"theta_m", {"theta", 0.004}},
      {"n_m", {"n", 0.02}},
      {"U_m", {"U", 0.07}},
      {"Y_m", {"Y", 0.003}}};
  std::vector<double> z;
  for (const auto& [measured, truth] : channels) {
    const std::vector<double> m = run.Column(measured), x = run.Column(truth.first);
    for (std::size_t k = 0; k < m.size(); ++k) z.push_back((m[k] - x[k]) / truth.second);
  }
  const auto share = [&](double lo, double hi) {
    const auto count =
        std::count_if(z.begin(), z.end(), [&](double v) { return v >= lo && v < hi; });
    return static_cast<double>(count) / static_cast<double>(z.size());
  };
  // Normal probabilities Phi(b) - Phi(a); tolerances about 5 binomial standard deviations.
  const auto phi = [](double v) { return 0.5 * std::erfc(-v / std::sqrt(2.0)); };
  const double n = static_cast<double>(z.size());
  const double edges[] = {-1e9, -3.0, -2.0, -1.0, -0.5, 0.0, 0.5, 1.0, 2.0, 3.0, 1e9};
  for (std::size_t i = 0; i + 1 < std::size(edges); ++i) {
    const double p = phi(edges[i + 1]) - phi(edges[i]);
    EXPECT_NEAR(share(edges[i], edges[i + 1]), p, 5.0 * std::sqrt(p * (1.0 - p) / n))
        << "[" << edges[i] << ", " << edges[i + 1] << ")";
  }
  // The tails beyond the ziggurat's 3.44 are drawn too: P(|z| > 3.6) = 3.2e-4, about 25 here.
  EXPECT_GT(share(-1e9, -3.6) + share(3.6, 1e9), 5.0 / n);
}

TEST(ShipPropulsion, ExternalForceMovesTheShip) {
  const Trace calm = Simulate(Combinator(0.7, 2000), "noise = false\n");
  const Trace sea = Simulate(Combinator(0.7, 2000), "noise = false\nt_ext_sigma = 18000\n");
  double calm_spread = 0.0, sea_spread = 0.0;
  for (std::size_t k = 0; k < calm.size(); ++k) {
    calm_spread = std::max(calm_spread, std::abs(calm.At("U", k) - calm.At("U", 0)));
    sea_spread = std::max(sea_spread, std::abs(sea.At("U", k) - sea.At("U", 0)));
  }
  EXPECT_LT(calm_spread, 1e-6);
  EXPECT_GT(sea_spread, 1e-2);
}

// ---- Channels, sampling and configuration. ----

TEST(ShipPropulsion, OutputsDeclareTheirKinds) {
  TempDir dir;
  const auto plant = MakeShip(
      dir, Combinator(0.7, 10,
                      "fault = pitch_leak 1 2\nfault = engine_gain 3 1\nfault = pitch_leak 5 1\n"));
  const std::vector<std::pair<std::string, ChannelKind>> expected = {
      {"theta_m", ChannelKind::kMeasured},
      {"n_m", ChannelKind::kMeasured},
      {"U_m", ChannelKind::kMeasured},
      {"Y_m", ChannelKind::kMeasured},
      {"lever", ChannelKind::kReference},
      {"theta_ref", ChannelKind::kReference},
      {"n_ref", ChannelKind::kReference},
      {"theta", ChannelKind::kTruth},
      {"n", ChannelKind::kTruth},
      {"Q_eng", ChannelKind::kTruth},
      {"Q_prop", ChannelKind::kTruth},
      {"T_prop", ChannelKind::kTruth},
      {"U", ChannelKind::kTruth},
      {"Y", ChannelKind::kTruth},
      {"fault_pitch_leak", ChannelKind::kFaultFlag},
      {"fault_engine_gain", ChannelKind::kFaultFlag}};
  ASSERT_EQ(plant->outputs().size(), expected.size());
  for (std::size_t i = 0; i < expected.size(); ++i) {
    EXPECT_EQ(plant->outputs()[i].name, expected[i].first);
    EXPECT_EQ(plant->outputs()[i].kind, expected[i].second) << expected[i].first;
  }
}

TEST(ShipPropulsion, RepeatedFaultRaisesItsOneFlagEachTime) {
  const Trace run = Simulate(
      Combinator(0.7, 40, "fault = pitch_sensor 5 5 0.01\nfault = pitch_sensor 20 3 0.01\n"));
  for (std::size_t k = 0; k < run.size(); ++k) {
    const bool active = (k >= 5 && k < 10) || (k >= 20 && k < 23);
    ASSERT_EQ(run.At("fault_pitch_sensor", k), active ? 1.0 : 0.0) << "sample " << k;
  }
}

TEST(ShipPropulsion, LogsDurationOverSamplePeriodSamples) {
  TempDir dir;
  const auto plant = MakeShip(dir, "duration = 50\nsample_period = 0.5\ninitial_lever = 0.6\n");
  EXPECT_EQ(plant->plant_sample_period(), 0.5);
  EXPECT_EQ(plant->expected_samples(), 100);
  plant->Start(1);
  std::vector<double> row(plant->outputs().size());
  int samples = 0;
  while (plant->Step(row)) ++samples;
  EXPECT_EQ(samples, 100);
  EXPECT_FALSE(plant->Step(row));
}

TEST(ShipPropulsion, SamplePeriodNotAMultipleOfTheControllerPeriodIsRefused) {
  TempDir dir;
  const std::string error = ConfigErrorOf(
      [&] { MakeShip(dir, "duration = 50\nsample_period = 0.25\ninitial_lever = 0.6\n"); });
  EXPECT_THAT(error, HasSubstr("s.ini"));
  EXPECT_THAT(error,
              HasSubstr("sample_period 0.25 s is not a multiple of the controller period 0.1 s"));
}

TEST(ShipPropulsion, MoreControllerTicksPerSampleThanTheLimitAreRefused) {
  TempDir dir;
  const std::string error = ConfigErrorOf([&] {
    MakeShip(dir, "duration = 2e6\nsample_period = 1e6\ninitial_lever = 0.6\n",
             "controller_period = 1e-6\n");
  });
  EXPECT_EQ(error, (dir / "s.ini").string() +
                       ": sample_period 1e+06 s is 1e+12 controller periods of 1e-06 s, more than "
                       "the 1000000 a sample may have.");
}

TEST(ShipPropulsion, AScenarioFileLargerThanItsLimitIsRefused) {
  TempDir dir;
  std::string big = "duration = 50\ninitial_lever = 0.6\n";
  while (big.size() <= ship::kMaxScenarioBytes) big += "# " + std::string(1000, 'x') + "\n";
  EXPECT_THAT(ErrorOf([&] { MakeShip(dir, big); }),
              HasSubstr("'" + (dir / "s.ini").string() +
                        "' is larger than 16 MiB, the most fdi reads of such a file."));
}

TEST(ShipPropulsion, ScenarioErrorsNameTheScenarioFileAndLine) {
  TempDir dir;
  const std::string error = ConfigErrorOf(
      [&] { MakeShip(dir, "duration = 50\ninitial_lever = 0.6\nlever_step = 1:0.5\n"); });
  EXPECT_THAT(error, HasSubstr("s.ini:3"));
  EXPECT_THAT(error, HasSubstr("unknown scenario key 'lever_step'"));
}

TEST(ShipPropulsion, ReadsTheScenarioSectionOfAChainConfig) {
  TempDir dir;
  const std::string chain =
      "[plant]\nplugin = ship_propulsion\nscenario = chain.ini\nnoise = false\n"
      "[scenario]\nduration = 30\ninitial_lever = 0.6\nfault = engine_gain 10 5\n";
  WriteText(dir / "chain.ini", chain);
  const auto plant = MakeStage<Plant>(chain, "plant", dir.path());
  const Trace run = Record(*plant);
  EXPECT_EQ(run.size(), 30u);
  EXPECT_EQ(run.At("fault_engine_gain", 12), 1.0);
}

TEST(ShipPropulsion, InitialPitchOutsideItsLimitsIsRefused) {
  TempDir dir;
  const std::string error = ConfigErrorOf([&] {
    MakeShip(dir, "duration = 50\nmode = separate\ninitial_pitch = 1.3\ninitial_shaft_speed = 2\n");
  });
  EXPECT_THAT(error, HasSubstr("the initial pitch 1.3 is outside [theta_min, theta_max]"));
}

TEST(ShipPropulsion, ThetaLimitsInTheWrongOrderAreRefused) {
  TempDir dir;
  const std::string error = ConfigErrorOf(
      [&] { MakeShip(dir, Combinator(0.5, 10), "theta_min = 1.0\ntheta_max = 0.5\n"); });
  EXPECT_THAT(error, HasSubstr("theta_min must be below theta_max"));
}

// The default table with every coefficient a doubled, as a CSV.
std::string DoubledThrustTable() {
  const ship::PropellerTable table = ship::PropellerTable::Default();
  std::string csv = "theta,a,b,c,d\n";
  for (const auto& r : table.rows()) {
    csv += parse::Format(r.theta) + "," + parse::Format(2.0 * r.a) + "," + parse::Format(r.b) +
           "," + parse::Format(r.c) + "," + parse::Format(r.d) + "\n";
  }
  return csv;
}

TEST(ShipPropulsion, PropellerTableFileReplacesTheDefault) {
  TempDir dir;
  WriteText(dir / "table.csv", DoubledThrustTable());
  const auto plant =
      MakeShip(dir, Combinator(1.0, 10), "noise = false\npropeller_table = table.csv\n");
  const Trace run = Record(*plant);
  // theta = 1, n = 2.5 with a = 2 * 0.4740: k_R U^2 = 0.85 (rho D^4 a n^2 + rho D^3 b n 0.8 U).
  const double n = 2.5, a = 2.0 * 0.4740, b = -0.4220;
  const double qa = 1.372e4, qb = -0.85 * 1025.0 * 125.0 * b * n * 0.8,
               qc = -0.85 * 1025.0 * 625.0 * a * n * n;
  const double u = (-qb + std::sqrt(qb * qb - 4.0 * qa * qc)) / (2.0 * qa);
  EXPECT_NEAR(run.At("U", 5), u, 1e-9 * u);
  EXPECT_GT(run.At("U", 5), 9.0);  // faster than the 8 m/s of the default table
}

TEST(ShipPropulsion, PropellerTableFileWithBadRowsIsRefused) {
  TempDir dir;
  WriteText(dir / "table.csv",
            "theta,a,b,c,d\n0,0,-0.3,0.004,-0.01\n0.5,0.2,-0.35,0.02,-0.02\n"
            "0.4,0.3,-0.37,0.03,-0.03\n");
  const std::string error =
      ErrorOf([&] { MakeShip(dir, Combinator(0.7, 10), "propeller_table = table.csv\n"); });
  EXPECT_THAT(error, HasSubstr("table.csv"));
  EXPECT_THAT(error, HasSubstr("theta must increase from row to row (row 3)"));
}

// ---- Faults drawn per run: ranges, signs and faults_per_run. ----

// One fault per run out of four lines with ranges (those of examples/bench/ship_random.ini).
const char* const kMonteCarloFaults =
    "faults_per_run = 1\n"
    "fault = engine_gain 800..2800 300..600 -0.30..-0.10\n"
    "fault = shaft_speed_high 800..2800 300..600 0.1..0.3\n"
    "fault = shaft_speed_low 800..2800 300..600 -0.3..-0.1\n"
    "fault = pitch_sensor 800..2800 300..600 0.05..0.15 sign=random\n";

std::string MonteCarlo() {
  return Combinator(0.7, 3600,
                    "lever = random\nlever_levels = 0.4 0.95\nlever_dwell = 200 600\n" +
                        std::string(kMonteCarloFaults));
}

// The faults the scenario text draws for a run seed, as the parser gives them.
std::vector<ship::FaultSpec> FaultsOfRun(const std::string& scenario, std::uint64_t seed) {
  return ship::ParseScenario(scenario, "s.ini").FaultsOfRun(seed);
}

std::vector<std::string> FlagNames(const Plant& plant) {
  std::vector<std::string> names;
  for (const auto& out : plant.outputs()) {
    if (out.kind == ChannelKind::kFaultFlag) names.push_back(out.name);
  }
  return names;
}

TEST(ShipPropulsion, DeclaresOneFlagPerFaultNameWhetherARunDrawsItOrNot) {
  TempDir dir;
  const auto plant = MakeShip(
      dir, Combinator(0.7, 100,
                      "faults_per_run = 1\nfault = engine_gain 10..20 5\n"
                      "fault = pitch_sensor 30..40 5 0.1 sign=random\nfault = pitch_sensor 50 5\n"
                      "fault = shaft_speed_high 60 5..10 0.1..0.2\n"));
  const std::vector<std::string> expected = {"fault_engine_gain", "fault_pitch_sensor",
                                             "fault_shaft_speed_high"};
  EXPECT_EQ(FlagNames(*plant), expected);
  // A run draws one line, and the channels stay those of the file.
  const std::size_t channels = plant->outputs().size();
  for (const std::uint64_t seed : {1ull, 2ull, 3ull, 4ull}) {
    const Trace run = Record(*plant, seed);
    EXPECT_EQ(run.names.size(), channels);
    EXPECT_EQ(FlagNames(*plant), expected);
  }
}

TEST(ShipPropulsion, OnlyTheDrawnFaultRaisesItsFlagAndExactlyOverItsInterval) {
  TempDir dir;
  const std::string scenario = MonteCarlo();
  const auto plant = MakeShip(dir, scenario);
  const std::vector<std::string> flags = {"fault_engine_gain", "fault_shaft_speed_high",
                                          "fault_shaft_speed_low", "fault_pitch_sensor"};
  ASSERT_EQ(FlagNames(*plant), flags);
  std::map<std::string, int> drawn;
  for (std::uint64_t seed = 1; seed <= 40; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const std::vector<ship::FaultSpec> faults = FaultsOfRun(scenario, seed);
    ASSERT_EQ(faults.size(), 1u);
    const ship::FaultSpec& f = faults[0];
    ++drawn[f.name];
    const Trace run = Record(*plant, seed);
    ASSERT_EQ(run.size(), 3600u);
    for (const std::string& flag : flags) {
      const bool is_drawn = flag == "fault_" + f.name;
      int raised = 0, first = -1;
      for (std::size_t k = 0; k < run.size(); ++k) {
        const double t = static_cast<double>(k);
        const bool active = is_drawn && t >= f.start && t < f.start + f.duration;
        ASSERT_EQ(run.At(flag, k), active ? 1.0 : 0.0) << flag << " at sample " << k;
        if (active && first < 0) first = static_cast<int>(k);
        raised += active ? 1 : 0;
      }
      if (!is_drawn) continue;
      // Apart from the parser's draw: the interval lies in the ranges of the file (onset in
      // 800..2800 s, 300..600 s long, at 1 s samples).
      EXPECT_GE(first, 800);
      EXPECT_LE(first, 2800);
      EXPECT_GE(raised, 300);
      EXPECT_LE(raised, 601);
    }
  }
  // 40 runs of 4 lines alike: each line drawn (P(a line never is) = 4 * 0.75^40 = 4e-5).
  EXPECT_EQ(drawn.size(), 4u);
}

TEST(ShipPropulsion, DrawnSizesAreTheOffsetsTheSensorsRead) {
  // Noise off: theta_m - theta and n_m - n are the drawn sizes while the faults are active.
  const std::string scenario =
      Combinator(0.7, 400,
                 "fault = pitch_sensor 100..200 50..80 0.05..0.15 sign=random\n"
                 "fault = shaft_speed_high 50..300 20..30 0.1..0.3\n");
  TempDir dir;
  const auto plant = MakeShip(dir, scenario);
  int positive = 0, negative = 0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const std::vector<ship::FaultSpec> faults = FaultsOfRun(scenario, seed);
    ASSERT_EQ(faults.size(), 2u);
    const ship::FaultSpec &pitch = faults[0], &shaft = faults[1];
    EXPECT_GE(std::abs(pitch.size), 0.05);
    EXPECT_LE(std::abs(pitch.size), 0.15);
    (pitch.size > 0.0 ? positive : negative) += 1;
    const Trace run = Record(*plant, seed);
    for (std::size_t k = 0; k < run.size(); ++k) {
      const double t = static_cast<double>(k);
      const bool pitch_on = t >= pitch.start && t < pitch.start + pitch.duration;
      const bool shaft_on = t >= shaft.start && t < shaft.start + shaft.duration;
      ASSERT_NEAR(run.At("theta_m", k) - run.At("theta", k), pitch_on ? pitch.size : 0.0, 1e-12)
          << "sample " << k;
      ASSERT_NEAR(run.At("n_m", k) - run.At("n", k), shaft_on ? shaft.size : 0.0, 1e-12)
          << "sample " << k;
    }
  }
  // Both signs among 20 runs (P(not) = 2 / 2^20).
  EXPECT_GT(positive, 0);
  EXPECT_GT(negative, 0);
}

TEST(ShipPropulsion, FaultDrawsDoNotDependOnTheNoise) {
  // The same seed with and without noise and sea force: the same fault and the same staircase.
  TempDir dir;
  const auto quiet = MakeShip(dir, MonteCarlo(), "noise = false\n");
  const auto noisy = MakeShip(dir, MonteCarlo(), "noise = true\nt_ext_sigma = 18000\n");
  for (std::uint64_t seed = 1; seed <= 8; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const Trace a = Record(*quiet, seed), b = Record(*noisy, seed);
    for (const std::string& flag : FlagNames(*quiet)) EXPECT_EQ(a.Column(flag), b.Column(flag));
    EXPECT_EQ(a.Column("lever"), b.Column("lever"));
  }
}

TEST(ShipPropulsion, FaultDrawsLeaveTheNoiseAndTheStaircaseAlone) {
  // The Monte-Carlo scenario against the same one without its fault lines, noise on: the same
  // staircase, every channel the same until the drawn fault starts, and the same noise after.
  const std::string faulty = MonteCarlo();
  const std::string clean =
      Combinator(0.7, 3600, "lever = random\nlever_levels = 0.4 0.95\nlever_dwell = 200 600\n");
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const ship::FaultSpec f = FaultsOfRun(faulty, seed).at(0);
    const Trace a = Simulate(faulty, "noise = true\n", seed);
    const Trace b = Simulate(clean, "noise = true\n", seed);
    ASSERT_EQ(a.size(), b.size());
    EXPECT_EQ(a.Column("lever"), b.Column("lever"));
    for (std::size_t k = 0; k < a.size(); ++k) {
      for (const std::string& channel : b.names) {
        if (static_cast<double>(k) < f.start) {
          ASSERT_EQ(a.At(channel, k), b.At(channel, k)) << channel << " at sample " << k;
        }
      }
      // U_m - U is the noise alone (no fault acts on U_m).
      ASSERT_NEAR(a.At("U_m", k) - a.At("U", k), b.At("U_m", k) - b.At("U", k), 1e-12)
          << "sample " << k;
    }
  }
}

TEST(ShipPropulsion, FaultDrawsAreUncorrelatedWithTheStaircase) {
  // Each run's first lever change (the first dwell, 200..600 s) and its fault's onset (0..900 s),
  // both read off the plant's channels: drawn from generators of their own, so over n runs their
  // correlation is about N(0, 1 / n); within 5 of its standard deviations of 0.
  TempDir dir;
  const auto plant =
      MakeShip(dir, Combinator(0.7, 1000,
                               "lever = random\nlever_levels = 0.4 0.95\nlever_dwell = 200 600\n"
                               "fault = engine_gain 0..900 10\n"));
  std::vector<double> change, onset;
  for (std::uint64_t seed = 1; seed <= 300; ++seed) {
    const Trace run = Record(*plant, seed);
    const std::vector<double> lever = run.Column("lever"), flag = run.Column("fault_engine_gain");
    const auto first_change =
        std::find_if(lever.begin() + 1, lever.end(), [&](double v) { return v != lever.front(); });
    const auto first_on = std::find(flag.begin(), flag.end(), 1.0);
    ASSERT_NE(first_change, lever.end()) << "seed " << seed;
    ASSERT_NE(first_on, flag.end()) << "seed " << seed;
    change.push_back(static_cast<double>(first_change - lever.begin()));
    onset.push_back(static_cast<double>(first_on - flag.begin()));
  }
  const ::fdi::test::MeanStd a = ::fdi::test::TwoPass(change), b = ::fdi::test::TwoPass(onset);
  double covariance = 0.0;
  for (std::size_t i = 0; i < change.size(); ++i) {
    covariance += (change[i] - a.mean) * (onset[i] - b.mean);
  }
  const double n = static_cast<double>(change.size());
  const double correlation = covariance / (n - 1.0) / (a.std * b.std);
  EXPECT_NEAR(correlation, 0.0, 5.0 / std::sqrt(n));
}

TEST(ShipPropulsion, SameSeedRepeatsTheDrawnFaultAndAnotherSeedDrawsAnother) {
  TempDir dir;
  const auto first = MakeShip(dir, MonteCarlo(), "noise = true\n");
  const auto second = MakeShip(dir, MonteCarlo(), "noise = true\n");
  const Trace a = Record(*first, 5);
  const Trace again = Record(*first, 5);  // restarted
  const Trace other_plant = Record(*second, 5);
  EXPECT_EQ(a.rows, again.rows);
  EXPECT_EQ(a.rows, other_plant.rows);
  const Trace b = Record(*first, 6);
  bool flags_differ = false;
  for (const std::string& flag : FlagNames(*first))
    flags_differ |= a.Column(flag) != b.Column(flag);
  EXPECT_TRUE(flags_differ);
}

}  // namespace
}  // namespace fdi
