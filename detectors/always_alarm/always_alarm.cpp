// always_alarm: a change detector that is active at every sample. It reads one channel, so that
// it is wired into a chain like any other detector, and ignores its value (NaN included). A
// baseline: as the `detector` of a [test.*] section it alarms at every sample it judges, fault or
// no fault (detection rate 1); as one of its `gates` it suspends the test for good.

#include "fdi/plugin.hpp"

namespace fdi::plugins {

class AlwaysAlarm final : public ChangeDetector {
 public:
  static void DeclareParams(ParamSchema& s) {
    s.Required("input", ParamType::kString, "", "The channel read (and ignored), e.g. a residual");
  }

  explicit AlwaysAlarm(const Params& p) : ChangeDetector(p) { DeclareInput(p.GetString("input")); }

 private:
  bool DoUpdate(std::span<const double> /*in*/, std::span<double> /*out*/) override { return true; }
};

}  // namespace fdi::plugins

FDI_PLUGIN(fdi::plugins::AlwaysAlarm, "1.0.0", "Baseline detector that is active at every sample")
