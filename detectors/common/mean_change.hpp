#pragma once

// What the detectors of a change in the mean of one channel (two_sided_cusum, page_hinkley, glr)
// share: the `input` and `target` keys (and `scale`, `restart` where they have them), and the
// calibration of the in-control mean mu0 on fault-free data. mu0 is `target` when it is set, or
// the sample mean of the channel on the fault-free data; the calibration keeps the mean and the
// sample standard deviation of those data (RunningStats) and needs at least 2 of them.
//
// Header-only: each plugin is one .cpp with its own registration line, and includes this file.

#include <string>
#include <string_view>

#include "fdi/plugin.hpp"
#include "fdi/running_stats.hpp"

namespace fdi::plugins::detail {

// `input`, the channel watched, and `target`, the optional in-control mean mu0.
inline void DeclareInputAndTarget(ParamSchema& s) {
  s.Required("input", ParamType::kString, "", "The channel watched, e.g. a residual r_U");
  s.Optional("target", ParamType::kDouble, "input unit",
             "In-control mean mu0 (default: its mean on fault-free data)");
}

// `scale`, the units (absolute or sigma) of the keys named in `help`, and `restart`.
inline void DeclareScaleAndRestart(ParamSchema& s, const char* scale_help,
                                   const char* restart_help) {
  s.Add("scale", "absolute", "", scale_help).Choices({"absolute", "sigma"});
  s.Add("restart", false, "", restart_help);
}

// Whether `scale = sigma`.
inline bool SigmaUnits(const Params& p) {
  return p.GetString("scale") == "sigma";
}

// The prefix of the plugin's messages: "[section] (plugin name)".
inline std::string Who(const std::string& section, std::string_view plugin) {
  return "[" + section + "] (plugin " + std::string(plugin) + ")";
}

// The in-control mean mu0 (`target`, or the mean on fault-free data) and the statistics of the
// fault-free data it is calibrated on.
class MeanCalibration {
 public:
  explicit MeanCalibration(const Params& p) {
    if (p.Has("target")) {
      mu0_ = p.GetDouble("target");
      have_target_ = true;
    }
  }

  void Observe(double x) { stats_.Add(x); }

  // Throws the Error `who`: calibration saw n fault-free samples; ..., when n < 2.
  void RequireSamples(const std::string& who) const {
    if (stats_.count() < 2) {
      throw Error(who + ": calibration saw " + std::to_string(stats_.count()) +
                  " fault-free samples; it needs at least 2.");
    }
  }

  // mu0 = the mean of the fault-free data, unless `target` set it.
  void ResolveMu0() {
    if (!have_target_) mu0_ = stats_.mean();
  }

  // {} before any calibration sample; else `extra` with samples, mean and mu0 added.
  nlohmann::json Json(nlohmann::json extra) const {
    if (stats_.count() == 0) return {};
    extra["samples"] = stats_.count();
    extra["mean"] = stats_.mean();
    extra["mu0"] = mu0_;
    return extra;
  }

  bool have_target() const { return have_target_; }
  double mu0() const { return mu0_; }
  const RunningStats& stats() const { return stats_; }

 private:
  bool have_target_ = false;
  double mu0_ = 0.0;
  RunningStats stats_;
};

}  // namespace fdi::plugins::detail
