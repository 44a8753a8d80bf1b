#pragma once

#include <cmath>
#include <cstdint>
#include <limits>

namespace fdi {

/// Running mean and variance of a stream (Welford 1962), in constant memory and without the
/// cancellation of sum-of-squares formulas; what calibrating stages accumulate on fault-free data.
class RunningStats {
 public:
  RunningStats() = default;
  /// The stats of `count` values of mean `mean` and sum of squared deviations `m2`.
  RunningStats(std::int64_t count, double mean, double m2) : count_(count), mean_(mean), m2_(m2) {}

  void Add(double x) {
    ++count_;
    const double delta = x - mean_;
    mean_ += delta / static_cast<double>(count_);
    m2_ += delta * (x - mean_);
  }

  /// Adds the values of `other` (Chan, Golub and LeVeque 1979): the stats of both streams
  /// joined, up to rounding.
  void Merge(const RunningStats& other) {
    if (other.count_ == 0) return;
    if (count_ == 0) {
      *this = other;
      return;
    }
    const auto n = static_cast<double>(count_ + other.count_);
    const double delta = other.mean_ - mean_;
    const double share = static_cast<double>(other.count_) / n;
    mean_ += delta * share;
    m2_ += other.m2_ + delta * delta * static_cast<double>(count_) * share;
    count_ += other.count_;
  }

  std::int64_t count() const { return count_; }
  double mean() const { return mean_; }
  /// The sum of squared deviations from the mean.
  double m2() const { return m2_; }
  /// The sample variance (divides by count - 1); NaN with fewer than two values.
  double variance() const {
    return count_ < 2 ? std::numeric_limits<double>::quiet_NaN()
                      : m2_ / static_cast<double>(count_ - 1);
  }
  double stddev() const { return std::sqrt(variance()); }

 private:
  std::int64_t count_ = 0;
  double mean_ = 0.0;
  double m2_ = 0.0;
};

}  // namespace fdi
