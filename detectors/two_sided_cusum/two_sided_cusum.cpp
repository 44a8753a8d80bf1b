// two_sided_cusum: Page's two-sided CUSUM for a change in the mean of one channel.
//
//   g+_k = max(0, g+_{k-1} + (x_k - mu0) - nu),   g-_k = max(0, g-_{k-1} - (x_k - mu0) - nu),
//
// active while max(g+, g-) > h (Basseville and Nikiforov 1993, sect. 2.2). mu0 is `target`, or
// the mean of the channel on fault-free data when `target` is not set. With `scale = sigma`,
// drift nu and threshold h are in units of the channel's fault-free standard deviation. With
// `restart`, both sums return to 0 after each detection (one active sample per detection).
// With `false_alarms_per_hour`, h is calibrated instead: the level the sums cross that often on
// the held-out fault-free data (false_alarm_budget.hpp).

#include <algorithm>
#include <cmath>

#include "../common/false_alarm_budget.hpp"
#include "../common/mean_change.hpp"
#include "fdi/plugin.hpp"

namespace fdi::plugins {

class TwoSidedCusum final : public detail::MeanChangeDetector {
 public:
  static void DeclareParams(ParamSchema& s) {
    detail::DeclareInputAndTarget(s);
    s.Add("drift", 0.5, "input unit or sigma", "Drift nu: half the smallest change to detect")
        .Min(0.0);
    s.Add("threshold", 5.0, "input unit or sigma", "Alarm threshold h").Min(1e-12);
    s.Optional("false_alarms_per_hour", ParamType::kDouble, "1/h",
               "Calibrate h instead of `threshold`: the level the sums cross this often per "
               "hour on the held-out fault-free data (tail extrapolation below what the data "
               "show)")
        .Min(1e-12);
    detail::DeclareScaleAndRestart(s, "Units of drift and threshold",
                                   "Restart both sums at 0 after each detection");
  }

  explicit TwoSidedCusum(const Params& p)
      : MeanChangeDetector(p, detail::SigmaUnits(p), nullptr, p.Has("false_alarms_per_hour")),
        budget_(p.Has("false_alarms_per_hour") ? p.GetDouble("false_alarms_per_hour") : 0.0),
        drift_(p.GetDouble("drift")),
        threshold_(p.GetDouble("threshold")),
        restart_(p.GetBool("restart")),
        g_pos_out_(DeclareOutput(section() + ".g_pos")),
        g_neg_out_(DeclareOutput(section() + ".g_neg")),
        direction_out_(DeclareDirection()) {
    if (!needs_calibration()) DoCalibrated();
  }

 private:
  // nu and h in input units.
  nlohmann::json DoCalibrated() override {
    nu_ = drift_ * unit();
    if (budget_ > 0.0) {
      const double hours =
          static_cast<double>(calibration_samples().size()) * sample_period() / 3600.0;
      FDI_DEMAND(hours > 0.0, "a budget is calibrated after Prepare, on samples");
      detail::BudgetThreshold b = detail::ThresholdFromPeaks(
          detail::CusumPeaks(calibration_samples(), mu0(), nu_), hours, budget_, who());
      h_ = b.threshold;
      b.figures["drift"] = nu_;
      b.figures["threshold"] = h_;
      return b.figures;
    }
    h_ = threshold_ * unit();
    return {{"drift", nu_}, {"threshold", h_}};
  }

  void DoReset() override {
    g_pos_ = 0.0;
    g_neg_ = 0.0;
  }

  bool DoUpdate(std::span<const double> in, std::span<double> out) override {
    const double e = in[input()] - mu0();
    g_pos_ = std::max(0.0, g_pos_ + e - nu_);
    g_neg_ = std::max(0.0, g_neg_ - e - nu_);
    out[g_pos_out_] = g_pos_;
    out[g_neg_out_] = g_neg_;
    const bool active = std::max(g_pos_, g_neg_) > h_;
    if (active) out[direction_out_] = g_pos_ > h_ ? 1.0 : -1.0;
    if (active && restart_) DoReset();
    return active;
  }

  double budget_;  // false alarms per hour, 0: h from `threshold`
  double drift_;
  double threshold_;
  bool restart_;
  OutputSlot g_pos_out_;
  OutputSlot g_neg_out_;
  OutputSlot direction_out_;
  double nu_ = 0.0;
  double h_ = 0.0;
  double g_pos_ = 0.0;
  double g_neg_ = 0.0;
};

}  // namespace fdi::plugins

FDI_PLUGIN(fdi::plugins::TwoSidedCusum, "1.1.0",
           "Page's two-sided CUSUM for a change in mean of one channel (drift, threshold)")
