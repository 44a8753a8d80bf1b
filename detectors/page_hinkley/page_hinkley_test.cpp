// Tests of page_hinkley: the statistics against their definition U_k - min U_i computed the long
// way, the exact relationship to Page's CUSUM, detection delays computed by hand, restart,
// calibration against a two-pass mean and standard deviation, and the config checks.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <string>
#include <vector>

#include "detector_test_support.hpp"

namespace fdi {
namespace {

using ::fdi::test::Calibrate;
using ::fdi::test::ConfigErrorOf;
using ::fdi::test::DetectorUnderTest;
using ::fdi::test::ErrorOf;
using ::fdi::test::FirstAlarmAfterStep;
using ::fdi::test::Gaussian;
using ::fdi::test::MakeStage;
using ::fdi::test::MeanStd;
using ::testing::HasSubstr;

const DetectorUnderTest kPh{"page_hinkley", "detector.p"};

Instance<ChangeDetector> MakePh(const std::string& keys) {
  return kPh.Make(keys);
}

struct Out {
  bool active;
  double flag;  // out[0], written by the base
  double ph_pos;
  double ph_neg;
  double direction;
};

Out Update(ChangeDetector& d, double x) {
  const ::fdi::test::DetectorStep s = ::fdi::test::UpdateOne(d, x);
  return {s.active, s.out[0], s.out[1], s.out[2], s.out[3]};
}

// The definition, the long way: the cumulative sums U_k = sum (x_i - mu0 - delta) and
// V_k = sum (mu0 - x_i - delta) in long double, every one kept, and each statistic the current sum
// minus the smallest of all kept (O(k) a sample).
struct DefinitionPh {
  double mu0, delta, lambda;
  std::vector<long double> u, v;
  double pos = 0.0, neg = 0.0;
  bool Step(double x) {
    const long double prev_u = u.empty() ? 0.0L : u.back();
    const long double prev_v = v.empty() ? 0.0L : v.back();
    u.push_back(prev_u + (static_cast<long double>(x) - mu0 - delta));
    v.push_back(prev_v + (mu0 - static_cast<long double>(x) - delta));
    long double min_u = u.front();
    long double min_v = v.front();
    for (const long double value : u) min_u = std::min(min_u, value);
    for (const long double value : v) min_v = std::min(min_v, value);
    pos = static_cast<double>(u.back() - min_u);
    neg = static_cast<double>(v.back() - min_v);
    return pos > lambda || neg > lambda;
  }
  void Restart() {
    u.clear();
    v.clear();
  }
};

// Page's two-sided CUSUM, g_k = max(0, g_{k-1} + s_k), from a given start g_0.
struct Cusum {
  double mu0, delta;
  double gp = 0.0, gn = 0.0;
  void Step(double x) {
    gp = std::max(0.0, gp + (x - mu0) - delta);
    gn = std::max(0.0, gn - (x - mu0) - delta);
  }
};

// In-control stretches of 500 samples and shifted ones both ways, so that both statistics rise
// and fall.
std::vector<double> ShiftedNoise(std::size_t n, double mu0, double sigma, std::uint64_t seed) {
  return ::fdi::test::ShiftedNoise(n, mu0, sigma, seed, 500, 1.2, -0.9);
}

TEST(PageHinkley, DeclaresActiveAndBothStatistics) {
  const auto d = MakePh("target = 0\n");
  ASSERT_EQ(d->outputs().size(), 4u);
  EXPECT_EQ(d->outputs()[0].name, "detector.p.active");
  EXPECT_EQ(d->outputs()[1].name, "detector.p.ph_pos");
  EXPECT_EQ(d->outputs()[2].name, "detector.p.ph_neg");
  EXPECT_EQ(d->outputs()[3].name, "detector.p.direction");
  ASSERT_EQ(d->inputs().size(), 1u);
  EXPECT_EQ(d->inputs()[0], (ChannelRef{"r", 0}));
}

TEST(PageHinkley, StatisticsMatchTheirDefinition) {
  const auto d = MakePh("target = 0.3\ndelta = 0.25\nthreshold = 8\n");
  EXPECT_FALSE(d->needs_calibration());
  d->Prepare(0.01);
  DefinitionPh ref{0.3, 0.25, 8.0, {}, {}};
  int alarms = 0;
  for (const double x : ShiftedNoise(6000, 0.3, 1.0, 31)) {
    const bool expected = ref.Step(x);
    const Out o = Update(*d, x);
    const std::size_t k = ref.u.size();
    ASSERT_NEAR(o.ph_pos, ref.pos, 1e-9) << "sample " << k;
    ASSERT_NEAR(o.ph_neg, ref.neg, 1e-9) << "sample " << k;
    ASSERT_EQ(o.active, expected) << "sample " << k;
    ASSERT_EQ(o.flag, expected ? 1.0 : 0.0);
    ASSERT_EQ(o.direction, !expected ? 0.0 : ref.pos > ref.lambda ? 1.0 : -1.0) << "sample " << k;
    alarms += expected ? 1 : 0;
  }
  EXPECT_GT(alarms, 0);
}

TEST(PageHinkley, DirectionTellsTheWayOfTheChange) {
  EXPECT_EQ(::fdi::test::DirectionAfterStep(*MakePh("target = 0\n"), 0.0, 2.0), 1.0);
  EXPECT_EQ(::fdi::test::DirectionAfterStep(*MakePh("target = 0\n"), 0.0, -2.0), -1.0);
}

TEST(PageHinkley, RestartMatchesTheDefinitionStartedOver) {
  const auto d = MakePh("target = -1\ndelta = 0.1\nthreshold = 3\nrestart = true\n");
  DefinitionPh ref{-1.0, 0.1, 3.0, {}, {}};
  int alarms = 0;
  for (const double x : ShiftedNoise(6000, -1.0, 0.5, 32)) {
    const bool expected = ref.Step(x);
    const Out o = Update(*d, x);
    // The reported statistics are those that decided; the restart applies to the next sample.
    ASSERT_NEAR(o.ph_pos, ref.pos, 1e-9);
    ASSERT_NEAR(o.ph_neg, ref.neg, 1e-9);
    ASSERT_EQ(o.active, expected);
    if (expected) {
      ref.Restart();
      ++alarms;
    }
  }
  EXPECT_GT(alarms, 10);
}

TEST(PageHinkley, IsTheCusumRecursionStartedAtTheFirstSample) {
  // U_k - min_{1<=i<=k} U_i = max(0, (U_{k-1} - min_{i<k} U_i) + s_k): Page's recursion, started
  // from g_1 = 0 rather than g_0 = 0.
  const auto d = MakePh("target = 0\ndelta = 0.5\nthreshold = 6\n");
  const std::vector<double> x = ShiftedNoise(20000, 0.0, 1.0, 33);
  Cusum ref{0.0, 0.5};
  for (std::size_t k = 0; k < x.size(); ++k) {
    if (k > 0) ref.Step(x[k]);  // k = 0: g_1 = 0
    const Out o = Update(*d, x[k]);
    ASSERT_EQ(o.ph_pos, ref.gp) << "sample " << k;
    ASSERT_EQ(o.ph_neg, ref.gn) << "sample " << k;
    ASSERT_EQ(o.active, std::max(ref.gp, ref.gn) > 6.0);
  }
}

TEST(PageHinkley, DiffersFromTwoSidedCusumOnlyUntilTheCusumFirstReachesZero) {
  // Against the CUSUM from g_0 = 0 (two_sided_cusum): the first sample, 3 above mu0, gives
  // g+ = 2.5 but ph+ = 0. Both then follow the same recursion, whose map g -> max(0, g + s) is
  // monotone and merges its arguments at 0: ph <= g until g first reaches 0, equal from there on.
  const auto d = MakePh("target = 0\ndelta = 0.5\nthreshold = 1000\n");
  std::vector<double> x = Gaussian(3000, 0.0, 1.0, 34);
  x[0] = 3.0;
  Cusum ref{0.0, 0.5};
  bool merged_pos = false;
  bool merged_neg = false;
  double gap_pos = std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < x.size(); ++k) {
    ref.Step(x[k]);
    const Out o = Update(*d, x[k]);
    if (k == 0) {
      EXPECT_EQ(ref.gp, 2.5);
      EXPECT_EQ(o.ph_pos, 0.0);
    }
    merged_pos = merged_pos || ref.gp == 0.0;
    merged_neg = merged_neg || ref.gn == 0.0;
    if (merged_pos) {
      ASSERT_EQ(o.ph_pos, ref.gp) << "sample " << k;
    } else {
      ASSERT_LE(o.ph_pos, ref.gp) << "sample " << k;
      ASSERT_LE(ref.gp - o.ph_pos, gap_pos + 1e-12) << "the gap only shrinks, sample " << k;
      gap_pos = ref.gp - o.ph_pos;
    }
    if (merged_neg) {
      ASSERT_EQ(o.ph_neg, ref.gn) << "sample " << k;
    } else {
      ASSERT_LE(o.ph_neg, ref.gn) << "sample " << k;
    }
  }
  EXPECT_TRUE(merged_pos);
  EXPECT_TRUE(merged_neg);
}

TEST(PageHinkley, UpwardStepIsDetectedAfterTheComputedDelay) {
  // In control U falls by delta a sample and is its own minimum, so ph+ = 0 when the step comes.
  // Each step sample then adds d - delta = 1.3 - 0.5 = 0.8: 0.8 j > 5 first at j = 7.
  const auto d = MakePh("target = 0\ndelta = 0.5\nthreshold = 5\n");
  EXPECT_EQ(FirstAlarmAfterStep(*d, 0.0, 1.3), 7);
}

TEST(PageHinkley, DownwardStepIsDetectedAfterTheComputedDelay) {
  // ph- grows by 2.5 - 0.5 = 2 a sample around mu0 = 10: 2 j > 7 first at j = 4.
  const auto d = MakePh("target = 10\ndelta = 0.5\nthreshold = 7\n");
  EXPECT_EQ(FirstAlarmAfterStep(*d, 10.0, -2.5), 4);
}

TEST(PageHinkley, StepAtTheFirstSampleIsDetectedOneSampleLaterThanByCusum) {
  // ph+_1 = 0 whatever x_1 is, then 0.8 a sample: 0.8 (j - 1) > 5 first at j = 8 (the CUSUM from
  // g_0 = 0 alarms at j = 7).
  const auto d = MakePh("target = 0\ndelta = 0.5\nthreshold = 5\n");
  EXPECT_EQ(FirstAlarmAfterStep(*d, 0.0, 1.3, 0), 8);
}

TEST(PageHinkley, StatisticsStayAtZeroOnAConstantInControlSignal) {
  const auto d = MakePh("target = 2\ndelta = 0.5\nthreshold = 1e-12\n");
  for (int k = 0; k < 10000; ++k) {
    const Out o = Update(*d, 2.0);
    ASSERT_EQ(o.ph_pos, 0.0);
    ASSERT_EQ(o.ph_neg, 0.0);
    ASSERT_FALSE(o.active);
  }
}

TEST(PageHinkley, DeviationsWithinDeltaAreNeverSummed) {
  const auto d = MakePh("target = 2\ndelta = 0.5\nthreshold = 1e-12\n");
  for (int k = 0; k < 1000; ++k) {
    const Out o = Update(*d, 2.0 + ((k % 2) != 0 ? 0.4 : -0.4));
    ASSERT_EQ(o.ph_pos, 0.0);
    ASSERT_EQ(o.ph_neg, 0.0);
    ASSERT_FALSE(o.active);
  }
}

TEST(PageHinkley, StepNoLargerThanDeltaIsNeverDetected) {
  const auto d = MakePh("target = 0\ndelta = 0.5\nthreshold = 5\n");
  EXPECT_EQ(FirstAlarmAfterStep(*d, 0.0, 0.5), -1);
}

TEST(PageHinkley, WithoutRestartStaysActiveOnASustainedStep) {
  const auto d = MakePh("target = 0\ndelta = 0.5\nthreshold = 5\n");
  ASSERT_EQ(FirstAlarmAfterStep(*d, 0.0, 1.3), 7);
  ::fdi::test::ExpectActiveOnSamples(*d, 1.3, 8, 100);
}

TEST(PageHinkley, RestartGivesOneActiveSampleEveryEightOnASustainedStep) {
  // After each alarm the test starts over with no samples, so the first sample gives 0 again and
  // a sustained step of 1.3 (0.8 a sample over delta) alarms at 0.8 (j - 1) > 5, j = 8, 16, ...
  const auto d = MakePh("target = 0\ndelta = 0.5\nthreshold = 5\nrestart = true\n");
  ::fdi::test::ExpectOneActiveSampleEvery(*d, 1.3, 8);
}

TEST(PageHinkley, NoisyStepsAreDetectedShortlyAfterTheChange) {
  // N(0, 1) noise, a step of +-2 sigma at sample 1000. With delta = 0.5 and lambda = 15,
  // Siegmund's approximation of the one-sided in-control run length,
  // (e^(2 delta b) - 2 delta b - 1) / (2 delta^2) with b = lambda + 1.166, is 2e7 samples, so an
  // alarm among the first 1000 has a probability of about 1e-4. After the step the statistic
  // gains 1.5 a sample on average (from ph >= 0): 40 samples give 60 +- 6.3, 7 standard
  // deviations above lambda. The first alarm must be the definition's, at or after the change
  // and within 40 samples of it.
  ::fdi::test::ExpectNoisyStepsDetectedWithin40Samples(
      kPh, "target = 0\ndelta = 0.5\nthreshold = 15\n", 35, 36, [] {
        return [ref = DefinitionPh{0.0, 0.5, 15.0, {}, {}}](
                   const std::vector<double>& x, std::size_t k) mutable { return ref.Step(x[k]); };
      });
}

TEST(PageHinkley, ResetStartsOver) {
  const auto d = MakePh("target = 0\ndelta = 0.5\nthreshold = 100\n");
  for (int k = 0; k < 10; ++k) Update(*d, 3.5);  // ph+ = 9 * 3 = 27
  d->Reset();
  EXPECT_EQ(Update(*d, 3.5).ph_pos, 0.0);  // the first sample again
  EXPECT_EQ(Update(*d, 1.5).ph_pos, 1.0);  // 0 + 1.5 - 0.5
}

TEST(PageHinkley, CalibrationRecoversMu0AndSigma) {
  // 10000 draws of N(2, 0.5^2). The sample mean has standard error 0.5 / sqrt(n) = 0.005 and the
  // sample standard deviation about 0.5 / sqrt(2 (n - 1)) = 0.0035: both within 4 of those.
  const auto d = MakePh("delta = 1\nthreshold = 10\nscale = sigma\n");
  ASSERT_TRUE(d->needs_calibration());
  const std::size_t n = 10000;
  const std::vector<double> x = Gaussian(n, 2.0, 0.5, 37);
  Calibrate(*d, x);
  EXPECT_FALSE(d->needs_calibration());

  const nlohmann::json c = d->calibration();
  const MeanStd expected = ::fdi::test::ExpectCalibratedOnTwoPass(c, x);
  ::fdi::test::ExpectWithinFourStandardErrors(c, 2.0, 0.5, n);
  EXPECT_NEAR(c.at("delta").get<double>(), expected.std, 1e-12);
  EXPECT_NEAR(c.at("threshold").get<double>(), 10.0 * expected.std, 1e-11);

  // The first sample gives 0; one 3 sigma above the mean then adds 3 sigma - 1 sigma.
  EXPECT_EQ(Update(*d, expected.mean + 3.0 * expected.std).ph_pos, 0.0);
  const Out o = Update(*d, expected.mean + 3.0 * expected.std);
  EXPECT_NEAR(o.ph_pos, 2.0 * expected.std, 1e-12);
  EXPECT_EQ(o.ph_neg, 0.0);
}

TEST(PageHinkley, HandComputedCalibration) {
  // 1, 3: mean 2, sample sigma sqrt(2); absolute units keep delta and threshold as given.
  const auto d = MakePh("delta = 0.5\nthreshold = 4\n");
  ASSERT_TRUE(d->needs_calibration());
  Calibrate(*d, {1.0, 3.0});
  const nlohmann::json c = d->calibration();
  EXPECT_EQ(c.at("mu0").get<double>(), 2.0);
  EXPECT_NEAR(c.at("sigma").get<double>(), std::sqrt(2.0), 1e-15);
  EXPECT_EQ(c.at("delta").get<double>(), 0.5);
  EXPECT_EQ(c.at("threshold").get<double>(), 4.0);
  EXPECT_EQ(c.size(), 6u);
}

TEST(PageHinkley, TargetWithSigmaScaleCalibratesSigmaOnly) {
  const auto d = MakePh("target = 0\ndelta = 0.5\nthreshold = 5\nscale = sigma\n");
  ASSERT_TRUE(d->needs_calibration());
  Calibrate(*d, {1.0, 3.0});  // mean 2, sigma sqrt(2)
  const nlohmann::json c = d->calibration();
  EXPECT_EQ(c.at("mu0").get<double>(), 0.0);
  EXPECT_NEAR(c.at("delta").get<double>(), 0.5 * std::sqrt(2.0), 1e-15);
  EXPECT_NEAR(c.at("threshold").get<double>(), 5.0 * std::sqrt(2.0), 1e-14);
}

TEST(PageHinkley, FixedTargetInAbsoluteUnitsNeedsNoCalibration) {
  ::fdi::test::ExpectNoCalibration(kPh, "target = 1\n");
}

TEST(PageHinkley, FewerThanTwoCalibrationSamplesIsAnError) {
  ::fdi::test::ExpectFewerThanTwoCalibrationSamplesRejected(kPh);
}

TEST(PageHinkley, ConstantCalibrationDataWithSigmaScaleIsAnError) {
  const auto d = MakePh("scale = sigma\n");
  const std::string message = ErrorOf([&] { Calibrate(*d, std::vector<double>(50, 1.0)); });
  EXPECT_THAT(message, HasSubstr("[detector.p] (plugin page_hinkley): the input is constant on "
                                 "the fault-free data (sigma = 0)"));
  // In absolute units sigma is not used, and a constant input calibrates mu0.
  const auto absolute = MakePh("");
  Calibrate(*absolute, std::vector<double>(50, 1.0));
  EXPECT_EQ(absolute->calibration().at("mu0").get<double>(), 1.0);
}

TEST(PageHinkley, ResetKeepsTheCalibration) {
  const auto d = MakePh("delta = 0.5\nthreshold = 4\n");
  Calibrate(*d, {1.0, 3.0});  // mu0 = 2
  Update(*d, 10.0);
  d->Reset();
  EXPECT_FALSE(d->needs_calibration());
  Update(*d, 2.0);
  EXPECT_EQ(Update(*d, 3.0).ph_pos, 0.5);  // 0 + 3 - 2 - 0.5
}

// The message Resolve gives for the section built from `keys`, or "".
std::string ResolveError(const std::string& keys) {
  return kPh.ResolveError(keys);
}

TEST(PageHinkley, BadScaleIsRejectedWithTheChoices) {
  const std::string message = ResolveError("scale = sigmas\n");
  EXPECT_THAT(message, HasSubstr("test.ini:4"));
  EXPECT_THAT(message, HasSubstr("[detector.p] (plugin page_hinkley) key 'scale' = 'sigmas' "
                                 "is not valid: expected one of: absolute sigma"));
}

TEST(PageHinkley, NegativeDeltaAndZeroThresholdAreRejected) {
  EXPECT_THAT(ResolveError("delta = -0.1\n"),
              HasSubstr("[detector.p] (plugin page_hinkley) key 'delta' = '-0.1' is not valid"));
  EXPECT_THAT(ResolveError("threshold = 0\n"),
              HasSubstr("[detector.p] (plugin page_hinkley) key 'threshold' = '0' is not valid"));
  EXPECT_THAT(ResolveError("target = zero\n"),
              HasSubstr("key 'target' = 'zero' is not valid: expected a number"));
  EXPECT_EQ(ResolveError("delta = 0\nthreshold = 1e-12\nscale = sigma\n"), "");
}

TEST(PageHinkley, MissingInputAndUnknownKeysAreRejected) {
  const std::string missing = ConfigErrorOf([] {
    MakeStage<ChangeDetector>("[detector.p]\nplugin = page_hinkley\ntarget = 0\n", "detector.p");
  });
  EXPECT_THAT(missing, HasSubstr("[detector.p] (plugin page_hinkley) needs key 'input'"));
  EXPECT_THAT(ConfigErrorOf([] { MakePh("lambda = 5\n"); }),
              HasSubstr("[detector.p] (plugin page_hinkley) has no key 'lambda'"));
  EXPECT_THAT(ConfigErrorOf([] { MakePh("treshold = 5\n"); }),
              HasSubstr("has no key 'treshold'; did you mean 'threshold'?"));
}

}  // namespace
}  // namespace fdi
