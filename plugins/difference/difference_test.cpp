// Tests of the difference residual: r = measured - estimate, and its moving mean against a
// brute-force mean over the same samples.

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

}  // namespace
}  // namespace fdi
