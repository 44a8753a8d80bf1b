#pragma once

#include <cmath>
#include <cstdint>
#include <limits>

namespace fdi {

/// Running mean and variance of a stream (Welford 1962), in constant memory and without the
/// cancellation of sum-of-squares formulas; what calibrating stages accumulate on fault-free data.
class RunningStats {
 public:
  void Add(double x) {
    ++count_;
    const double delta = x - mean_;
    mean_ += delta / static_cast<double>(count_);
    m2_ += delta * (x - mean_);
  }

  std::int64_t count() const { return count_; }
  double mean() const { return mean_; }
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
