// page_hinkley: the two-sided Page-Hinkley test for a change in the mean of one channel
// (Hinkley 1971; Basseville and Nikiforov 1993, sect. 2.2). With s_i = x_i - mu0 - delta and
// t_i = -(x_i - mu0) - delta, over the samples i = 1..k since the last Reset (or restart):
//
//   U_k = sum_{i<=k} s_i,   ph+_k = U_k - min_{1<=i<=k} U_i         (an increase)
//   V_k = sum_{i<=k} t_i,   ph-_k = V_k - min_{1<=i<=k} V_i         (a decrease)
//
// active while max(ph+, ph-) > lambda. Since min_{1<=i<=k} U_i = min(min_{i<k} U_i, U_k),
//
//   ph+_1 = 0,   ph+_k = max(0, ph+_{k-1} + s_k)  (k >= 2),
//
// which is Page's CUSUM recursion g_k = max(0, g_{k-1} + s_k) started at g_1 = 0 instead of
// g_0 = 0 (two_sided_cusum). That recursion is what is computed: it equals U_k - min U_i in exact
// arithmetic, and unlike U_k, which falls by about delta a sample in control, it stays bounded, so
// no cancellation grows over a long run. mu0 is `target`, or the mean of the channel on fault-free
// data; with `scale = sigma`, delta and lambda are in units of the channel's fault-free standard
// deviation. With `restart`, both sums start over (no samples seen) after each detection.

#include <algorithm>
#include <cmath>

#include "../common/mean_change.hpp"
#include "fdi/plugin.hpp"

namespace fdi::plugins {

class PageHinkley final : public detail::MeanChangeDetector {
 public:
  static void DeclareParams(ParamSchema& s) {
    detail::DeclareInputAndTarget(s);
    s.Add("delta", 0.5, "input unit or sigma",
          "Tolerance delta subtracted from each deviation: half the smallest change to detect")
        .Min(0.0);
    s.Add("threshold", 5.0, "input unit or sigma", "Alarm threshold lambda").Min(1e-12);
    detail::DeclareScaleAndRestart(s, "Units of delta and threshold",
                                   "Start both tests over after each detection");
  }

  explicit PageHinkley(const Params& p)
      : MeanChangeDetector(p, detail::SigmaUnits(p)),
        delta_(p.GetDouble("delta")),
        threshold_(p.GetDouble("threshold")),
        restart_(p.GetBool("restart")),
        ph_pos_out_(DeclareOutput(section() + ".ph_pos")),
        ph_neg_out_(DeclareOutput(section() + ".ph_neg")),
        direction_out_(DeclareDirection()) {
    if (!needs_calibration()) DoCalibrated();
  }

 private:
  // delta and lambda in input units.
  nlohmann::json DoCalibrated() override {
    if (!(unit() > 0.0)) {
      throw Error(who() + ": the input is constant on the fault-free data (sigma = 0), so " +
                  "scale = sigma gives a zero threshold; use scale = absolute.");
    }
    delta_abs_ = delta_ * unit();
    lambda_ = threshold_ * unit();
    return {{"delta", delta_abs_}, {"threshold", lambda_}};
  }

  void DoReset() override {
    started_ = false;
    ph_pos_ = 0.0;
    ph_neg_ = 0.0;
  }

  bool DoUpdate(std::span<const double> in, std::span<double> out) override {
    const double e = in[input()] - mu0();
    if (started_) {
      ph_pos_ = std::max(0.0, ph_pos_ + e - delta_abs_);
      ph_neg_ = std::max(0.0, ph_neg_ - e - delta_abs_);
    } else {
      // One sample: U_1 - min U_1 = 0, whatever x_1 is.
      started_ = true;
      ph_pos_ = 0.0;
      ph_neg_ = 0.0;
    }
    out[ph_pos_out_] = ph_pos_;
    out[ph_neg_out_] = ph_neg_;
    const bool active = std::max(ph_pos_, ph_neg_) > lambda_;
    if (active) out[direction_out_] = ph_pos_ > lambda_ ? 1.0 : -1.0;
    if (active && restart_) DoReset();
    return active;
  }

  double delta_;
  double threshold_;
  bool restart_;
  OutputSlot ph_pos_out_;
  OutputSlot ph_neg_out_;
  OutputSlot direction_out_;
  double delta_abs_ = 0.0;
  double lambda_ = 0.0;
  // Run state: whether a sample was seen since Reset, and ph+_k, ph-_k.
  bool started_ = false;
  double ph_pos_ = 0.0;
  double ph_neg_ = 0.0;
};

}  // namespace fdi::plugins

FDI_PLUGIN(fdi::plugins::PageHinkley, "1.0.0",
           "Two-sided Page-Hinkley test for a change in mean of one channel (delta, lambda)")
