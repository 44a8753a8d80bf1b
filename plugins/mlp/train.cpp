#include "train.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <optional>
#include <stdexcept>

namespace fdi::mlp {

Algorithm ParseAlgorithm(const std::string& name) {
  if (name == "lm") return Algorithm::kLm;
  if (name == "bpea") return Algorithm::kBpea;
  if (name == "adam") return Algorithm::kAdam;
  throw std::invalid_argument("unknown training algorithm '" + name + "'; known: lm, bpea, adam");
}

const char* AlgorithmName(Algorithm algorithm) {
  switch (algorithm) {
    case Algorithm::kLm: return "lm";
    case Algorithm::kBpea: return "bpea";
    case Algorithm::kAdam: return "adam";
  }
  return "?";
}

std::string TrainOptions::Problem() const {
  if (epochs < 1) return "epochs must be at least 1";
  if (restarts < 1) return "restarts must be at least 1";
  if (max_fail < 1) return "max_fail must be at least 1";
  if (!(target_mse >= 0.0)) return "target_mse must not be negative";
  if (!(mu > 0.0) || !(mu_max > mu)) return "mu must be positive and below mu_max";
  if (!(mu_decrease > 0.0 && mu_decrease < 1.0)) return "mu_decrease must lie in (0, 1)";
  if (!(mu_increase > 1.0)) return "mu_increase must exceed 1";
  if (!(eta > 0.0)) return "eta must be positive";
  if (!(learning_rate > 0.0)) return "learning_rate must be positive";
  if (batch_size < 1) return "batch_size must be at least 1";
  if (!(beta1 >= 0.0 && beta1 < 1.0)) return "beta1 must lie in [0, 1)";
  if (!(beta2 >= 0.0 && beta2 < 1.0)) return "beta2 must lie in [0, 1)";
  if (!(epsilon > 0.0)) return "epsilon must be positive";
  return "";
}

double RawMse(const Eigen::Ref<const Eigen::MatrixXd>& error, const Eigen::VectorXd& output_scale) {
  if (error.size() == 0) return 0.0;
  return (output_scale.asDiagonal() * error).squaredNorm() / static_cast<double>(error.size());
}

double WhitenessShare(const Eigen::Ref<const Eigen::VectorXd>& residual, int lags) {
  const Eigen::Index n = residual.size();
  if (lags < 1 || n <= lags) return std::nan("");  // too few samples to tell
  const Eigen::VectorXd e = residual.array() - residual.mean();
  const double r0 = e.squaredNorm();
  if (!(r0 > 0.0)) return std::nan("");  // a constant residual
  const double bound = 1.96 / std::sqrt(static_cast<double>(n));
  int inside = 0;
  for (int k = 1; k <= lags; ++k) {
    const double rk = e.head(n - k).dot(e.tail(n - k)) / r0;
    if (std::abs(rk) <= bound) ++inside;
  }
  return static_cast<double>(inside) / lags;
}

namespace {

using Clock = std::chrono::steady_clock;

std::uint64_t RestartSeed(std::uint64_t seed, int restart) {
  std::uint64_t z = seed * 0x9e3779b97f4a7c15ULL + static_cast<std::uint64_t>(restart) + 1;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

// A permutation of 0..n-1 from a seeded stream (Fisher-Yates with SplitMix64 bits; the same on
// every platform).
void Shuffle(std::vector<Eigen::Index>& order, std::uint64_t& state) {
  for (std::size_t i = order.size(); i > 1; --i) {
    std::uint64_t z = (state += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    z ^= z >> 31;
    const auto j = static_cast<std::size_t>(z % i);
    std::swap(order[i - 1], order[j]);
  }
}

// One restart's run, shared by the algorithms: the epoch loop's bookkeeping, early stopping on
// the validation MSE and the best weights seen.
class Run {
 public:
  Run(Network& net, const TrainData& data, const TrainOptions& options, int restart,
      Clock::time_point started, std::vector<EpochRecord>& history)
      : net_(net),
        data_(data),
        options_(options),
        restart_(restart),
        started_(started),
        history_(history) {}

  // Records an epoch at the network's current weights, whose training MSE the update may know
  // already (LM); false when the run should stop (stop_reason() says why).
  bool Epoch(std::optional<double> known_train_mse = std::nullopt) {
    updates_ += std::chrono::duration<double>(Clock::now() - last_).count();
    const double train_mse = known_train_mse
                                 ? *known_train_mse
                                 : RawMse(net_.Outputs(data_.x) - data_.y, data_.output_scale);
    ++epochs_;
    const bool validating = data_.xv.cols() > 0;
    const double validation =
        validating ? RawMse(net_.Outputs(data_.xv) - data_.yv, data_.output_scale) : train_mse;
    const double seconds = std::chrono::duration<double>(Clock::now() - started_).count();
    history_.push_back({restart_, epochs_, seconds, train_mse, validation});
    if (!std::isfinite(train_mse)) return Stop("the training error is not finite");
    if (validation < best_validation_) {
      best_validation_ = validation;
      best_train_ = train_mse;
      best_ = net_.Parameters();
      fails_ = 0;
    } else if (validating && ++fails_ >= options_.max_fail) {
      return Stop("validation MSE did not improve for " + std::to_string(options_.max_fail) +
                  " epochs");
    }
    if (options_.target_mse > 0.0 && train_mse <= options_.target_mse) {
      reached_target_ = true;
      return Stop("training MSE reached target_mse");
    }
    if (epochs_ >= options_.epochs) return Stop("reached the maximum of epochs");
    if (options_.time_limit > 0.0 && seconds >= options_.time_limit) {
      return Stop("reached the time limit");
    }
    last_ = Clock::now();
    return true;
  }
  bool Stop(std::string why) {
    stop_reason_ = std::move(why);
    return false;
  }
  // Puts the best weights seen back (the current ones when no epoch was better).
  void Restore() {
    if (best_.size() > 0) net_.SetParameters(best_);
  }

  int epochs() const { return epochs_; }
  // Seconds in the weight updates, without the evaluation that Epoch adds (LM's updates compute
  // the training error anyway).
  double update_seconds() const { return updates_; }
  double best_validation() const { return best_validation_; }
  double best_train() const { return best_train_; }
  bool reached_target() const { return reached_target_; }
  const std::string& stop_reason() const { return stop_reason_; }

 private:
  Network& net_;
  const TrainData& data_;
  const TrainOptions& options_;
  int restart_;
  Clock::time_point started_;
  std::vector<EpochRecord>& history_;
  Clock::time_point last_ = Clock::now();
  double updates_ = 0.0;
  int epochs_ = 0;
  int fails_ = 0;
  bool reached_target_ = false;
  double best_validation_ = HUGE_VAL;
  double best_train_ = HUGE_VAL;
  Eigen::VectorXd best_;
  std::string stop_reason_;
};

void LevenbergMarquardt(Network& net, const TrainData& data, const TrainOptions& options,
                        Run& run) {
  const Eigen::Index p = net.parameter_count();
  // Residuals in the order of the Jacobian's rows: sample by sample, output by output (the
  // column-major order of an outputs x N matrix).
  const auto residual = [&](const Eigen::MatrixXd& out) {
    Eigen::MatrixXd e = out - data.y;
    return e;
  };
  Eigen::MatrixXd error = residual(net.Forward(data.x));
  double cost = error.squaredNorm();
  double mu = options.mu;
  Eigen::MatrixXd jacobian, normal(p, p);
  Eigen::VectorXd gradient(p), step(p);
  Eigen::LDLT<Eigen::MatrixXd> solver(p);
  for (;;) {
    net.Jacobian(jacobian);  // at the weights of the last Forward on the training data
    normal.setZero();
    normal.selfadjointView<Eigen::Lower>().rankUpdate(jacobian.transpose());
    normal = normal.selfadjointView<Eigen::Lower>();
    gradient.noalias() =
        jacobian.transpose() * Eigen::Map<const Eigen::VectorXd>(error.data(), error.size());
    const Eigen::VectorXd theta = net.Parameters();
    bool accepted = false;
    while (!accepted) {
      Eigen::MatrixXd damped = normal;
      damped.diagonal().array() += mu;
      solver.compute(damped);
      step = solver.solve(-gradient);
      net.SetParameters(theta + step);
      Eigen::MatrixXd trial = residual(net.Forward(data.x));
      const double trial_cost = trial.squaredNorm();
      if (std::isfinite(trial_cost) && trial_cost < cost) {
        accepted = true;
        error = std::move(trial);
        cost = trial_cost;
        mu = std::max(mu * options.mu_decrease, 1e-20);
      } else {
        mu *= options.mu_increase;
        if (mu > options.mu_max) {
          net.SetParameters(theta);
          run.Stop("mu exceeded mu_max (no step lowers the error: a minimum)");
          return;
        }
      }
    }
    if (!run.Epoch(RawMse(error, data.output_scale))) return;
  }
}

void Bpea(Network& net, const TrainData& data, const TrainOptions& options, std::uint64_t seed,
          Run& run) {
  const Eigen::Index n = data.x.cols();
  std::vector<Eigen::Index> order(static_cast<std::size_t>(n));
  std::iota(order.begin(), order.end(), Eigen::Index{0});
  std::uint64_t state = seed;
  for (;;) {
    if (options.shuffle) Shuffle(order, state);
    for (const Eigen::Index k : order) {
      net.SampleStep(data.x.col(k).data(), data.y.col(k).data(), options.eta);
    }
    if (!run.Epoch()) return;  // the MSE at the weights the epoch ended with
  }
}

void Adam(Network& net, const TrainData& data, const TrainOptions& options, std::uint64_t seed,
          Run& run) {
  const Eigen::Index n = data.x.cols();
  const Eigen::Index p = net.parameter_count();
  std::vector<Eigen::Index> order(static_cast<std::size_t>(n));
  std::iota(order.begin(), order.end(), Eigen::Index{0});
  std::uint64_t state = seed;
  Eigen::VectorXd m = Eigen::VectorXd::Zero(p), v = Eigen::VectorXd::Zero(p), g(p);
  Eigen::VectorXd theta = net.Parameters();
  const auto batch = static_cast<Eigen::Index>(options.batch_size);
  Eigen::MatrixXd bx(data.x.rows(), batch), by(data.y.rows(), batch);
  double b1t = 1.0, b2t = 1.0;
  for (;;) {
    Shuffle(order, state);
    for (Eigen::Index start = 0; start < n; start += batch) {
      const Eigen::Index size = std::min(batch, n - start);
      bx.resize(Eigen::NoChange, size);
      by.resize(Eigen::NoChange, size);
      for (Eigen::Index c = 0; c < size; ++c) {
        bx.col(c) = data.x.col(order[static_cast<std::size_t>(start + c)]);
        by.col(c) = data.y.col(order[static_cast<std::size_t>(start + c)]);
      }
      const Eigen::MatrixXd e = net.Forward(bx) - by;
      net.Gradient(e, g);
      g /= static_cast<double>(size);
      b1t *= options.beta1;
      b2t *= options.beta2;
      m = options.beta1 * m + (1.0 - options.beta1) * g;
      v = options.beta2 * v + (1.0 - options.beta2) * g.cwiseAbs2();
      const double rate = options.learning_rate * std::sqrt(1.0 - b2t) / (1.0 - b1t);
      theta.array() -= rate * m.array() / (v.array().sqrt() + options.epsilon);
      net.SetParameters(theta);
    }
    if (!run.Epoch()) return;
  }
}

}  // namespace

TrainResult Train(Network& network, const TrainData& data, const TrainOptions& options) {
  if (const std::string problem = options.Problem(); !problem.empty()) {
    throw std::invalid_argument(problem);
  }
  const auto started = Clock::now();
  TrainResult result;
  double best = HUGE_VAL;
  Eigen::VectorXd kept;
  for (int r = 0; r < options.restarts; ++r) {
    Network net = network;
    const std::uint64_t seed = RestartSeed(options.seed, r);
    net.Initialize(seed);
    // The sample order's stream apart from the initial weights' stream.
    const std::uint64_t order_seed = RestartSeed(seed, -1);
    Run run(net, data, options, r, started, result.history);
    switch (options.algorithm) {
      case Algorithm::kLm: LevenbergMarquardt(net, data, options, run); break;
      case Algorithm::kBpea: Bpea(net, data, options, order_seed, run); break;
      case Algorithm::kAdam: Adam(net, data, options, order_seed, run); break;
    }
    run.Restore();
    result.epochs += run.epochs();
    result.update_seconds += run.update_seconds();
    if (run.best_validation() < best) {
      best = run.best_validation();
      kept = net.Parameters();
      result.best_restart = r;
      result.stop_reason = run.stop_reason();
      result.train_mse = run.best_train();
      result.validation_mse = run.best_validation();
    }
    const double seconds = std::chrono::duration<double>(Clock::now() - started).count();
    if (options.time_limit > 0.0 && seconds >= options.time_limit) break;
    if (run.reached_target()) break;  // no restart needed
  }
  if (kept.size() == 0) {  // no restart ran an epoch (an error from the first step on)
    result.stop_reason = "no epoch lowered the error";
    kept = network.Parameters();
  }
  network.SetParameters(kept);
  result.seconds = std::chrono::duration<double>(Clock::now() - started).count();
  return result;
}

}  // namespace fdi::mlp
