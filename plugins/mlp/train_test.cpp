// Tests of the training of the MLP (train.hpp): each algorithm on a smooth function of two inputs
// with the figures it reports recomputed here from the kept network, determinism per seed, early
// stopping and target_mse against the recorded history, the option check and its messages, the
// raw MSE by hand and the whiteness test against a brute-force autocorrelation.

#include "train.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

namespace fdi::mlp {
namespace {

using ::testing::HasSubstr;

// y = sin(x1) + 0.5 x2^2 on [-2, 2]^2, sampled uniformly from a fixed-seed generator. The data
// handed to Train are scaled: x / 2 and (y - mean) / sd with the training set's mean and sd, so
// output_scale = sd turns a scaled error into raw units. The raw targets are kept to recompute
// the MSEs independently.
struct Dataset {
  TrainData data;
  Eigen::RowVectorXd y_raw, yv_raw;
  double mean = 0.0, sd = 1.0;
  double variance = 0.0;  // of the raw training targets

  // The raw MSE of `net` on validation inputs, from raw predictions and raw targets.
  double RawValidationMse(const Network& net) const { return RawMseOf(net, data.xv, yv_raw); }
  double RawTrainMse(const Network& net) const { return RawMseOf(net, data.x, y_raw); }
  double RawMseOf(const Network& net, const Eigen::MatrixXd& x, const Eigen::RowVectorXd& y) const {
    const Eigen::MatrixXd out = net.Outputs(x);
    double sum = 0.0;
    for (Eigen::Index k = 0; k < x.cols(); ++k) {
      const double prediction = out(0, k) * sd + mean;
      sum += (prediction - y[k]) * (prediction - y[k]);
    }
    return sum / static_cast<double>(x.cols());
  }
};

double Target(double x1, double x2) {
  return std::sin(x1) + 0.5 * x2 * x2;
}

Dataset MakeProblem(Eigen::Index train, Eigen::Index validation, std::uint64_t seed) {
  std::mt19937_64 generator(seed);
  std::uniform_real_distribution<double> uniform(-2.0, 2.0);
  Dataset p;
  const auto draw = [&](Eigen::Index n, Eigen::MatrixXd& x, Eigen::RowVectorXd& y) {
    x.resize(2, n);
    y.resize(n);
    for (Eigen::Index k = 0; k < n; ++k) {
      const double x1 = uniform(generator);
      const double x2 = uniform(generator);
      x(0, k) = x1 / 2.0;
      x(1, k) = x2 / 2.0;
      y[k] = Target(x1, x2);
    }
  };
  draw(train, p.data.x, p.y_raw);
  draw(validation, p.data.xv, p.yv_raw);
  p.mean = p.y_raw.mean();
  p.variance = (p.y_raw.array() - p.mean).square().mean();
  p.sd = std::sqrt(p.variance);
  p.data.y = (p.y_raw.array() - p.mean) / p.sd;
  p.data.yv = (p.yv_raw.array() - p.mean) / p.sd;
  p.data.output_scale = Eigen::VectorXd::Constant(1, p.sd);
  return p;
}

TrainOptions Quick(Algorithm algorithm) {
  TrainOptions options;
  options.algorithm = algorithm;
  options.restarts = 1;
  options.seed = 5;
  switch (algorithm) {
    case Algorithm::kLm:  // the classic fast schedule, not the defaults' slow one
      options.epochs = 30;
      options.mu = 1e-3;
      options.mu_decrease = 0.1;
      break;
    case Algorithm::kBpea:
      options.epochs = 30;
      options.eta = 0.01;
      break;
    case Algorithm::kAdam:
      options.epochs = 40;
      options.learning_rate = 0.01;
      options.batch_size = 32;
      break;
  }
  return options;
}

// The figures of a result against those recomputed from the kept network.
void ExpectResultMatchesNetwork(const TrainResult& result, const Network& net, const Dataset& p) {
  EXPECT_NEAR(result.validation_mse, p.RawValidationMse(net), 1e-10 * p.RawValidationMse(net));
  EXPECT_NEAR(result.train_mse, p.RawTrainMse(net), 1e-10 * p.RawTrainMse(net));
  EXPECT_EQ(static_cast<std::size_t>(result.epochs), result.history.size());
}

TEST(Train, LmLearnsASmoothFunction) {
  // Levenberg-Marquardt with 15 tanh neurons, 30 epochs, fits sin(x1) + 0.5 x2^2 on fresh samples
  // to a raw MSE below 1e-4 (the targets' variance is about 1); the reported MSEs are those of
  // the kept network, recomputed from raw predictions.
  const Dataset p = MakeProblem(2000, 500, 1);
  Network net(2, {15}, 1, Activation::kTanh);
  const TrainResult result = Train(net, p.data, Quick(Algorithm::kLm));
  EXPECT_LT(p.RawValidationMse(net), 1e-4) << result.stop_reason;
  ExpectResultMatchesNetwork(result, net, p);
  ASSERT_FALSE(result.history.empty());
  EXPECT_GT(result.history.front().validation_mse, 100.0 * result.validation_mse);
}

TEST(Train, AdamLowersTheError) {
  // Mini-batch Adam, 40 epochs: the raw validation MSE of the kept network falls below 1% of the
  // targets' variance (an untrained network is near 100%).
  const Dataset p = MakeProblem(2000, 500, 1);
  Network net(2, {15}, 1, Activation::kTanh);
  const TrainResult result = Train(net, p.data, Quick(Algorithm::kAdam));
  EXPECT_LT(p.RawValidationMse(net), 0.01 * p.variance) << result.stop_reason;
  ExpectResultMatchesNetwork(result, net, p);
}

TEST(Train, BpeaLowersTheError) {
  // The paper's back-propagation with sample updating, 30 passes in the samples' order: the raw
  // validation MSE of the kept network falls below 1% of the targets' variance.
  const Dataset p = MakeProblem(2000, 500, 1);
  Network net(2, {15}, 1, Activation::kTanh);
  const TrainResult result = Train(net, p.data, Quick(Algorithm::kBpea));
  EXPECT_LT(p.RawValidationMse(net), 0.01 * p.variance) << result.stop_reason;
  ExpectResultMatchesNetwork(result, net, p);
}

TEST(Train, SameSeedGivesTheSameWeights) {
  // Two runs with the same options give the same bits and the same history; another seed gives
  // other weights. Every algorithm, with restarts, BPEA shuffled (the seed drives the order too).
  const Dataset p = MakeProblem(300, 100, 2);
  for (const Algorithm algorithm : {Algorithm::kLm, Algorithm::kBpea, Algorithm::kAdam}) {
    TrainOptions options = Quick(algorithm);
    options.epochs = 5;
    options.restarts = 2;
    options.shuffle = true;
    options.seed = 3;
    Network a(2, {6}, 1, Activation::kTanh), b = a, c = a;
    const TrainResult ra = Train(a, p.data, options);
    const TrainResult rb = Train(b, p.data, options);
    options.seed = 4;
    Train(c, p.data, options);
    EXPECT_EQ(a.Parameters(), b.Parameters()) << AlgorithmName(algorithm);
    EXPECT_NE(a.Parameters(), c.Parameters()) << AlgorithmName(algorithm);
    ASSERT_EQ(ra.history.size(), rb.history.size()) << AlgorithmName(algorithm);
    for (std::size_t i = 0; i < ra.history.size(); ++i) {
      EXPECT_EQ(ra.history[i].train_mse, rb.history[i].train_mse) << AlgorithmName(algorithm);
      EXPECT_EQ(ra.history[i].validation_mse, rb.history[i].validation_mse)
          << AlgorithmName(algorithm);
    }
    EXPECT_EQ(ra.best_restart, rb.best_restart) << AlgorithmName(algorithm);
  }
}

TEST(Train, RestartsStartFromDifferentWeights) {
  // The restarts of one run draw different initial weights: their first epochs differ.
  const Dataset p = MakeProblem(300, 100, 2);
  TrainOptions options = Quick(Algorithm::kAdam);
  options.epochs = 2;
  options.restarts = 3;
  Network net(2, {6}, 1, Activation::kTanh);
  const TrainResult result = Train(net, p.data, options);
  std::vector<double> first;
  for (const EpochRecord& record : result.history) {
    if (record.epoch == 1) first.push_back(record.train_mse);
  }
  ASSERT_EQ(first.size(), 3u);
  EXPECT_NE(first[0], first[1]);
  EXPECT_NE(first[1], first[2]);
  EXPECT_NE(first[0], first[2]);
}

TEST(Train, EarlyStoppingKeepsTheBestValidationWeights) {
  // The validation targets are sin(x1) alone, so the validation MSE does not follow the training
  // MSE (sin(x1) + 0.5 x2^2) down. With max_fail = 3 the kept restart stops for that reason
  // exactly 3 epochs after its best; the kept network's validation MSE, recomputed here, is the
  // minimum of that restart's history, and no restart had a lower one.
  Dataset p = MakeProblem(500, 200, 3);
  for (Eigen::Index k = 0; k < p.data.xv.cols(); ++k) {
    p.yv_raw[k] = std::sin(2.0 * p.data.xv(0, k));
  }
  p.data.yv = (p.yv_raw.array() - p.mean) / p.sd;
  TrainOptions options = Quick(Algorithm::kLm);
  options.epochs = 200;
  options.restarts = 2;
  options.max_fail = 3;
  Network net(2, {8}, 1, Activation::kTanh);
  const TrainResult result = Train(net, p.data, options);
  EXPECT_THAT(result.stop_reason, HasSubstr("validation MSE did not improve"));
  std::vector<double> best(2, std::numeric_limits<double>::infinity());
  std::vector<int> best_epoch(2, 0), last_epoch(2, 0);
  std::vector<double> last(2, 0.0);
  for (const EpochRecord& record : result.history) {
    ASSERT_GE(record.restart, 0);
    ASSERT_LT(record.restart, 2);
    const auto r = static_cast<std::size_t>(record.restart);
    if (record.validation_mse < best[r]) {
      best[r] = record.validation_mse;
      best_epoch[r] = record.epoch;
    }
    if (record.epoch > last_epoch[r]) {
      last_epoch[r] = record.epoch;
      last[r] = record.validation_mse;
    }
  }
  const auto kept = static_cast<std::size_t>(result.best_restart);
  ASSERT_LT(kept, 2u);
  EXPECT_EQ(result.best_restart, best[0] <= best[1] ? 0 : 1);
  EXPECT_EQ(last_epoch[kept] - best_epoch[kept], 3);
  EXPECT_LT(last_epoch[kept], options.epochs);
  const double recomputed = p.RawValidationMse(net);
  EXPECT_NEAR(recomputed, best[kept], 1e-10 * best[kept]);
  EXPECT_NEAR(result.validation_mse, best[kept], 1e-10 * best[kept]);
  // The kept weights are not those the run ended with: the last epoch had a worse validation MSE.
  EXPECT_GT(last[kept], best[kept]);
}

TEST(Train, TargetMseStopsTheRun) {
  // Without a validation set, target_mse = 1e-3 (raw): the run stops at the first epoch whose
  // training MSE reaches it, starts no further restart, and keeps those weights (their raw
  // training MSE, recomputed here, is at most the target).
  Dataset p = MakeProblem(500, 0, 4);
  TrainOptions options = Quick(Algorithm::kLm);
  options.epochs = 200;
  options.restarts = 3;
  options.target_mse = 1e-3;
  Network net(2, {8}, 1, Activation::kTanh);
  const TrainResult result = Train(net, p.data, options);
  EXPECT_THAT(result.stop_reason, HasSubstr("target_mse"));
  ASSERT_FALSE(result.history.empty());
  EXPECT_LE(result.history.back().train_mse, options.target_mse);
  for (std::size_t i = 0; i + 1 < result.history.size(); ++i) {
    EXPECT_GT(result.history[i].train_mse, options.target_mse) << "epoch " << i + 1;
  }
  for (const EpochRecord& record : result.history) EXPECT_EQ(record.restart, 0);
  EXPECT_LE(p.RawTrainMse(net), options.target_mse);
  EXPECT_NEAR(result.train_mse, p.RawTrainMse(net), 1e-10 * p.RawTrainMse(net));
}

// What Train throws for `options`, or "" when it does not throw std::invalid_argument.
std::string TrainError(const TrainOptions& options) {
  const Dataset p = MakeProblem(20, 0, 5);
  Network net(2, {3}, 1, Activation::kTanh);
  try {
    Train(net, p.data, options);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

struct BadOption {
  std::string name;
  std::function<void(TrainOptions&)> spoil;
};

void ExpectEachIsNamed(const std::vector<BadOption>& cases) {
  for (const BadOption& c : cases) {
    TrainOptions options;
    c.spoil(options);
    const std::string problem = options.Problem();
    EXPECT_THAT(problem, HasSubstr(c.name)) << "case " << c.name;
    const std::string thrown = TrainError(options);
    EXPECT_FALSE(thrown.empty()) << "case " << c.name << ": Train did not throw";
    EXPECT_EQ(thrown, problem) << "case " << c.name;
  }
}

TEST(Train, ProblemNamesEachBadOption) {
  // The defaults are usable; each bad value is named in Problem()'s sentence, and Train throws
  // std::invalid_argument with that sentence.
  EXPECT_EQ(TrainOptions().Problem(), "");
  const double nan = std::numeric_limits<double>::quiet_NaN();
  ExpectEachIsNamed({
      {"epochs must", [](TrainOptions& o) { o.epochs = 0; }},
      {"restarts must", [](TrainOptions& o) { o.restarts = 0; }},
      {"max_fail must", [](TrainOptions& o) { o.max_fail = 0; }},
      {"target_mse must", [](TrainOptions& o) { o.target_mse = -1e-3; }},
      {"target_mse must", [nan](TrainOptions& o) { o.target_mse = nan; }},
      {"mu must", [](TrainOptions& o) { o.mu = 0.0; }},
      {"mu_max", [](TrainOptions& o) { o.mu_max = 0.5 * o.mu; }},
      {"mu_decrease must", [](TrainOptions& o) { o.mu_decrease = 1.5; }},
      {"mu_decrease must", [](TrainOptions& o) { o.mu_decrease = 0.0; }},
      {"mu_increase must", [](TrainOptions& o) { o.mu_increase = 1.0; }},
      {"eta must", [](TrainOptions& o) { o.eta = 0.0; }},
      {"eta must", [nan](TrainOptions& o) { o.eta = nan; }},
      {"learning_rate must", [](TrainOptions& o) { o.learning_rate = -1.0; }},
      {"batch_size must", [](TrainOptions& o) { o.batch_size = 0; }},
  });
}

TEST(Train, ProblemNamesBadAdamMoments) {
  // Adam needs beta1 and beta2 in [0, 1) and a positive epsilon: beta1 = 1 divides by 1 - beta1^t
  // = 0, beta2 = 1 freezes the weights (sqrt(1 - beta2^t) = 0), a negative epsilon can divide by
  // zero. Each is named like the other options.
  ExpectEachIsNamed({
      {"beta1", [](TrainOptions& o) { o.beta1 = 1.0; }},
      {"beta1", [](TrainOptions& o) { o.beta1 = -0.1; }},
      {"beta2", [](TrainOptions& o) { o.beta2 = 1.0; }},
      {"epsilon", [](TrainOptions& o) { o.epsilon = -1e-8; }},
  });
}

TEST(Train, RawMseScalesEachOutput) {
  // (error .* scale)^2 averaged over 2 outputs x 3 samples, by hand: scale (2, 0.5) turns
  // [1 -2 0.5; 4 0 -3] into [2 -4 1; 2 0 -1.5], squares summing to 27.25.
  Eigen::MatrixXd error(2, 3);
  error << 1.0, -2.0, 0.5, 4.0, 0.0, -3.0;
  const Eigen::Vector2d scale(2.0, 0.5);
  EXPECT_DOUBLE_EQ(RawMse(error, scale), 27.25 / 6.0);
  EXPECT_DOUBLE_EQ(RawMse(error, Eigen::Vector2d::Ones()), 30.25 / 6.0);
}

TEST(Train, WhitenessShareOfWhiteNoiseIsNearNinetyFivePercent) {
  // 5000 independent normal draws: about 95% of 20 lags lie inside +-1.96 / sqrt(N).
  std::mt19937_64 generator(7);
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::VectorXd e(5000);
  for (Eigen::Index t = 0; t < e.size(); ++t) e[t] = 3.0 + 0.2 * normal(generator);
  const double share = WhitenessShare(e, 20);
  EXPECT_GE(share, 0.8);
  EXPECT_LE(share, 1.0);
}

TEST(Train, WhitenessShareOfAnAr1SeriesIsZero) {
  // e_t = 0.9 e_{t-1} + w_t: the lag-k autocorrelation is about 0.9^k >= 0.12 for k <= 20, far
  // outside +-1.96 / sqrt(5000) = +-0.028, so no lag passes.
  std::mt19937_64 generator(8);
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::VectorXd e(5000);
  double state = 0.0;
  for (Eigen::Index t = 0; t < e.size(); ++t) {
    state = 0.9 * state + normal(generator);
    e[t] = state;
  }
  EXPECT_EQ(WhitenessShare(e, 20), 0.0);
}

// r_k = sum_{t=0}^{N-1-k} (e_t - m)(e_{t+k} - m) / sum_t (e_t - m)^2, term by term.
double BruteAutocorrelation(const std::vector<double>& e, std::size_t k) {
  double mean = 0.0;
  for (const double v : e) mean += v;
  mean /= static_cast<double>(e.size());
  double num = 0.0, den = 0.0;
  for (std::size_t t = 0; t < e.size(); ++t) den += (e[t] - mean) * (e[t] - mean);
  for (std::size_t t = 0; t + k < e.size(); ++t) num += (e[t] - mean) * (e[t + k] - mean);
  return num / den;
}

TEST(Train, WhitenessShareCountsEachLagLikeABruteForceAutocorrelation) {
  // A short oscillating series whose autocorrelations fall on both sides of 1.96 / sqrt(30):
  // WhitenessShare with 1, 2, ..., 12 lags counts the lags that the brute-force formula puts
  // inside, so each lag's verdict is checked on its own.
  std::mt19937_64 generator(9);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::vector<double> e;
  for (int t = 0; t < 30; ++t) e.push_back(std::sin(0.9 * t) + 0.3 * normal(generator) + 1.0);
  const Eigen::VectorXd v = Eigen::Map<const Eigen::VectorXd>(e.data(), 30);
  const double bound = 1.96 / std::sqrt(30.0);
  int inside = 0, outside = 0;
  for (int lags = 1; lags <= 12; ++lags) {
    const double r = BruteAutocorrelation(e, static_cast<std::size_t>(lags));
    ASSERT_GT(std::abs(std::abs(r) - bound), 1e-9) << "test data: lag " << lags << " is borderline";
    (std::abs(r) <= bound ? inside : outside) += 1;
    EXPECT_DOUBLE_EQ(WhitenessShare(v, lags), static_cast<double>(inside) / lags)
        << "lags " << lags << ", r = " << r;
  }
  ASSERT_GT(inside, 2);  // the data exercise both verdicts
  ASSERT_GT(outside, 2);
}

TEST(Train, AlgorithmNamesRoundTrip) {
  // Each algorithm's name parses back to it; the names are the documented ones.
  EXPECT_STREQ(AlgorithmName(Algorithm::kLm), "lm");
  EXPECT_STREQ(AlgorithmName(Algorithm::kBpea), "bpea");
  EXPECT_STREQ(AlgorithmName(Algorithm::kAdam), "adam");
  for (const Algorithm a : {Algorithm::kLm, Algorithm::kBpea, Algorithm::kAdam}) {
    EXPECT_EQ(ParseAlgorithm(AlgorithmName(a)), a) << AlgorithmName(a);
  }
}

TEST(Train, ParseAlgorithmNamesTheUnknownAndTheKnown) {
  // An unknown name throws std::invalid_argument whose sentence quotes it and lists the choices.
  try {
    ParseAlgorithm("sgd");
    ADD_FAILURE() << "ParseAlgorithm(\"sgd\") did not throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), "unknown training algorithm 'sgd'; known: lm, bpea, adam");
  }
  EXPECT_THROW(ParseAlgorithm(""), std::invalid_argument);
}

}  // namespace
}  // namespace fdi::mlp
