// fixed_threshold: constant residual limits [lo, hi], or mu +- k sigma where mu and sigma are the
// mean and standard deviation of the residual on fault-free data (calibrated by the chain on the
// [train] data). Evaluates every sample.

#include <cmath>
#include <limits>

#include "fdi/plugin.hpp"
#include "fdi/running_stats.hpp"

namespace fdi::plugins {

class FixedThreshold final : public Threshold {
 public:
  static void DeclareParams(ParamSchema& s) {
    s.Optional("lo", ParamType::kDouble, "residual unit", "Constant lower limit");
    s.Optional("hi", ParamType::kDouble, "residual unit", "Constant upper limit");
    s.Optional("k", ParamType::kDouble, "1",
               "Limits mu +- k sigma of the residual on fault-free data (instead of lo/hi)")
        .Min(0.0);
    s.Optional("residual", ParamType::kString, "",
               "The residual channel whose fault-free sigma k scales (needed with k)");
  }

  explicit FixedThreshold(const Params& p) : Threshold(p) {
    const bool constant = p.Has("lo") || p.Has("hi");
    if (constant == p.Has("k")) {
      throw ConfigError("[" + section() +
                        "] (plugin fixed_threshold): set either constant limits (lo and/or hi) "
                        "or k (k sigma of the fault-free residual), not " +
                        (constant ? "both." : "neither."));
    }
    if (constant) {
      lo_ = p.Has("lo") ? p.GetDouble("lo") : -std::numeric_limits<double>::infinity();
      hi_ = p.Has("hi") ? p.GetDouble("hi") : std::numeric_limits<double>::infinity();
      if (!(lo_ <= hi_)) {
        throw ConfigError("[" + section() + "] (plugin fixed_threshold): lo = " +
                          parse::Format(lo_) + " exceeds hi = " + parse::Format(hi_) + ".");
      }
      calibrated_ = true;
    } else {
      if (!p.Has("residual")) {
        throw ConfigError("[" + section() +
                          "] (plugin fixed_threshold): k needs 'residual = CHANNEL', the residual "
                          "whose fault-free sigma it scales.");
      }
      k_ = p.GetDouble("k");
      DeclareInput(p.GetString("residual"));
    }
  }

 private:
  bool DoEvaluate(std::span<const double> /*in*/, std::span<double> out) override {
    out[0] = lo_;
    out[1] = hi_;
    return true;
  }

  // The mean and standard deviation of the fault-free residual.
  bool DoNeedsCalibration() const override { return !calibrated_; }
  void DoObserveCalibration(std::span<const double> in) override { stats_.Add(in[0]); }
  void DoFinishCalibration() override {
    if (stats_.count() < 2) {
      throw Error("[" + section() + "] (plugin fixed_threshold): calibration saw " +
                  std::to_string(stats_.count()) + " fault-free samples; it needs at least 2.");
    }
    sigma_ = stats_.stddev();
    lo_ = stats_.mean() - k_ * sigma_;
    hi_ = stats_.mean() + k_ * sigma_;
    calibrated_ = true;
  }
  nlohmann::json DoCalibration() const override {
    if (stats_.count() == 0) return {};
    return {{"samples", stats_.count()},
            {"mean", stats_.mean()},
            {"sigma", sigma_},
            {"k", k_},
            {"lo", lo_},
            {"hi", hi_}};
  }

  double lo_ = 0.0;
  double hi_ = 0.0;
  double k_ = 0.0;
  bool calibrated_ = false;
  RunningStats stats_;
  double sigma_ = 0.0;
};

}  // namespace fdi::plugins

FDI_PLUGIN(fdi::plugins::FixedThreshold, "1.0.0",
           "Constant residual limits, or mu +- k sigma of the fault-free residual")
