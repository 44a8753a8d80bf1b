// Tests of fixed_threshold: constant limits, the config checks, and the k sigma calibration
// against a two-pass mean and standard deviation.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <span>
#include <string>
#include <vector>

#include "fdi/error.hpp"
#include "fdi/stage.hpp"
#include "fdi_test_support.hpp"

namespace fdi {
namespace {

using ::fdi::test::ErrorOf;
using ::fdi::test::Gaussian;
using ::fdi::test::MakeStage;
using ::fdi::test::MeanStd;
using ::fdi::test::TwoPass;
using ::testing::HasSubstr;

constexpr double kInf = std::numeric_limits<double>::infinity();

Instance<Threshold> MakeThreshold(const std::string& keys) {
  return MakeStage<Threshold>("[threshold.r]\nplugin = fixed_threshold\n" + keys, "threshold.r");
}

struct Limits {
  bool evaluated;
  double lo;
  double hi;
};

Limits Evaluate(Threshold& t, double residual = 0.0) {
  std::vector<double> in(t.inputs().size(), residual);
  std::vector<double> out(t.outputs().size(), std::numeric_limits<double>::quiet_NaN());
  const bool evaluated = t.Evaluate(in, out);
  return {evaluated, out[0], out[1]};
}

void Calibrate(Threshold& t, const std::vector<double>& x) {
  for (const double v : x) t.ObserveCalibration(std::span<const double>(&v, 1));
  t.FinishCalibration();
}

TEST(FixedThreshold, ConstantLimits) {
  const auto t = MakeThreshold("lo = -1.5\nhi = 2.25\n");
  EXPECT_TRUE(t->inputs().empty());
  EXPECT_FALSE(t->needs_calibration());
  t->Prepare(0.1);
  for (int k = 0; k < 3; ++k) {
    const Limits l = Evaluate(*t);
    EXPECT_TRUE(l.evaluated);
    EXPECT_EQ(l.lo, -1.5);
    EXPECT_EQ(l.hi, 2.25);
  }
}

TEST(FixedThreshold, OutputsAreSectionLoAndHi) {
  const auto t = MakeThreshold("lo = 0\nhi = 1\n");
  ASSERT_EQ(t->outputs().size(), 2u);
  EXPECT_EQ(t->outputs()[0].name, "threshold.r.lo");
  EXPECT_EQ(t->outputs()[1].name, "threshold.r.hi");
}

TEST(FixedThreshold, OnlyHiLeavesLoAtMinusInfinity) {
  const auto t = MakeThreshold("hi = 3\n");
  const Limits l = Evaluate(*t);
  EXPECT_EQ(l.lo, -kInf);
  EXPECT_EQ(l.hi, 3.0);
}

TEST(FixedThreshold, OnlyLoLeavesHiAtPlusInfinity) {
  const auto t = MakeThreshold("lo = -3\n");
  const Limits l = Evaluate(*t);
  EXPECT_EQ(l.lo, -3.0);
  EXPECT_EQ(l.hi, kInf);
}

TEST(FixedThreshold, EqualLimitsAreAccepted) {
  const auto t = MakeThreshold("lo = 2\nhi = 2\n");
  const Limits l = Evaluate(*t);
  EXPECT_EQ(l.lo, 2.0);
  EXPECT_EQ(l.hi, 2.0);
}

TEST(FixedThreshold, LoAboveHiIsAnError) {
  const std::string message = ErrorOf([] { MakeThreshold("lo = 3\nhi = 1.5\n"); });
  EXPECT_THAT(message,
              HasSubstr("[threshold.r] (plugin fixed_threshold): lo = 3 exceeds hi = 1.5"));
}

TEST(FixedThreshold, KTogetherWithLoIsAnError) {
  const std::string message = ErrorOf([] { MakeThreshold("lo = -1\nk = 3\nresidual = r\n"); });
  EXPECT_THAT(message, HasSubstr("set either constant limits (lo and/or hi) or k"));
  EXPECT_THAT(message, HasSubstr("not both."));
}

TEST(FixedThreshold, KTogetherWithHiIsAnError) {
  const std::string message = ErrorOf([] { MakeThreshold("hi = 1\nk = 3\nresidual = r\n"); });
  EXPECT_THAT(message, HasSubstr("not both."));
}

TEST(FixedThreshold, NeitherKNorLimitsIsAnError) {
  const std::string message = ErrorOf([] { MakeThreshold("residual = r\n"); });
  EXPECT_THAT(message, HasSubstr("set either constant limits (lo and/or hi) or k"));
  EXPECT_THAT(message, HasSubstr("not neither."));
}

TEST(FixedThreshold, KWithoutResidualIsAnError) {
  const std::string message = ErrorOf([] { MakeThreshold("k = 4\n"); });
  EXPECT_THAT(message, HasSubstr("k needs 'residual = CHANNEL'"));
}

TEST(FixedThreshold, NegativeKIsRejected) {
  const std::string message = ErrorOf([] { MakeThreshold("k = -1\nresidual = r\n"); });
  EXPECT_THAT(message, HasSubstr("key 'k' = '-1' is not valid"));
}

TEST(FixedThreshold, KModeReadsTheResidualAndNeedsCalibration) {
  const auto t = MakeThreshold("k = 4\nresidual = r_y\n");
  ASSERT_EQ(t->inputs().size(), 1u);
  EXPECT_EQ(t->inputs()[0], (ChannelRef{"r_y", 0}));
  EXPECT_TRUE(t->needs_calibration());
  Calibrate(*t, {1.0, 2.0});
  EXPECT_FALSE(t->needs_calibration());
}

TEST(FixedThreshold, KModeLimitsAreMeanPlusMinusKSigma) {
  const auto t = MakeThreshold("k = 4.5\nresidual = r\n");
  const std::vector<double> x = Gaussian(5000, 3.0, 0.7, 11);
  Calibrate(*t, x);
  const MeanStd expected = TwoPass(x);
  const nlohmann::json c = t->calibration();
  EXPECT_NEAR(c.at("mean").get<double>(), expected.mean, 1e-12);
  EXPECT_NEAR(c.at("sigma").get<double>(), expected.std, 1e-12);
  t->Prepare(0.1);
  const Limits l = Evaluate(*t, 100.0);  // the residual value does not move the limits
  EXPECT_NEAR(l.lo, expected.mean - 4.5 * expected.std, 1e-11);
  EXPECT_NEAR(l.hi, expected.mean + 4.5 * expected.std, 1e-11);
}

TEST(FixedThreshold, HandComputedCalibration) {
  // 2, 4, 4, 4, 5, 5, 7, 9: mean 5, sum of squares 32, sample variance 32 / 7.
  const auto t = MakeThreshold("k = 2\nresidual = r\n");
  Calibrate(*t, {2, 4, 4, 4, 5, 5, 7, 9});
  const Limits l = Evaluate(*t);
  EXPECT_NEAR(l.lo, 5.0 - 2.0 * std::sqrt(32.0 / 7.0), 1e-14);
  EXPECT_NEAR(l.hi, 5.0 + 2.0 * std::sqrt(32.0 / 7.0), 1e-14);
}

TEST(FixedThreshold, TheTestKitCalibratesItAndRunsItOnGivenSamples) {
  // The helpers of fdi/testkit.hpp on the hand computation above: limits 5 -+ 2 sqrt(32 / 7) at
  // every sample, whatever the residual.
  const auto t = MakeThreshold("k = 2\nresidual = r\n");
  testkit::Calibrate(*t, {{2}, {4}, {4}, {4}, {5}, {5}, {7}, {9}});
  const auto out = testkit::RunStage(*t, {{0.0}, {100.0}, {-3.0}});
  ASSERT_EQ(out.size(), 3u);
  for (const auto& row : out) {
    EXPECT_NEAR(row[0], 5.0 - 2.0 * std::sqrt(32.0 / 7.0), 1e-14);
    EXPECT_NEAR(row[1], 5.0 + 2.0 * std::sqrt(32.0 / 7.0), 1e-14);
  }
}

TEST(FixedThreshold, CalibrationKeepsSigmaOnALargeOffset) {
  // Mean 1e9, sigma 1e-3: a one-pass sum of squares would cancel every digit of sigma. Against a
  // long double two-pass reference, sigma must hold to 0.1 % and the mean to 1 % of sigma (the
  // running mean rounds to the 1.2e-7 spacing of doubles near 1e9 at every sample).
  const auto t = MakeThreshold("k = 1\nresidual = r\n");
  const std::vector<double> x = Gaussian(10000, 1e9, 1e-3, 12);
  Calibrate(*t, x);
  long double sum = 0.0L;
  for (const double v : x) sum += v;
  const long double mean = sum / static_cast<long double>(x.size());
  long double squares = 0.0L;
  for (const double v : x) squares += (v - mean) * (v - mean);
  const auto sigma =
      static_cast<double>(std::sqrt(squares / static_cast<long double>(x.size() - 1)));
  const nlohmann::json c = t->calibration();
  EXPECT_NEAR(c.at("mean").get<double>(), static_cast<double>(mean), 1e-2 * sigma);
  EXPECT_NEAR(c.at("sigma").get<double>(), sigma, 1e-3 * sigma);
}

TEST(FixedThreshold, FewerThanTwoCalibrationSamplesIsAnError) {
  for (const std::size_t n : {0u, 1u}) {
    const auto t = MakeThreshold("k = 3\nresidual = r\n");
    const std::string message = ErrorOf([&] { Calibrate(*t, std::vector<double>(n, 1.0)); });
    EXPECT_THAT(message, HasSubstr("[threshold.r] (plugin fixed_threshold): calibration saw " +
                                   std::to_string(n) + " fault-free samples; it needs at least 2"));
  }
}

TEST(FixedThreshold, CalibrationJsonFields) {
  const auto t = MakeThreshold("k = 3\nresidual = r\n");
  Calibrate(*t, {1.0, 3.0});  // mean 2, sample sigma sqrt(2)
  const nlohmann::json c = t->calibration();
  EXPECT_EQ(c.at("samples").get<int>(), 2);
  EXPECT_EQ(c.at("mean").get<double>(), 2.0);
  EXPECT_NEAR(c.at("sigma").get<double>(), std::sqrt(2.0), 1e-15);
  EXPECT_EQ(c.at("k").get<double>(), 3.0);
  EXPECT_NEAR(c.at("lo").get<double>(), 2.0 - 3.0 * std::sqrt(2.0), 1e-14);
  EXPECT_NEAR(c.at("hi").get<double>(), 2.0 + 3.0 * std::sqrt(2.0), 1e-14);
  EXPECT_EQ(c.size(), 6u);
}

TEST(FixedThreshold, ConstantLimitsReportNoCalibration) {
  const auto t = MakeThreshold("lo = -1\nhi = 1\n");
  EXPECT_TRUE(t->calibration().empty());
}

TEST(FixedThreshold, ResetKeepsTheCalibration) {
  const auto t = MakeThreshold("k = 2\nresidual = r\n");
  Calibrate(*t, {2, 4, 4, 4, 5, 5, 7, 9});
  const Limits before = Evaluate(*t);
  t->Reset();
  const Limits after = Evaluate(*t);
  EXPECT_EQ(after.lo, before.lo);
  EXPECT_EQ(after.hi, before.hi);
  EXPECT_FALSE(t->needs_calibration());
}

}  // namespace
}  // namespace fdi
