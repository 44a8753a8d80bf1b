#pragma once

// A threshold from a false-alarm budget: the level h that a detector statistic g (a CUSUM sum)
// crosses on fault-free data at most `per_hour` times an hour.
//
// On the fault-free samples, g is run without a threshold; each excursion (g leaves 0 and comes
// back) has a peak, and at threshold h the detector alarms about once per excursion whose peak
// exceeds h. Where the data hold at least kTail + 1 such peaks per budgeted alarm, h is read off
// the peaks directly. Rarer rates are extrapolated: above a level u, the peaks of a CUSUM's
// excursions are close to exponential (Siegmund 1985, for light-tailed increments), so with the
// kTail largest peaks over u, the decay rate is omega = kTail / sum(peak - u) (its maximum
// likelihood estimate), the rate at u is lambda_u = kTail / hours, and
// h = u + ln(lambda_u / per_hour) / omega_low, with omega_low the one-sided 95 % lower bound of
// omega (omega / its estimate is Gamma(kTail, 1 / kTail)): a tail fitted too steep by chance
// would otherwise put h too low, and the budget would not hold.
//
// Header-only: each plugin is one .cpp with its own registration line, and includes this file.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "fdi/error.hpp"
#include "fdi/params.hpp"

namespace fdi::plugins::detail {

inline constexpr std::size_t kTail = 50;

struct BudgetThreshold {
  double threshold = 0.0;
  nlohmann::json figures;
};

// `peaks`: the excursion peaks of the statistic over `hours` of fault-free data; `who` names the
// stage in errors.
inline BudgetThreshold ThresholdFromPeaks(std::vector<double> peaks, double hours, double per_hour,
                                          const std::string& who) {
  if (peaks.size() < kTail + 1) {
    throw Error(who + ": a false-alarm budget needs at least " + std::to_string(kTail + 1) +
                " excursions of the statistic on the fault-free data; " + parse::Format(hours) +
                " h gave " + std::to_string(peaks.size()) +
                ": calibrate on more fault-free hours ([train] calibrate_on) or lower the drift.");
  }
  std::sort(peaks.begin(), peaks.end(), std::greater<>());
  BudgetThreshold out;
  const double allowed = per_hour * hours;  // alarms the budget allows on these data
  nlohmann::json f = {
      {"false_alarms_per_hour", per_hour}, {"hours", hours}, {"excursions", peaks.size()}};
  if (allowed >= static_cast<double>(kTail)) {
    // Enough exceedances in the data themselves: the level that floor(allowed) peaks exceed.
    const auto rank = std::min(static_cast<std::size_t>(allowed), peaks.size() - 1);
    out.threshold = peaks[rank];
    f["method"] = "empirical";
  } else {
    const double u = peaks[kTail];
    double excess = 0.0;
    for (std::size_t i = 0; i < kTail; ++i) excess += peaks[i] - u;
    if (!(excess > 0.0)) {
      throw Error(who + ": the " + std::to_string(kTail) +
                  " largest excursions of the statistic on the fault-free data are equal; "
                  "their tail cannot be fitted.");
    }
    const double omega = static_cast<double>(kTail) / excess;
    // omega / its estimate is Gamma(kTail, 1 / kTail): its one-sided 95 % lower bound.
    const double omega_low = omega * (1.0 - 1.645 / std::sqrt(static_cast<double>(kTail)));
    const double rate_u = static_cast<double>(kTail) / hours;
    out.threshold = u + std::log(rate_u / per_hour) / omega_low;
    f["method"] = "exponential tail";
    f["tail_level"] = u;
    f["tail_rate_per_hour"] = rate_u;
    f["tail_decay"] = omega;
    f["tail_decay_low"] = omega_low;
    // How far the rate is extrapolated beyond what the data show.
    f["extrapolation"] = rate_u / per_hour;
  }
  std::int64_t above = 0;
  for (const double p : peaks) above += p > out.threshold;
  f["excursions_above_threshold"] = above;
  out.figures = std::move(f);
  return out;
}

// The excursion peaks of g+ and g- of a two-sided CUSUM with drift nu on x - mu0.
inline std::vector<double> CusumPeaks(const std::vector<double>& x, double mu0, double nu) {
  std::vector<double> peaks;
  double gp = 0.0, gn = 0.0, peak_p = 0.0, peak_n = 0.0;
  for (const double v : x) {
    const double e = v - mu0;
    gp = std::max(0.0, gp + e - nu);
    gn = std::max(0.0, gn - e - nu);
    if (gp > 0.0) {
      peak_p = std::max(peak_p, gp);
    } else if (peak_p > 0.0) {
      peaks.push_back(peak_p);
      peak_p = 0.0;
    }
    if (gn > 0.0) {
      peak_n = std::max(peak_n, gn);
    } else if (peak_n > 0.0) {
      peaks.push_back(peak_n);
      peak_n = 0.0;
    }
  }
  if (peak_p > 0.0) peaks.push_back(peak_p);
  if (peak_n > 0.0) peaks.push_back(peak_n);
  return peaks;
}

}  // namespace fdi::plugins::detail
