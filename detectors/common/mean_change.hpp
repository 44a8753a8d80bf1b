#pragma once

// What the detectors of a change in the mean of one channel (two_sided_cusum, page_hinkley, glr)
// share: the `input` and `target` keys (and `scale`, `restart` where they have them), and
// MeanChangeDetector, the base that owns the input, the in-control mean mu0, the standard
// deviation sigma and their calibration on fault-free data. mu0 is `target` when it is set, or
// the sample mean of the channel on the fault-free data; sigma is the value the detector was
// given, or the sample standard deviation of those data (RunningStats). Calibration needs at
// least 2 samples.
//
// Header-only: each plugin is one .cpp with its own registration line, and includes this file.

#include <optional>
#include <string>
#include <vector>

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

// A change detector on the mean of the channel `input`. It calibrates on fault-free data unless
// `target` is set and sigma is either not needed or given by a key. Once calibrated, it calls
// DoCalibrated, and calibration() is what that returned with samples, mean, mu0 and sigma.
class MeanChangeDetector : public ChangeDetector {
 protected:
  // `sigma_units`: keys are in units of sigma (unit()); `sigma_key`: the key that gives sigma
  // (> 0), for a detector that uses sigma whatever the units.
  // `keep_samples`: calibrate on the held-out fault-free rows in any case and keep them, in
  // order, for DoCalibrated (calibration_samples()); they are released after it.
  MeanChangeDetector(const Params& p, bool sigma_units, const char* sigma_key = nullptr,
                     bool keep_samples = false)
      : ChangeDetector(p),
        input_(DeclareInput(p.GetString("input"))),
        sigma_units_(sigma_units),
        keep_samples_(keep_samples) {
    have_target_ = p.Has("target");
    if (have_target_) mu0_ = p.GetDouble("target");
    have_sigma_ = sigma_key != nullptr && p.Has(sigma_key);
    if (have_sigma_) {
      sigma_ = p.GetDouble(sigma_key);
      if (!(sigma_ > 0.0)) {
        throw ConfigError(who() + ": key '" + sigma_key + "' = '" +
                          p.values().at(sigma_key).front() +
                          "' is not valid: expected a number > 0.");
      }
    }
    const bool needs_sigma = sigma_units || sigma_key != nullptr;
    if (keep_samples_) {
      CalibrateOnFaultFreeData(CalibrationRows::kHeldOut);
    } else if (!have_target_ || (needs_sigma && !have_sigma_)) {
      CalibrateOnFaultFreeData();
    }
  }

  InputSlot input() const { return input_; }
  double mu0() const { return mu0_; }
  double sigma() const { return sigma_; }
  // What keys in sigma units are multiplied by: sigma, or 1 in absolute units.
  double unit() const { return sigma_units_ ? sigma_ : 1.0; }
  // The sample standard deviation of the fault-free data (0 before calibration).
  double stddev() const { return stats_.stddev(); }
  // Whether sigma was given rather than calibrated.
  bool have_sigma() const { return have_sigma_; }
  // The fault-free samples observed, in order (with keep_samples, inside DoCalibrated).
  const std::vector<double>& calibration_samples() const { return samples_; }

 private:
  // Sets what depends on mu0 and sigma (and may refuse them with an Error); returns the
  // detector's own figures for calibration(). Called once calibrated; a detector's constructor
  // calls it too when there is nothing to calibrate.
  virtual nlohmann::json DoCalibrated() = 0;

  void DoObserveCalibration(std::span<const double> in) final {
    stats_.Add(in[input_]);
    if (keep_samples_) samples_.push_back(in[input_]);
  }
  nlohmann::json DoFinishCalibration() final {
    if (stats_.count() < 2) {
      throw Error(who() + ": calibration saw " + std::to_string(stats_.count()) +
                  " fault-free samples; it needs at least 2.");
    }
    if (!have_target_) mu0_ = stats_.mean();
    if (!have_sigma_) sigma_ = stats_.stddev();
    nlohmann::json figures = DoCalibrated();
    samples_ = {};
    figures["samples"] = stats_.count();
    figures["mean"] = stats_.mean();
    figures["mu0"] = mu0_;
    figures["sigma"] = sigma_;
    return figures;
  }

  InputSlot input_;
  bool sigma_units_;
  bool keep_samples_;
  bool have_target_ = false;
  bool have_sigma_ = false;
  double mu0_ = 0.0;
  double sigma_ = 0.0;
  RunningStats stats_;
  std::vector<double> samples_;
};

}  // namespace fdi::plugins::detail
