// Test plugin, compiled into the chain test: a threshold that misbehaves from sample `at` on
// (counted from 0 after each Reset): limits out of order (`mode = swap`), or NaN in its own
// output `<section>.level` (`mode = nan`), so the checks on what stages write can be seen to hold.

#include <limits>

#include "fdi/plugin.hpp"

namespace {

class MisbehavingThreshold final : public fdi::Threshold {
 public:
  static void DeclareParams(fdi::ParamSchema& s) {
    s.Required("input", fdi::ParamType::kString, "", "Channel read (not used)");
    s.Add("at", 3, "samples", "First sample that misbehaves").Min(0);
    s.Add("mode", "swap", "", "swap: lo > hi; nan: <section>.level is NaN")
        .Choices({"swap", "nan"});
  }
  explicit MisbehavingThreshold(const fdi::Params& p)
      : Threshold(p), at_(p.GetInt("at")), nan_(p.GetString("mode") == "nan") {
    DeclareInput(p.GetString("input"));
    level_ = DeclareOutput(section() + ".level");
  }

 private:
  void DoReset() override { k_ = 0; }
  std::optional<fdi::Limits> DoEvaluate(std::span<const double>, std::span<double> out) override {
    const bool bad = k_++ >= at_;
    out[level_] = bad && nan_ ? std::numeric_limits<double>::quiet_NaN() : 0.0;
    return fdi::Limits{bad && !nan_ ? 2.0 : -1.0, 1.0};
  }
  std::int64_t at_;
  bool nan_;
  fdi::OutputSlot level_;
  std::int64_t k_ = 0;
};

}  // namespace

FDI_PLUGIN(MisbehavingThreshold, "0.1.0", "Test plugin: limits out of order or NaN")
