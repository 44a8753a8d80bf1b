// never_alarm: a change detector that is never active. It reads one channel, so that it is wired
// into a chain like any other detector, and ignores its value (NaN included). A baseline: as the
// `detector` of a [test.*] section it never alarms (detection rate 0, no false alarms); as one of
// its `gates` it never suspends the test.

#include "fdi/plugin.hpp"

namespace fdi::plugins {

class NeverAlarm final : public ChangeDetector {
 public:
  static void DeclareParams(ParamSchema& s) {
    s.Required("input", ParamType::kString, "", "The channel read (and ignored), e.g. a residual");
  }

  explicit NeverAlarm(const Params& p) : ChangeDetector(p) { DeclareInput(p.GetString("input")); }

 private:
  bool DoUpdate(std::span<const double> /*in*/, std::span<double> /*out*/) override {
    return false;
  }
};

}  // namespace fdi::plugins

FDI_PLUGIN(fdi::plugins::NeverAlarm, "1.0.0", "Baseline detector that is never active")
