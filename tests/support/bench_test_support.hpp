#pragma once

// Helpers shared by the tests of `fdi bench`: the built-in plugins, ship chains on a linear
// model of the speed with their training and test scenarios, and confusion matrices as text.

#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "fdi/bench.hpp"
#include "fdi/loader.hpp"
#include "fdi_test_support.hpp"

namespace fdi::test {

inline const PluginLoader& Loader() {
  static const PluginLoader loader = PluginLoader::BuiltIn();
  return loader;
}

// A ship chain with a linear model of the speed (fast to train), judged by fixed limits and by a
// CUSUM, or by a dummy.
inline std::string ShipChain(const std::filesystem::path& dir, const std::string& judge) {
  return "[plant]\nplugin = ship_propulsion\nscenario = test.ini\n"
         "[data.train]\nplugin = ship_propulsion\nscenario = train.ini\n"
         "[train]\ndata = data.train\n"
         "[model.speed]\nplugin = linear\ninputs = theta_m Y_m U_m[-25]\ntarget = U_m\n"
         "output = U_hat\nfile = " +
         (dir / "unused.json").string() +
         "\n"
         "[residual.speed]\nplugin = difference\nmeasured = U_m\nestimate = U_hat\noutput = r_U\n"
         "window = 20\n" +
         judge + "[run]\ngrace = 30\n";
}

inline const char* const kFixedJudge =
    "[threshold.fixed]\nplugin = fixed_threshold\nk = 5\nresidual = r_U\n"
    "[test.speed]\nresidual = r_U\nthreshold = threshold.fixed\nfaults = engine_gain\n";
inline const char* const kCusumJudge =
    "[detector.cusum]\nplugin = two_sided_cusum\ninput = r_U\nscale = sigma\nthreshold = 30\n"
    "[test.speed]\nresidual = r_U\ndetector = detector.cusum\nfaults = engine_gain\n";

// Random lever; a gain fault whose time the scenario fixes; the run seed draws the noise and the
// profile.
inline void WriteShipScenarios(const std::filesystem::path& dir) {
  WriteText(dir / "train.ini",
            "[scenario]\nduration = 3000\nmode = combinator\ninitial_lever = 0.7\n"
            "lever = random\nlever_levels = 0.4 0.95\nlever_dwell = 200 500\nseed = 11\n");
  WriteText(dir / "test.ini",
            "[scenario]\nduration = 1500\nmode = combinator\ninitial_lever = 0.7\n"
            "lever = random\nlever_levels = 0.5 0.95\nlever_dwell = 200 500\nseed = 12\n"
            "fault = engine_gain 700 400 -0.25\n");
}

// Every chain's confusion matrix as text (a mismatch shows the chains side by side).
inline std::string ConfusionText(const std::vector<BenchConfusion>& confusion) {
  std::ostringstream text;
  for (const auto& m : confusion) {
    text << m.chain << "\n";
    PrintConfusionTable(text, m);
  }
  return text.str();
}

// Every figure of the sensitivity tables, each double with all its digits.
inline std::string SensitivityText(const std::vector<BenchSensitivity>& sensitivity) {
  std::ostringstream text;
  text.precision(17);
  for (const auto& s : sensitivity) {
    text << s.chain << "\n";
    for (const auto& r : s.residuals) text << " " << r;
    for (const auto n : s.fault_free_samples) text << " " << n;
    for (std::size_t f = 0; f < s.faults.size(); ++f) {
      text << "\n" << s.faults[f];
      for (std::size_t j = 0; j < s.residuals.size(); ++j)
        text << " " << s.shift_sigma[f][j] << " " << s.samples[f][j];
    }
    text << "\n";
  }
  return text.str();
}

}  // namespace fdi::test
