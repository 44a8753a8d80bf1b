// level_alarm: a change detector that is active while |x - center| > limit. An example of a
// plugin written outside the fdi tree: one class, one registration line.

#include <cmath>

#include <fdi/plugin.hpp>

namespace {

class LevelAlarm final : public fdi::ChangeDetector {
 public:
  static void DeclareParams(fdi::ParamSchema& s) {
    s.Required("input", fdi::ParamType::kString, "", "The channel watched");
    s.Add("center", 0.0, "input unit", "The level the channel should stay near");
    s.Add("limit", 1.0, "input unit", "Active while |input - center| exceeds this").Min(0.0);
  }

  explicit LevelAlarm(const fdi::Params& p)
      : ChangeDetector(p),
        x_(DeclareInput(p.GetString("input"))),
        distance_(DeclareOutput(section() + ".distance")),
        center_(p.GetDouble("center")),
        limit_(p.GetDouble("limit")) {}

 private:
  bool DoUpdate(std::span<const double> in, std::span<double> out) override {
    out[distance_] = std::abs(in[x_] - center_);
    return out[distance_] > limit_;
  }

  fdi::InputSlot x_;
  fdi::OutputSlot distance_;
  double center_;
  double limit_;
};

}  // namespace

FDI_PLUGIN(LevelAlarm, "1.0.0", "Active while |input - center| > limit (out-of-tree example)")
