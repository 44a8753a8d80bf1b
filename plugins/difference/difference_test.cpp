// Tests of the difference residual: r = measured - estimate, its moving mean against a
// brute-force mean over the same samples, and its normalisation per settling bin against
// two-pass statistics of the same samples split by a brute-force clock.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "fdi/error.hpp"
#include "fdi/stage.hpp"
#include "fdi_test_support.hpp"

namespace fdi {
namespace {

using ::fdi::test::ConfigErrorOf;
using ::fdi::test::MakeStage;
using ::testing::HasSubstr;

Instance<ResidualGenerator> MakeDifference(int window) {
  return MakeStage<ResidualGenerator>(
      "[residual.r]\nplugin = difference\nmeasured = y_m\n"
      "estimate = y_hat\noutput = r_y\nwindow = " +
          std::to_string(window) + "\n",
      "residual.r");
}

double Compute(ResidualGenerator& stage, double measured, double estimate) {
  const double in[2] = {measured, estimate};
  double out[1] = {std::numeric_limits<double>::quiet_NaN()};
  stage.Compute(in, out);
  return out[0];
}

// Mean of residuals[first..last] in long double, rounded once.
double BruteMean(const std::vector<double>& residuals, std::size_t first, std::size_t last) {
  long double sum = 0.0L;
  for (std::size_t i = first; i <= last; ++i) sum += residuals[i];
  return static_cast<double>(sum / static_cast<long double>(last - first + 1));
}

TEST(Difference, DeclaresItsChannels) {
  const auto stage = MakeDifference(1);
  ASSERT_EQ(stage->inputs().size(), 2u);
  EXPECT_EQ(stage->inputs()[0], (ChannelRef{"y_m", 0}));
  EXPECT_EQ(stage->inputs()[1], (ChannelRef{"y_hat", 0}));
  ASSERT_EQ(stage->outputs().size(), 1u);
  EXPECT_EQ(stage->outputs()[0].name, "r_y");
  EXPECT_EQ(stage->outputs()[0].kind, ChannelKind::kDerived);
  EXPECT_FALSE(stage->needs_calibration());
}

TEST(Difference, WindowOneIsMeasuredMinusEstimateExactly) {
  const auto stage = MakeDifference(1);
  stage->Prepare(0.01);
  std::mt19937_64 rng(1);
  std::normal_distribution<double> normal(0.0, 100.0);
  for (int k = 0; k < 1000; ++k) {
    const double m = normal(rng);
    const double e = normal(rng);
    ASSERT_EQ(Compute(*stage, m, e), m - e) << "sample " << k;
  }
}

TEST(Difference, WindowIsAnIntegerOfAtLeastOne) {
  const auto error = [](const std::string& window) {
    return ConfigErrorOf([&] {
      MakeStage<ResidualGenerator>(
          "[residual.r]\nplugin = difference\nmeasured = a\n"
          "estimate = b\noutput = r\nwindow = " +
              window + "\n",
          "residual.r");
    });
  };
  EXPECT_THAT(error("0"), HasSubstr("key 'window' = '0' is not valid"));
  EXPECT_THAT(error("2.5"), HasSubstr("key 'window' = '2.5' is not valid"));
}

// Feeds `n` random samples and checks each output against the mean of the last
// min(k + 1, window) residuals.
void ExpectMovingMean(ResidualGenerator& stage, int window, std::mt19937_64& rng, int n) {
  std::normal_distribution<double> normal(1.0, 2.0);
  std::vector<double> residuals;
  const auto w = static_cast<std::size_t>(window);
  for (int k = 0; k < n; ++k) {
    const double m = normal(rng);
    const double e = normal(rng);
    residuals.push_back(m - e);
    const std::size_t last = residuals.size() - 1;
    const std::size_t first = last + 1 >= w ? last + 1 - w : 0;
    ASSERT_NEAR(Compute(stage, m, e), BruteMean(residuals, first, last), 1e-12)
        << "window " << window << ", sample " << k;
  }
}

TEST(Difference, MovingMeanEqualsBruteForceMean) {
  for (const int window : {2, 7, 64, 1000}) {
    const auto stage = MakeDifference(window);
    stage->Prepare(0.01);
    std::mt19937_64 rng(static_cast<std::uint64_t>(window));
    ExpectMovingMean(*stage, window, rng, 10000);
  }
}

TEST(Difference, WindowLongerThanTheRunAveragesAllSamples) {
  const auto stage = MakeDifference(100000);
  stage->Prepare(0.01);
  std::mt19937_64 rng(3);
  ExpectMovingMean(*stage, 100000, rng, 10000);
}

TEST(Difference, ResetForgetsThePastResiduals) {
  const auto stage = MakeDifference(13);
  stage->Prepare(0.01);
  std::mt19937_64 rng(4);
  ExpectMovingMean(*stage, 13, rng, 10000);
  stage->Reset();
  // After Reset the mean starts over: the first output is the first residual alone.
  ExpectMovingMean(*stage, 13, rng, 10000);
}

TEST(Difference, ResetInTheMiddleOfAWindowStartsOver) {
  const auto stage = MakeDifference(10);
  stage->Prepare(0.01);
  for (int k = 0; k < 25; ++k) Compute(*stage, 1000.0, 0.0);  // ring half filled
  stage->Reset();
  EXPECT_EQ(Compute(*stage, 3.0, 1.0), 2.0);
  EXPECT_EQ(Compute(*stage, 5.0, 1.0), 3.0);  // (2 + 4) / 2
}

TEST(Difference, LongRunDoesNotDrift) {
  // A large offset with small noise: a running sum that is never recomputed accumulates one
  // rounding error of the order eps * window * offset per sample, a random walk that grows
  // without bound. Summing afresh once per window keeps the error within a few of them.
  constexpr int kWindow = 10;
  constexpr double kOffset = 1e6;
  constexpr int kSamples = 1000000;
  const double tolerance =
      2.0 * kWindow * std::numeric_limits<double>::epsilon() * kOffset;  // 4.4e-9
  const auto stage = MakeDifference(kWindow);
  stage->Prepare(0.01);
  std::mt19937_64 rng(5);
  std::normal_distribution<double> noise(0.0, 1e-3);
  std::vector<double> residuals(kSamples);
  for (auto& r : residuals) r = kOffset + noise(rng);

  double max_error = 0.0;
  double naive_sum = 0.0;  // what the stage would give without the re-summation
  double naive_error = 0.0;
  for (std::size_t k = 0; k < residuals.size(); ++k) {
    const std::size_t first = k + 1 >= kWindow ? k + 1 - kWindow : 0;
    const double expected = BruteMean(residuals, first, k);
    const double got = Compute(*stage, residuals[k], 0.0);
    max_error = std::max(max_error, std::abs(got - expected));
    naive_sum += residuals[k] - (k >= kWindow ? residuals[k - kWindow] : 0.0);
    naive_error =
        std::max(naive_error, std::abs(naive_sum / static_cast<double>(k - first + 1) - expected));
  }
  EXPECT_LT(max_error, tolerance);
  // The check can see drift: the naive running sum does break the tolerance on this data.
  EXPECT_GT(naive_error, tolerance);
}

// --- normalise, settle_on, settle_bins -----------------------------------------------------------

Instance<ResidualGenerator> MakeNormalised(const std::string& extra) {
  return MakeStage<ResidualGenerator>(
      "[residual.r]\nplugin = difference\nmeasured = y_m\nestimate = y_hat\noutput = r_y\n"
      "normalise = true\n" +
          extra,
      "residual.r");
}

// A recording with a reference that steps every `period` samples, and a residual whose spread
// is 5 in the first 3 s after a step and 1 later, plus a mean of 2 in those first 3 s.
struct SettlingData {
  std::vector<double> reference, measured, estimate;
};
SettlingData MakeSettlingData(std::size_t n, std::size_t period, double dt, std::uint64_t seed) {
  SettlingData d;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> unit(0.0, 1.0);
  double ref = 0.0;
  double last_step = -1e9;
  for (std::size_t k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) * dt;
    if (k > 0 && k % period == 0) {
      ref += 1.0;
      last_step = t;
    }
    const bool early = t - last_step < 3.0;
    d.reference.push_back(ref);
    d.estimate.push_back(10.0 * std::sin(0.01 * static_cast<double>(k)));
    d.measured.push_back(d.estimate.back() + (early ? 2.0 + 5.0 * unit(rng) : unit(rng)));
  }
  return d;
}

TEST(Difference, NormaliseCalibratesOnHeldOutDataAndWritesZScores) {
  const auto stage = MakeNormalised("");
  EXPECT_TRUE(stage->needs_calibration());
  EXPECT_TRUE(stage->calibrates_on_held_out());
  stage->Prepare(1.0);
  const std::vector<double> r = ::fdi::test::Gaussian(500, 3.0, 0.5, 17);
  for (const double v : r) {
    const double in[2] = {v + 1.0, 1.0};
    stage->ObserveCalibration(in);
  }
  stage->FinishCalibration();
  const ::fdi::test::MeanStd expected = ::fdi::test::TwoPass(r);
  const auto bins = stage->calibration().at("bins");
  ASSERT_EQ(bins.size(), 1u);
  EXPECT_EQ(bins[0].at("samples").get<int>(), 500);
  EXPECT_NEAR(bins[0].at("mean").get<double>(), expected.mean, 1e-12);
  EXPECT_NEAR(bins[0].at("sigma").get<double>(), expected.std, 1e-12);
  stage->Reset();
  EXPECT_NEAR(Compute(*stage, 4.0, 0.5), (3.5 - expected.mean) / expected.std, 1e-12);
}

TEST(Difference, SettleBinsSeparateTheSpreadAfterAReferenceChange) {
  // Bins [0, 3) and [3, inf) s; the data's spread changes exactly at 3 s after each step.
  const auto stage = MakeNormalised("settle_on = ref\nsettle_bins = 3\n");
  ASSERT_EQ(stage->inputs().size(), 3u);
  EXPECT_EQ(stage->inputs()[2], (ChannelRef{"ref", 0}));
  const double dt = 0.5;
  stage->Prepare(dt);
  const SettlingData d = MakeSettlingData(20000, 40, dt, 3);
  // Brute force: split the residuals by the time since the reference last changed; the first
  // sample counts as settled.
  std::vector<double> early, late;
  double last_change = -std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < d.reference.size(); ++k) {
    const double t = static_cast<double>(k) * dt;
    if (k > 0 && d.reference[k] != d.reference[k - 1]) last_change = t;
    (t - last_change < 3.0 ? early : late).push_back(d.measured[k] - d.estimate[k]);
    const double in[3] = {d.measured[k], d.estimate[k], d.reference[k]};
    stage->ObserveCalibration(in);
  }
  stage->FinishCalibration();
  const auto bins = stage->calibration().at("bins");
  ASSERT_EQ(bins.size(), 2u);
  const ::fdi::test::MeanStd e = ::fdi::test::TwoPass(early);
  const ::fdi::test::MeanStd l = ::fdi::test::TwoPass(late);
  EXPECT_EQ(bins[0].at("samples").get<std::size_t>(), early.size());
  EXPECT_EQ(bins[1].at("samples").get<std::size_t>(), late.size());
  EXPECT_NEAR(bins[0].at("mean").get<double>(), e.mean, 1e-9);
  EXPECT_NEAR(bins[0].at("sigma").get<double>(), e.std, 1e-9);
  EXPECT_NEAR(bins[1].at("mean").get<double>(), l.mean, 1e-9);
  EXPECT_NEAR(bins[1].at("sigma").get<double>(), l.std, 1e-9);
  EXPECT_EQ(bins[0].at("to_s").get<double>(), 3.0);
  EXPECT_TRUE(bins[1].at("to_s").is_null());
  // The generating spreads are recovered: 5 early, 1 late.
  EXPECT_NEAR(e.std, 5.0, 0.2);
  EXPECT_NEAR(l.std, 1.0, 0.05);

  // Running: each sample is normalised by its own bin.
  stage->Reset();
  last_change = -std::numeric_limits<double>::infinity();
  double max_error = 0.0;
  for (std::size_t k = 0; k < 400; ++k) {
    const double t = static_cast<double>(k) * dt;
    if (k > 0 && d.reference[k] != d.reference[k - 1]) last_change = t;
    const ::fdi::test::MeanStd& b = t - last_change < 3.0 ? e : l;
    const double expected = (d.measured[k] - d.estimate[k] - b.mean) / b.std;
    const double in[3] = {d.measured[k], d.estimate[k], d.reference[k]};
    double out[1] = {0.0};
    stage->Compute(in, out);
    max_error = std::max(max_error, std::abs(out[0] - expected));
  }
  EXPECT_LT(max_error, 1e-9);
}

TEST(Difference, NormalisedResidualOfASettledRunIsStandard) {
  // Calibrated and run on independent draws of the same process: the z-scores of the run have
  // mean near 0 and spread near 1 in each bin, early and late alike.
  const auto stage = MakeNormalised("settle_on = ref\nsettle_bins = 3\n");
  stage->Prepare(0.5);
  const SettlingData calibration = MakeSettlingData(40000, 40, 0.5, 1);
  for (std::size_t k = 0; k < calibration.reference.size(); ++k) {
    const double in[3] = {calibration.measured[k], calibration.estimate[k],
                          calibration.reference[k]};
    stage->ObserveCalibration(in);
  }
  stage->FinishCalibration();
  stage->Reset();
  const SettlingData run = MakeSettlingData(40000, 40, 0.5, 2);
  std::vector<double> z;
  for (std::size_t k = 0; k < run.reference.size(); ++k) {
    const double in[3] = {run.measured[k], run.estimate[k], run.reference[k]};
    double out[1] = {0.0};
    stage->Compute(in, out);
    z.push_back(out[0]);
  }
  const ::fdi::test::MeanStd m = ::fdi::test::TwoPass(z);
  EXPECT_NEAR(m.mean, 0.0, 0.03);
  EXPECT_NEAR(m.std, 1.0, 0.03);
}

TEST(Difference, NormaliseIsOffByDefault) {
  EXPECT_FALSE(MakeDifference(3)->needs_calibration());
}

TEST(Difference, SettleOnNeedsNormalise) {
  const std::string message = ConfigErrorOf([] {
    MakeStage<ResidualGenerator>(
        "[residual.r]\nplugin = difference\nmeasured = y_m\nestimate = y_hat\noutput = r_y\n"
        "settle_on = ref\n",
        "residual.r");
  });
  EXPECT_THAT(message, HasSubstr("[residual.r] (plugin difference)"));
  EXPECT_THAT(message, HasSubstr("'settle_on' needs 'normalise = true'"));
}

TEST(Difference, BadSettleBinsAreRefusedByValue) {
  for (const std::string bins : {"5 2", "0 2", "-1", "2 x", "2 2"}) {
    const std::string message =
        ConfigErrorOf([&] { MakeNormalised("settle_on = ref\nsettle_bins = " + bins + "\n"); });
    EXPECT_THAT(message, HasSubstr("'settle_bins'")) << bins;
    EXPECT_THAT(message, HasSubstr("increase")) << bins;
  }
}

TEST(Difference, ABinWithTooFewSamplesIsAClearError) {
  // One step in 100 samples at 1 s: the [0, 2) s bin sees 2 samples.
  const auto stage = MakeNormalised("settle_on = ref\nsettle_bins = 2 50\n");
  stage->Prepare(1.0);
  for (int k = 0; k < 100; ++k) {
    const double in[3] = {static_cast<double>(k % 7), 0.0, k < 30 ? 0.0 : 1.0};
    stage->ObserveCalibration(in);
  }
  const std::string message = ::fdi::test::ErrorOf([&] { stage->FinishCalibration(); });
  EXPECT_THAT(message, HasSubstr("[residual.r] (plugin difference)"));
  EXPECT_THAT(message, HasSubstr("found 2 held-out fault-free samples 0 to 2 s after a reference"));
  EXPECT_THAT(message, HasSubstr("widen settle_bins"));
}

}  // namespace
}  // namespace fdi
