// difference: the residual r = measured - estimate (PAPER.md eq. 5), optionally the moving mean
// of the last `window` residuals (the mean of those available while fewer have arrived).

#include <vector>

#include "fdi/plugin.hpp"

namespace fdi::plugins {

class Difference final : public ResidualGenerator {
 public:
  static void DeclareParams(ParamSchema& s) {
    s.Required("measured", ParamType::kString, "", "The measured channel, e.g. U_m");
    s.Required("estimate", ParamType::kString, "", "The model's estimate of it, e.g. U_hat");
    s.Required("output", ParamType::kString, "", "The residual channel it writes, e.g. r_U");
    s.Add("window", 1, "samples", "Moving mean over this many residuals (1: none)").Min(1).Max(1e7);
  }

  explicit Difference(const Params& p)
      : ResidualGenerator(p), ring_(static_cast<std::size_t>(p.GetInt("window")), 0.0) {
    measured_ = DeclareInput(p.GetString("measured"));
    estimate_ = DeclareInput(p.GetString("estimate"));
    residual_ = DeclareOutput(p.GetString("output"));
  }

 private:
  void DoReset() override {
    std::fill(ring_.begin(), ring_.end(), 0.0);
    next_ = 0;
    count_ = 0;
    sum_ = 0.0;
  }

  void DoCompute(std::span<const double> in, std::span<double> out) override {
    const double r = in[measured_] - in[estimate_];
    if (ring_.size() == 1) {
      out[residual_] = r;
      return;
    }
    sum_ += r - ring_[next_];
    ring_[next_] = r;
    if (++next_ == ring_.size()) next_ = 0;
    if (count_ < ring_.size()) ++count_;
    if (next_ == 0) {
      // Once per window, sum afresh so rounding errors do not accumulate over long runs.
      sum_ = 0.0;
      for (const double v : ring_) sum_ += v;
    }
    out[residual_] = sum_ / static_cast<double>(count_);
  }

  InputSlot measured_;
  InputSlot estimate_;
  OutputSlot residual_;
  std::vector<double> ring_;
  std::size_t next_ = 0;
  std::size_t count_ = 0;
  double sum_ = 0.0;
};

}  // namespace fdi::plugins

FDI_PLUGIN(fdi::plugins::Difference, "1.0.0",
           "Residual: measured minus estimate, optionally its moving mean over N samples")
