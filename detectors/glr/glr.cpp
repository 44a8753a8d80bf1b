// glr: the window-limited generalised likelihood ratio test for a change in the mean of a
// Gaussian channel with known in-control mean mu0 and standard deviation sigma (Willsky and Jones
// 1976; Basseville and Nikiforov 1993, sect. 2.4.3; the window after Lai 1995). The change time j
// and the new mean are unknown; maximising the log-likelihood ratio over the new mean gives the
// sample mean of x_j..x_k, and over j in the last W samples
//
//   g_k = max_{k-W < j <= k} (k - j + 1) (mean(x_j..x_k) - mu0)^2 / (2 sigma^2)
//       = max_{1 <= n <= min(W, N_k)} S_n^2 / (2 sigma^2 n),   S_n = sum of the last n (x_i - mu0),
//
// N_k being the samples seen since Reset (or restart). Active while g_k > h. The last W values of
// x - mu0 are kept in a ring, and each sample adds them up again from the newest backward, so the
// S_n are exact sums of at most W terms (O(W) a sample, no running sum to drift over a long run,
// and an outlier leaves no trace once it is out of the window). mu0 and sigma are `target` and
// `sigma`, or the mean and standard deviation of the channel on fault-free data. With `restart`,
// the window empties after each detection.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include "../common/mean_change.hpp"
#include "fdi/plugin.hpp"

namespace fdi::plugins {

class Glr final : public detail::MeanChangeDetector {
 public:
  static void DeclareParams(ParamSchema& s) {
    detail::DeclareInputAndTarget(s);
    s.Optional("sigma", ParamType::kDouble, "input unit",
               "In-control standard deviation (> 0; default: its value on fault-free data)");
    s.Add("window", 100, "samples", "Change times considered: the last W samples").Min(1).Max(1e6);
    s.Add("threshold", 10.0, "1", "Alarm threshold h on the log-likelihood ratio g").Min(1e-12);
    s.Add("restart", false, "", "Empty the window after each detection");
  }

  explicit Glr(const Params& p)
      : MeanChangeDetector(p, /*sigma_units=*/false, "sigma"),
        window_(static_cast<std::size_t>(p.GetInt("window"))),
        threshold_(p.GetDouble("threshold")),
        restart_(p.GetBool("restart")),
        g_out_(DeclareOutput(section() + ".g")),
        direction_out_(DeclareDirection()),
        ring_(window_, 0.0),
        inv_n_(window_) {
    for (std::size_t n = 1; n <= window_; ++n) inv_n_[n - 1] = 1.0 / static_cast<double>(n);
    if (have_sigma()) DoCalibrated();
  }

 private:
  nlohmann::json DoCalibrated() override {
    if (!(sigma() > 0.0)) {
      throw Error(who() + ": the input is constant on the fault-free data (sigma = 0); " +
                  "set sigma.");
    }
    inv_two_variance_ = 1.0 / (2.0 * sigma() * sigma());
    return {{"stddev", stddev()}};
  }

  void DoReset() override {
    next_ = 0;
    count_ = 0;
  }

  bool DoUpdate(std::span<const double> in, std::span<double> out) override {
    ring_[next_] = in[input()] - mu0();
    next_ = next_ + 1 == window_ ? 0 : next_ + 1;
    count_ = std::min(count_ + 1, window_);
    // S_n over the last n samples, newest first: n = 1 is ring_[next_ - 1].
    double sum = 0.0;
    double best = 0.0;
    double best_sum = 0.0;  // its sign is the direction of the most likely change
    std::size_t i = next_;
    for (std::size_t n = 0; n < count_; ++n) {
      i = (i == 0 ? window_ : i) - 1;
      sum += ring_[i];
      const double score = sum * sum * inv_n_[n];
      if (score > best) {
        best = score;
        best_sum = sum;
      }
    }
    const double g = best * inv_two_variance_;
    out[g_out_] = g;
    const bool active = g > threshold_;
    if (active) out[direction_out_] = best_sum > 0.0 ? 1.0 : -1.0;
    if (active && restart_) DoReset();
    return active;
  }

  std::size_t window_;
  double threshold_;
  bool restart_;
  OutputSlot g_out_;
  OutputSlot direction_out_;
  double inv_two_variance_ = 0.0;
  // Run state: the last min(W, N_k) values of x - mu0, in a ring whose next slot is next_.
  std::vector<double> ring_;
  std::size_t next_ = 0;
  std::size_t count_ = 0;
  std::vector<double> inv_n_;  // 1 / n for n = 1..W
};

}  // namespace fdi::plugins

FDI_PLUGIN(fdi::plugins::Glr, "1.0.0",
           "Window-limited GLR for a change in mean of a Gaussian channel (window, threshold)")
