// fixed_threshold: constant residual limits [lo, hi], or mu +- k sigma where mu and sigma are the
// mean and standard deviation of the residual on fault-free data (calibrated by the chain on the
// [train] data). Evaluates every sample.

#include <cmath>
#include <limits>
#include <optional>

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
      throw ConfigError(who() +
                        ": set either constant limits (lo and/or hi) or k (k sigma of the "
                        "fault-free residual), not " +
                        (constant ? "both." : "neither."));
    }
    if (constant) {
      limits_.lo = p.Has("lo") ? p.GetDouble("lo") : -std::numeric_limits<double>::infinity();
      limits_.hi = p.Has("hi") ? p.GetDouble("hi") : std::numeric_limits<double>::infinity();
      if (!(limits_.lo <= limits_.hi)) {
        throw ConfigError(who() + ": lo = " + parse::Format(limits_.lo) +
                          " exceeds hi = " + parse::Format(limits_.hi) + ".");
      }
    } else {
      if (!p.Has("residual")) {
        throw ConfigError(who() +
                          ": k needs 'residual = CHANNEL', the residual whose fault-free sigma "
                          "it scales.");
      }
      k_ = p.GetDouble("k");
      residual_ = DeclareInput(p.GetString("residual"));
      CalibrateOnFaultFreeData();
    }
  }

 private:
  std::optional<Limits> DoEvaluate(std::span<const double> /*in*/,
                                   std::span<double> /*out*/) override {
    return limits_;
  }

  // The mean and standard deviation of the fault-free residual.
  void DoObserveCalibration(std::span<const double> in) override { stats_.Add(in[residual_]); }
  nlohmann::json DoFinishCalibration() override {
    if (stats_.count() < 2) {
      throw Error(who() + ": calibration saw " + std::to_string(stats_.count()) +
                  " fault-free samples; it needs at least 2.");
    }
    const double sigma = stats_.stddev();
    limits_ = {stats_.mean() - k_ * sigma, stats_.mean() + k_ * sigma};
    return {{"samples", stats_.count()}, {"mean", stats_.mean()}, {"sigma", sigma}, {"k", k_},
            {"lo", limits_.lo},          {"hi", limits_.hi}};
  }

  Limits limits_;
  double k_ = 0.0;
  InputSlot residual_;
  RunningStats stats_;
};

}  // namespace fdi::plugins

FDI_PLUGIN(fdi::plugins::FixedThreshold, "1.0.0",
           "Constant residual limits, or mu +- k sigma of the fault-free residual")
