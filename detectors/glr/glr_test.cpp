// Tests of glr: the statistic against a brute-force maximum over every change time in the window
// (each candidate mean summed afresh), its exactness over a long run and after an outlier,
// detection delays computed by hand, restart, calibration against a two-pass mean and standard
// deviation, and the config checks.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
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

const DetectorUnderTest kGlr{"glr", "detector.g"};

Instance<ChangeDetector> MakeGlr(const std::string& keys) {
  return kGlr.Make(keys);
}

struct Out {
  bool active;
  double flag;  // out[0], written by the base
  double g;
};

Out Update(ChangeDetector& d, double x) {
  const ::fdi::test::DetectorStep s = ::fdi::test::UpdateOne(d, x);
  return {s.active, s.out[0], s.out[1]};
}

// The definition, by brute force: for the samples x[begin..k] (those since the last restart), the
// largest (k - j + 1) (mean(x_j..x_k) - mu0)^2 / (2 sigma^2) over the change times j in the last
// `window` of them, each mean summed afresh in long double (O(window^2) a sample).
double BruteForceG(const std::vector<double>& x, std::size_t begin, std::size_t k,
                   std::size_t window, double mu0, double sigma) {
  long double best = 0.0L;
  const std::size_t first = k + 1 - std::min(window, k + 1 - begin);
  for (std::size_t j = first; j <= k; ++j) {
    long double sum = 0.0L;
    for (std::size_t i = j; i <= k; ++i) sum += x[i];
    const auto n = static_cast<long double>(k - j + 1);
    const long double mean = sum / n;
    best = std::max(best, n * (mean - mu0) * (mean - mu0) / (2.0L * sigma * sigma));
  }
  return static_cast<double>(best);
}

// Agreement to 1e-9, relative above 1.
::testing::AssertionResult Close(double actual, double expected) {
  if (std::abs(actual - expected) <= 1e-9 * std::max(1.0, std::abs(expected))) {
    return ::testing::AssertionSuccess();
  }
  return ::testing::AssertionFailure() << actual << " differs from " << expected;
}

// In-control stretches of 300 samples and shifted ones both ways.
std::vector<double> ShiftedNoise(std::size_t n, double mu0, double sigma, std::uint64_t seed) {
  return ::fdi::test::ShiftedNoise(n, mu0, sigma, seed, 300, 0.8, -0.6);
}

TEST(Glr, DeclaresActiveAndG) {
  const auto d = MakeGlr("target = 0\nsigma = 1\n");
  ASSERT_EQ(d->outputs().size(), 3u);
  EXPECT_EQ(d->outputs()[0].name, "detector.g.active");
  EXPECT_EQ(d->outputs()[1].name, "detector.g.g");
  EXPECT_EQ(d->outputs()[2].name, "detector.g.direction");
  ASSERT_EQ(d->inputs().size(), 1u);
  EXPECT_EQ(d->inputs()[0], (ChannelRef{"r", 0}));
}

TEST(Glr, GMatchesTheBruteForceMaximum) {
  const auto d = MakeGlr("target = 0.3\nsigma = 0.7\nwindow = 40\nthreshold = 6\n");
  EXPECT_FALSE(d->needs_calibration());
  d->Prepare(0.01);
  const std::vector<double> x = ShiftedNoise(3000, 0.3, 0.7, 41);
  int alarms = 0;
  for (std::size_t k = 0; k < x.size(); ++k) {
    const double expected = BruteForceG(x, 0, k, 40, 0.3, 0.7);
    const Out o = Update(*d, x[k]);
    ASSERT_TRUE(Close(o.g, expected)) << "sample " << k;
    ASSERT_EQ(o.active, expected > 6.0) << "sample " << k;
    ASSERT_EQ(o.flag, expected > 6.0 ? 1.0 : 0.0);
    alarms += o.active ? 1 : 0;
  }
  EXPECT_GT(alarms, 0);
}

TEST(Glr, RestartMatchesTheBruteForceMaximumSinceTheLastDetection) {
  const auto d = MakeGlr("target = -1\nsigma = 0.5\nwindow = 25\nthreshold = 4\nrestart = true\n");
  const std::vector<double> x = ShiftedNoise(3000, -1.0, 0.5, 42);
  std::size_t begin = 0;
  int alarms = 0;
  for (std::size_t k = 0; k < x.size(); ++k) {
    const double expected = BruteForceG(x, begin, k, 25, -1.0, 0.5);
    const Out o = Update(*d, x[k]);
    // The reported g is the one that decided; the restart applies to the next sample.
    ASSERT_TRUE(Close(o.g, expected)) << "sample " << k;
    ASSERT_EQ(o.active, expected > 4.0) << "sample " << k;
    if (o.active) {
      begin = k + 1;
      ++alarms;
    }
  }
  EXPECT_GT(alarms, 10);
}

TEST(Glr, WindowOfOneIsTheSquaredStandardisedSample) {
  const auto d = MakeGlr("target = 1\nsigma = 2\nwindow = 1\n");
  for (const double x : {1.0, 3.0, -5.0, 1.5, 9.0}) {
    EXPECT_DOUBLE_EQ(Update(*d, x).g, (x - 1.0) * (x - 1.0) / 8.0) << x;
  }
}

TEST(Glr, UpwardStepIsDetectedAfterTheComputedDelay) {
  // j step samples of d = 0.8: the best change time is the step, g = j d^2 / (2 sigma^2)
  // = 1.28 j with sigma = 0.5, above 10 first at j = 8.
  const auto d = MakeGlr("target = 0\nsigma = 0.5\nthreshold = 10\n");
  EXPECT_EQ(FirstAlarmAfterStep(*d, 0.0, 0.8), 8);
}

TEST(Glr, DownwardStepIsDetectedAfterTheComputedDelay) {
  // d = -3, sigma = 2 around mu0 = 10: g = 9 j / 8 = 1.125 j, above 10 first at j = 9.
  const auto d = MakeGlr("target = 10\nsigma = 2\nthreshold = 10\n");
  EXPECT_EQ(FirstAlarmAfterStep(*d, 10.0, -3.0), 9);
}

TEST(Glr, DirectionIsTheSignOfTheMostLikelyChange) {
  const auto up = MakeGlr("target = 0\nsigma = 0.5\nthreshold = 10\n");
  EXPECT_EQ(::fdi::test::DirectionAfterStep(*up, 0.0, 0.8), 1.0);
  const auto down = MakeGlr("target = 10\nsigma = 2\nthreshold = 10\n");
  EXPECT_EQ(::fdi::test::DirectionAfterStep(*down, 10.0, -3.0), -1.0);
}

TEST(Glr, StepTheWindowCannotAccumulateIsNeverDetected) {
  // With W = 5, g is at most 5 d^2 / (2 sigma^2) = 2.5 for d = sigma = 1: below h = 10 forever.
  const auto d = MakeGlr("target = 0\nsigma = 1\nwindow = 5\nthreshold = 10\n");
  EXPECT_EQ(FirstAlarmAfterStep(*d, 0.0, 1.0), -1);
  EXPECT_NEAR(Update(*d, 1.0).g, 2.5, 1e-15);
}

TEST(Glr, GIsZeroOnAConstantInControlSignal) {
  const auto d = MakeGlr("target = 2.5\nsigma = 0.1\nthreshold = 1e-12\n");
  for (int k = 0; k < 10000; ++k) {
    const Out o = Update(*d, 2.5);
    ASSERT_EQ(o.g, 0.0);
    ASSERT_FALSE(o.active);
  }
}

TEST(Glr, WithoutRestartStaysActiveOnASustainedStep) {
  // d = 1.1, sigma = 1: g = 0.605 j > 10 first at j = 17, and g only grows up to W = 100.
  const auto d = MakeGlr("target = 0\nsigma = 1\nthreshold = 10\n");
  ASSERT_EQ(FirstAlarmAfterStep(*d, 0.0, 1.1), 17);
  ::fdi::test::ExpectActiveOnSamples(*d, 1.1, 18, 300);
}

TEST(Glr, RestartGivesOneActiveSampleEverySeventeenOnASustainedStep) {
  // After each alarm the window empties, so g = 0.605 j counts again from the next sample.
  const auto d = MakeGlr("target = 0\nsigma = 1\nthreshold = 10\nrestart = true\n");
  ::fdi::test::ExpectOneActiveSampleEvery(*d, 1.1, 17);
}

TEST(Glr, NoisyStepsAreDetectedShortlyAfterTheChange) {
  // N(0, 1) noise, a step of +-2 sigma at sample 1000, h = 20, W = 100. In control, for each
  // change time S_n^2 / (2 n) > 20 has probability erfc(sqrt(20)) = 2.5e-10, so an alarm among
  // the first 1000 samples has a probability below 1000 * 100 * 2.5e-10 = 2.5e-5. After the step,
  // the change time at the step alone gives S_40^2 / 80 > 20 unless S_40 ~ N(80, 40) falls below
  // 40, 6.3 standard deviations down. The first alarm must be the brute force's, at or after the
  // change and within 40 samples of it.
  ::fdi::test::ExpectNoisyStepsDetectedWithin40Samples(
      kGlr, "target = 0\nsigma = 1\nthreshold = 20\n", 43, 44, [] {
        return [](const std::vector<double>& x, std::size_t k) {
          return BruteForceG(x, 0, k, 100, 0.0, 1.0) > 20.0;
        };
      });
}

TEST(Glr, StaysExactOverMillionsOfSamplesOnALargeOffset) {
  // Two million samples around 1e6 (the spacing of doubles there is 1.2e-10): a running window
  // sum of the raw values would carry its rounding errors from sample to sample. The sums summed
  // afresh each sample agree with the brute force at every checkpoint.
  const double mu0 = 1e6;
  const auto d = MakeGlr("target = 1e6\nsigma = 1\nwindow = 100\nthreshold = 1000\n");
  std::vector<double> x = Gaussian(2000000, mu0, 1.0, 45);
  for (std::size_t k = 0; k < x.size(); ++k) {
    const Out o = Update(*d, x[k]);
    if (k % 100000 == 99999) {
      ASSERT_TRUE(Close(o.g, BruteForceG(x, 0, k, 100, mu0, 1.0))) << "sample " << k;
    }
  }
}

TEST(Glr, AnOutlierLeavesNoTraceOnceOutOfTheWindow) {
  // One sample of 1e12 in N(0, 1) noise keeps the detector active for exactly the W = 50 samples
  // whose window holds it. A running sum would keep about 1e12 * 1.1e-16 = 1e-4 of it as an error
  // for good; the sums summed afresh match the brute force as soon as it has left.
  const auto d = MakeGlr("target = 0\nsigma = 1\nwindow = 50\nthreshold = 30\n");
  std::vector<double> x = Gaussian(800, 0.0, 1.0, 46);
  x[200] = 1e12;
  int active = 0;
  for (std::size_t k = 0; k < x.size(); ++k) {
    const Out o = Update(*d, x[k]);
    const bool holds_outlier = k >= 200 && k < 250;
    ASSERT_EQ(o.active, holds_outlier) << "sample " << k;
    active += o.active ? 1 : 0;
    if (k >= 250) {
      ASSERT_TRUE(Close(o.g, BruteForceG(x, 0, k, 50, 0.0, 1.0))) << "sample " << k;
    }
  }
  EXPECT_EQ(active, 50);
}

TEST(Glr, ResetEmptiesTheWindow) {
  const auto d = MakeGlr("target = 0\nsigma = 1\nthreshold = 1000\n");
  for (int k = 0; k < 10; ++k) Update(*d, 3.0);  // g = 10 * 9 / 2 = 45
  d->Reset();
  EXPECT_EQ(Update(*d, 1.0).g, 0.5);  // one sample: 1 / 2, not (31)^2 / 22
}

TEST(Glr, CalibrationRecoversMu0AndSigma) {
  // 10000 draws of N(2, 0.5^2). The sample mean has standard error 0.5 / sqrt(n) = 0.005 and the
  // sample standard deviation about 0.5 / sqrt(2 (n - 1)) = 0.0035: both within 4 of those.
  const auto d = MakeGlr("");
  ASSERT_TRUE(d->needs_calibration());
  const std::size_t n = 10000;
  const std::vector<double> x = Gaussian(n, 2.0, 0.5, 47);
  Calibrate(*d, x);
  EXPECT_FALSE(d->needs_calibration());

  const nlohmann::json c = d->calibration();
  const MeanStd expected = ::fdi::test::ExpectCalibratedOnTwoPass(c, x);
  EXPECT_NEAR(c.at("stddev").get<double>(), expected.std, 1e-12);
  ::fdi::test::ExpectWithinFourStandardErrors(c, 2.0, 0.5, n);

  // One sample 3 sigma above the mean: g = 3^2 / 2.
  EXPECT_NEAR(Update(*d, expected.mean + 3.0 * expected.std).g, 4.5, 1e-12);
}

TEST(Glr, HandComputedCalibration) {
  // 1, 3: mean 2, sample sigma sqrt(2).
  const auto d = MakeGlr("");
  Calibrate(*d, {1.0, 3.0});
  const nlohmann::json c = d->calibration();
  EXPECT_EQ(c.at("samples").get<int>(), 2);
  EXPECT_EQ(c.at("mu0").get<double>(), 2.0);
  EXPECT_NEAR(c.at("sigma").get<double>(), std::sqrt(2.0), 1e-15);
  EXPECT_EQ(c.size(), 5u);
  EXPECT_NEAR(Update(*d, 4.0).g, 1.0, 1e-15);  // (4 - 2)^2 / (2 * 2)
}

TEST(Glr, TargetAloneCalibratesSigmaOnly) {
  const auto d = MakeGlr("target = 0\n");
  ASSERT_TRUE(d->needs_calibration());
  Calibrate(*d, {1.0, 3.0});  // mean 2, sigma sqrt(2)
  const nlohmann::json c = d->calibration();
  EXPECT_EQ(c.at("mean").get<double>(), 2.0);
  EXPECT_EQ(c.at("mu0").get<double>(), 0.0);
  EXPECT_NEAR(c.at("sigma").get<double>(), std::sqrt(2.0), 1e-15);
}

TEST(Glr, SigmaAloneCalibratesMu0Only) {
  const auto d = MakeGlr("sigma = 0.25\n");
  ASSERT_TRUE(d->needs_calibration());
  Calibrate(*d, {1.0, 3.0});
  const nlohmann::json c = d->calibration();
  EXPECT_EQ(c.at("mu0").get<double>(), 2.0);
  EXPECT_NEAR(c.at("stddev").get<double>(), std::sqrt(2.0), 1e-15);
  EXPECT_EQ(c.at("sigma").get<double>(), 0.25);
  EXPECT_EQ(Update(*d, 2.5).g, 2.0);  // 0.5^2 / (2 * 0.0625)
}

TEST(Glr, TargetAndSigmaNeedNoCalibration) {
  ::fdi::test::ExpectNoCalibration(kGlr, "target = 1\nsigma = 2\n");
}

TEST(Glr, FewerThanTwoCalibrationSamplesIsAnError) {
  ::fdi::test::ExpectFewerThanTwoCalibrationSamplesRejected(kGlr);
}

TEST(Glr, ConstantCalibrationDataWithoutSigmaIsAnError) {
  const auto d = MakeGlr("");
  const std::string message = ErrorOf([&] { Calibrate(*d, std::vector<double>(50, 1.0)); });
  EXPECT_THAT(message, HasSubstr("[detector.g] (plugin glr): the input is constant on the "
                                 "fault-free data (sigma = 0); set sigma."));
  const auto with_sigma = MakeGlr("sigma = 1\n");
  Calibrate(*with_sigma, std::vector<double>(50, 1.0));
  EXPECT_EQ(with_sigma->calibration().at("mu0").get<double>(), 1.0);
}

TEST(Glr, ResetKeepsTheCalibration) {
  const auto d = MakeGlr("");
  Calibrate(*d, {1.0, 3.0});  // mu0 = 2, sigma^2 = 2
  Update(*d, 10.0);
  d->Reset();
  EXPECT_FALSE(d->needs_calibration());
  EXPECT_NEAR(Update(*d, 4.0).g, 1.0, 1e-15);
}

TEST(Glr, SigmaMustBePositive) {
  for (const char* value : {"0", "-1.5"}) {
    const std::string message =
        ConfigErrorOf([&] { MakeGlr("target = 0\nsigma = " + std::string(value) + "\n"); });
    EXPECT_THAT(message, HasSubstr("[detector.g] (plugin glr): key 'sigma' = '" +
                                   std::string(value) + "' is not valid: expected a number > 0."));
  }
}

// The message Resolve gives for the section built from `keys`, or "".
std::string ResolveError(const std::string& keys) {
  return kGlr.ResolveError(keys);
}

TEST(Glr, BadWindowAndThresholdAreRejected) {
  for (const char* value : {"0", "-3", "2.5", "1000001"}) {
    const std::string message = ResolveError("window = " + std::string(value) + "\n");
    EXPECT_THAT(message, HasSubstr("test.ini:4"));
    EXPECT_THAT(message, HasSubstr("[detector.g] (plugin glr) key 'window' = '" +
                                   std::string(value) + "' is not valid: expected an integer"));
  }
  EXPECT_THAT(ResolveError("threshold = 0\n"),
              HasSubstr("[detector.g] (plugin glr) key 'threshold' = '0' is not valid"));
  EXPECT_EQ(ResolveError("window = 1\nthreshold = 1e-12\n"), "");
  EXPECT_EQ(ResolveError("window = 1000000\n"), "");
}

TEST(Glr, MissingInputAndUnknownKeysAreRejected) {
  const std::string missing = ConfigErrorOf(
      [] { MakeStage<ChangeDetector>("[detector.g]\nplugin = glr\nsigma = 1\n", "detector.g"); });
  EXPECT_THAT(missing, HasSubstr("[detector.g] (plugin glr) needs key 'input'"));
  EXPECT_THAT(ConfigErrorOf([] { MakeGlr("windw = 5\n"); }),
              HasSubstr("has no key 'windw'; did you mean 'window'?"));
}

}  // namespace
}  // namespace fdi
