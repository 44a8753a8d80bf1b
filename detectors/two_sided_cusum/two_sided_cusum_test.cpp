// Tests of two_sided_cusum: the recursion against a hand-written reference, detection delays
// computed by hand, restart, calibration against a two-pass mean and standard deviation, and the
// config checks.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <random>
#include <string>
#include <vector>

#include "detector_test_support.hpp"

namespace fdi {
namespace {

using ::fdi::test::Calibrate;
using ::fdi::test::DetectorUnderTest;
using ::fdi::test::FirstAlarmAfterStep;
using ::fdi::test::Gaussian;
using ::fdi::test::MeanStd;
using ::testing::HasSubstr;

const DetectorUnderTest kCusum{"two_sided_cusum", "detector.c"};

Instance<ChangeDetector> MakeCusum(const std::string& keys) {
  return kCusum.Make(keys);
}

struct Out {
  bool active;
  double flag;  // out[0], written by the base
  double g_pos;
  double g_neg;
  double direction;
};

Out Update(ChangeDetector& d, double x) {
  const ::fdi::test::DetectorStep s = ::fdi::test::UpdateOne(d, x);
  return {s.active, s.out[0], s.out[1], s.out[2], s.out[3]};
}

// Page's two-sided CUSUM as in Basseville and Nikiforov (1993), sect. 2.2.
struct ReferenceCusum {
  double mu0, nu, h;
  double gp = 0.0, gn = 0.0;
  bool Step(double x) {
    gp = std::max(0.0, gp + (x - mu0) - nu);
    gn = std::max(0.0, gn - (x - mu0) - nu);
    return gp > h || gn > h;
  }
};

TEST(TwoSidedCusum, DeclaresActiveAndBothSums) {
  const auto d = MakeCusum("target = 0\n");
  ASSERT_EQ(d->outputs().size(), 4u);
  EXPECT_EQ(d->outputs()[0].name, "detector.c.active");
  EXPECT_EQ(d->outputs()[1].name, "detector.c.g_pos");
  EXPECT_EQ(d->outputs()[2].name, "detector.c.g_neg");
  EXPECT_EQ(d->outputs()[3].name, "detector.c.direction");
  ASSERT_EQ(d->inputs().size(), 1u);
  EXPECT_EQ(d->inputs()[0], (ChannelRef{"r", 0}));
}

TEST(TwoSidedCusum, RecursionMatchesReference) {
  const auto d = MakeCusum("target = 0.3\ndrift = 0.25\nthreshold = 3\n");
  EXPECT_FALSE(d->needs_calibration());
  d->Prepare(0.01);
  ReferenceCusum ref{0.3, 0.25, 3.0};
  std::mt19937_64 rng(21);
  std::normal_distribution<double> noise(0.0, 1.0);
  int alarms = 0;
  for (int k = 0; k < 20000; ++k) {
    // In-control stretches with shifted ones, so both sums rise and fall.
    const double shift = (k / 1000) % 3 == 1 ? 0.8 : ((k / 1000) % 3 == 2 ? -0.6 : 0.0);
    const double x = 0.3 + shift + noise(rng);
    const bool expected = ref.Step(x);
    const Out o = Update(*d, x);
    ASSERT_NEAR(o.g_pos, ref.gp, 1e-12) << "sample " << k;
    ASSERT_NEAR(o.g_neg, ref.gn, 1e-12) << "sample " << k;
    ASSERT_EQ(o.active, expected) << "sample " << k;
    ASSERT_EQ(o.flag, expected ? 1.0 : 0.0);
    // Up when g+ crossed h, down when g- did; 0 while inactive.
    ASSERT_EQ(o.direction, !expected ? 0.0 : ref.gp > ref.h ? 1.0 : -1.0) << "sample " << k;
    alarms += expected ? 1 : 0;
  }
  EXPECT_GT(alarms, 0);
}

TEST(TwoSidedCusum, DirectionTellsTheWayOfTheChange) {
  EXPECT_EQ(::fdi::test::DirectionAfterStep(*MakeCusum("target = 0\n"), 0.0, 2.0), 1.0);
  EXPECT_EQ(::fdi::test::DirectionAfterStep(*MakeCusum("target = 0\n"), 0.0, -2.0), -1.0);
}

TEST(TwoSidedCusum, RecursionWithRestartMatchesReference) {
  const auto d = MakeCusum("target = -1\ndrift = 0.1\nthreshold = 2\nrestart = true\n");
  ReferenceCusum ref{-1.0, 0.1, 2.0};
  std::mt19937_64 rng(22);
  std::normal_distribution<double> noise(-1.0, 0.5);
  int alarms = 0;
  for (int k = 0; k < 20000; ++k) {
    const double x = noise(rng);
    const bool expected = ref.Step(x);
    const Out o = Update(*d, x);
    // The reported sums are those that decided; the restart applies to the next sample.
    ASSERT_NEAR(o.g_pos, ref.gp, 1e-12) << "sample " << k;
    ASSERT_NEAR(o.g_neg, ref.gn, 1e-12) << "sample " << k;
    ASSERT_EQ(o.active, expected) << "sample " << k;
    if (expected) {
      ref.gp = 0.0;
      ref.gn = 0.0;
      ++alarms;
    }
  }
  EXPECT_GT(alarms, 0);
}

TEST(TwoSidedCusum, UpwardStepIsDetectedAfterTheComputedDelay) {
  // Each step sample adds d - nu = 1.3 - 0.5 = 0.8 to g+; g+ = 0.8 j exceeds h = 5 first at
  // j = floor(5 / 0.8) + 1 = 7.
  const auto d = MakeCusum("target = 0\ndrift = 0.5\nthreshold = 5\n");
  EXPECT_EQ(FirstAlarmAfterStep(*d, 0.0, 1.3), 7);
}

TEST(TwoSidedCusum, DownwardStepIsDetectedAfterTheComputedDelay) {
  // g- grows by 2.5 - 0.5 = 2 per sample around mu0 = 10: 2 j > 7 first at j = 4.
  const auto d = MakeCusum("target = 10\ndrift = 0.5\nthreshold = 7\n");
  EXPECT_EQ(FirstAlarmAfterStep(*d, 10.0, -2.5), 4);
}

TEST(TwoSidedCusum, SumsStayAtZeroInControl) {
  const auto d = MakeCusum("target = 2\ndrift = 0.5\n");
  for (int k = 0; k < 100; ++k) {
    const Out o = Update(*d, 2.0 + ((k % 2) != 0 ? 0.4 : -0.4));
    ASSERT_EQ(o.g_pos, 0.0);
    ASSERT_EQ(o.g_neg, 0.0);
    ASSERT_FALSE(o.active);
  }
}

TEST(TwoSidedCusum, StepSmallerThanTheDriftIsNeverDetected) {
  const auto d = MakeCusum("target = 0\ndrift = 0.5\nthreshold = 5\n");
  EXPECT_EQ(FirstAlarmAfterStep(*d, 0.0, 0.5), -1);
}

TEST(TwoSidedCusum, WithoutRestartStaysActiveOnASustainedStep) {
  const auto d = MakeCusum("target = 0\ndrift = 0.5\nthreshold = 5\n");
  ASSERT_EQ(FirstAlarmAfterStep(*d, 0.0, 1.3), 7);
  ::fdi::test::ExpectActiveOnSamples(*d, 1.3, 8, 100);
}

TEST(TwoSidedCusum, RestartGivesOneActiveSamplePerDetection) {
  // After each alarm both sums restart at 0, so a sustained step of 1.3 (0.8 per sample over
  // nu = 0.5) alarms every 7 samples, one sample each time.
  const auto d = MakeCusum("target = 0\ndrift = 0.5\nthreshold = 5\nrestart = true\n");
  ::fdi::test::ExpectOneActiveSampleEvery(*d, 1.3, 7);
}

TEST(TwoSidedCusum, ResetClearsTheSums) {
  const auto d = MakeCusum("target = 0\ndrift = 0.5\nthreshold = 100\n");
  for (int k = 0; k < 10; ++k) Update(*d, 3.5);  // g+ = 30
  d->Reset();
  const Out o = Update(*d, 1.5);
  EXPECT_EQ(o.g_pos, 1.0);  // 0 + 1.5 - 0.5, not 31
  EXPECT_EQ(o.g_neg, 0.0);
}

TEST(TwoSidedCusum, CalibrationSetsMu0AndSigmaUnits) {
  const auto d = MakeCusum("drift = 1\nthreshold = 10\nscale = sigma\n");
  ASSERT_TRUE(d->needs_calibration());
  const std::vector<double> x = Gaussian(5000, 2.0, 0.5, 23);
  Calibrate(*d, x);
  EXPECT_FALSE(d->needs_calibration());

  const nlohmann::json c = d->calibration();
  const MeanStd expected = ::fdi::test::ExpectCalibratedOnTwoPass(c, x);
  const double mean = expected.mean;
  const double sigma = expected.std;
  EXPECT_NEAR(c.at("drift").get<double>(), sigma, 1e-12);
  EXPECT_NEAR(c.at("threshold").get<double>(), 10.0 * sigma, 1e-11);

  // One sample 3 sigma above the mean: g+ = 3 sigma - 1 sigma.
  const Out o = Update(*d, mean + 3.0 * sigma);
  EXPECT_NEAR(o.g_pos, 2.0 * sigma, 1e-12);
  EXPECT_EQ(o.g_neg, 0.0);
}

TEST(TwoSidedCusum, HandComputedCalibration) {
  // 1, 3: mean 2, sample sigma sqrt(2); absolute units keep drift and threshold as given.
  const auto d = MakeCusum("drift = 0.5\nthreshold = 4\n");
  ASSERT_TRUE(d->needs_calibration());
  Calibrate(*d, {1.0, 3.0});
  const nlohmann::json c = d->calibration();
  EXPECT_EQ(c.at("mu0").get<double>(), 2.0);
  EXPECT_NEAR(c.at("sigma").get<double>(), std::sqrt(2.0), 1e-15);
  EXPECT_EQ(c.at("drift").get<double>(), 0.5);
  EXPECT_EQ(c.at("threshold").get<double>(), 4.0);
}

TEST(TwoSidedCusum, CalibrationIsEmptyUntilFinished) {
  const auto d = MakeCusum("drift = 0.5\nthreshold = 4\n");
  EXPECT_TRUE(d->calibration().is_null());
  for (const double v : {1.0, 3.0, 5.0}) d->ObserveCalibration(std::span<const double>(&v, 1));
  EXPECT_TRUE(d->needs_calibration());
  EXPECT_TRUE(d->calibration().is_null());
  d->FinishCalibration();
  EXPECT_FALSE(d->needs_calibration());
  const nlohmann::json c = d->calibration();
  EXPECT_EQ(c.at("samples").get<int>(), 3);
  EXPECT_EQ(c.at("mean").get<double>(), 3.0);
  EXPECT_EQ(c.at("mu0").get<double>(), 3.0);
  EXPECT_NEAR(c.at("sigma").get<double>(), 2.0, 1e-15);  // sqrt((4 + 0 + 4) / 2)
  // Reset clears the run state only.
  d->Reset();
  EXPECT_FALSE(d->needs_calibration());
  EXPECT_EQ(d->calibration(), c);
}

TEST(TwoSidedCusum, TargetWithSigmaScaleCalibratesSigmaOnly) {
  const auto d = MakeCusum("target = 0\ndrift = 0.5\nthreshold = 5\nscale = sigma\n");
  ASSERT_TRUE(d->needs_calibration());
  Calibrate(*d, {1.0, 3.0});  // mean 2, sigma sqrt(2)
  const nlohmann::json c = d->calibration();
  EXPECT_EQ(c.at("mu0").get<double>(), 0.0);
  EXPECT_NEAR(c.at("drift").get<double>(), 0.5 * std::sqrt(2.0), 1e-15);
  EXPECT_NEAR(c.at("threshold").get<double>(), 5.0 * std::sqrt(2.0), 1e-14);
}

TEST(TwoSidedCusum, FixedTargetInAbsoluteUnitsNeedsNoCalibration) {
  ::fdi::test::ExpectNoCalibration(kCusum, "target = 1\n");
}

TEST(TwoSidedCusum, FewerThanTwoCalibrationSamplesIsAnError) {
  ::fdi::test::ExpectFewerThanTwoCalibrationSamplesRejected(kCusum);
}

TEST(TwoSidedCusum, ResetKeepsTheCalibration) {
  const auto d = MakeCusum("drift = 0.5\nthreshold = 4\n");
  Calibrate(*d, {1.0, 3.0});  // mu0 = 2
  Update(*d, 10.0);
  d->Reset();
  EXPECT_FALSE(d->needs_calibration());
  const Out o = Update(*d, 3.0);
  EXPECT_EQ(o.g_pos, 0.5);  // 3 - 2 - 0.5
}

// The message Resolve gives for the section built from `keys`, or "".
std::string ResolveError(const std::string& keys) {
  return kCusum.ResolveError(keys);
}

TEST(TwoSidedCusum, BadScaleIsRejectedAtResolveWithTheChoices) {
  const std::string message = ResolveError("scale = sigmas\n");
  EXPECT_THAT(message, HasSubstr("test.ini:4"));
  EXPECT_THAT(message, HasSubstr("[detector.c] (plugin two_sided_cusum) key 'scale' = 'sigmas' "
                                 "is not valid: expected one of: absolute sigma"));
}

TEST(TwoSidedCusum, NegativeDriftAndZeroThresholdAreRejectedAtResolve) {
  EXPECT_THAT(ResolveError("drift = -0.1\n"), HasSubstr("key 'drift' = '-0.1' is not valid"));
  EXPECT_THAT(ResolveError("threshold = 0\n"), HasSubstr("key 'threshold' = '0' is not valid"));
  EXPECT_EQ(ResolveError("drift = 0\nthreshold = 1e-12\nscale = sigma\n"), "");
}

// --- false_alarms_per_hour ---------------------------------------------------------------------

// Alarms of the detector on `x`, one sample per second.
int Alarms(ChangeDetector& d, const std::vector<double>& x) {
  int alarms = 0;
  bool was = false;
  for (const double v : x) {
    const bool active = Update(d, v).active;
    alarms += active && !was;
    was = active;
  }
  return alarms;
}

Instance<ChangeDetector> CalibratedOnBudget(double per_hour, const std::vector<double>& x) {
  auto d = MakeCusum("target = 0\ndrift = 1\nrestart = true\nfalse_alarms_per_hour = " +
                     std::to_string(per_hour) + "\n");
  EXPECT_TRUE(d->needs_calibration());
  EXPECT_TRUE(d->calibrates_on_held_out());
  d->Prepare(1.0);
  Calibrate(*d, x);
  d->Reset();
  return d;
}

TEST(TwoSidedCusum, BudgetThresholdGivesTheBudgetOnDataThatShowIt) {
  // 200 h of N(0, 1) at 1 s, 1 alarm an hour: the data hold 200 alarms, no extrapolation.
  const std::vector<double> x = Gaussian(720000, 0.0, 1.0, 21);
  const auto d = CalibratedOnBudget(1.0, x);
  const nlohmann::json c = d->calibration();
  EXPECT_EQ(c.at("method"), "empirical");
  EXPECT_NEAR(c.at("hours").get<double>(), 200.0, 1e-9);
  // The calibrated detector, run on the same data, alarms about 200 times.
  const int alarms = Alarms(*d, x);
  EXPECT_GT(alarms, 170);
  EXPECT_LT(alarms, 230);
  // And the reference recursion at that threshold agrees on each sample.
  ReferenceCusum ref{0.0, 1.0, c.at("threshold").get<double>()};
  d->Reset();
  for (std::size_t k = 0; k < 20000; ++k) {
    const bool expected = ref.Step(x[k]);
    if (expected) ref.gp = ref.gn = 0.0;
    ASSERT_EQ(Update(*d, x[k]).active, expected) << "k = " << k;
  }
}

TEST(TwoSidedCusum, ExtrapolatedBudgetThresholdHoldsOnIndependentData) {
  // Calibrated on 100 h for 0.05 alarms an hour (5 in the data: the tail is extrapolated), then
  // run on 2000 independent hours: about 100 alarms. For N(0, 1) and drift 1 the tail of the
  // excursion peaks decays as exp(-2 h) (Siegmund's approximation, exponent 2 nu / sigma^2).
  const auto d = CalibratedOnBudget(0.05, Gaussian(360000, 0.0, 1.0, 22));
  const nlohmann::json c = d->calibration();
  EXPECT_EQ(c.at("method"), "exponential tail");
  // The fitted decay: 50 peaks give it to about 15 %, and at finite levels the tail is steeper.
  EXPECT_GT(c.at("tail_decay").get<double>(), 1.5);
  EXPECT_LT(c.at("tail_decay").get<double>(), 3.5);
  EXPECT_NEAR(c.at("extrapolation").get<double>(), 10.0, 1e-9);  // 50 / 100 h vs 0.05 / h
  const int alarms = Alarms(*d, Gaussian(2000 * 3600, 0.0, 1.0, 23));
  EXPECT_GT(alarms, 50) << alarms;
  EXPECT_LT(alarms, 200) << alarms;
  // A tenfold smaller budget raises the threshold by ln(10) over the decay's lower bound.
  const auto tighter = CalibratedOnBudget(0.005, Gaussian(360000, 0.0, 1.0, 22));
  EXPECT_NEAR(
      tighter->calibration().at("threshold").get<double>() - c.at("threshold").get<double>(),
      std::log(10.0) / c.at("tail_decay_low").get<double>(), 1e-9);
}

TEST(TwoSidedCusum, BudgetNeedsEnoughExcursions) {
  auto d = MakeCusum("target = 0\ndrift = 1\nfalse_alarms_per_hour = 0.01\n");
  d->Prepare(1.0);
  const std::string message =
      ::fdi::test::ErrorOf([&] { Calibrate(*d, Gaussian(100, 0.0, 1.0, 24)); });
  EXPECT_THAT(message, HasSubstr("[detector.c] (plugin two_sided_cusum)"));
  EXPECT_THAT(message, HasSubstr("at least 51 excursions"));
  EXPECT_THAT(message, HasSubstr("calibrate_on"));
}

}  // namespace
}  // namespace fdi
