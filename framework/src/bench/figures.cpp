// The figures of a campaign per chain and fault type, and quantiles.

#include <algorithm>
#include <cmath>

#include "bench_text.hpp"
#include "fdi/bench.hpp"
#include "fdi/error.hpp"

namespace fdi {

using bench_text::kNaN;

double Quantile(std::vector<double> values, double q) {
  if (values.empty()) return kNaN;
  std::sort(values.begin(), values.end());
  const double position = q * static_cast<double>(values.size() - 1);
  const auto below = static_cast<std::size_t>(std::floor(position));
  const std::size_t above = std::min(below + 1, values.size() - 1);
  const double w = position - static_cast<double>(below);
  return values[below] + w * (values[above] - values[below]);
}

std::vector<BenchFigures> ComputeFigures(const BenchResults& results) {
  FDI_DEMAND(results.jobs.size() == results.chains.size() * results.runs.size(),
             "figures need every job (merge the shards first)");
  const std::size_t runs = results.runs.size();
  std::vector<std::string> faults;
  for (const auto& r : results.results) {
    for (const auto& e : r.metrics.episodes) {
      if (std::find(faults.begin(), faults.end(), e.fault) == faults.end())
        faults.push_back(e.fault);
    }
  }
  std::vector<BenchFigures> figures;
  for (std::size_t c = 0; c < results.chains.size(); ++c) {
    BenchFigures chain;
    chain.chain = results.chains[c].name;
    chain.runs = static_cast<std::int64_t>(runs);
    double fault_free = 0.0, blind = 0.0, duration = 0.0, compute = 0.0;
    std::int64_t samples = 0;
    for (std::size_t r = 0; r < runs; ++r) {
      const RunResult& run = results.results[c * runs + r];
      chain.false_alarms += run.metrics.false_alarms;
      fault_free += run.metrics.fault_free_s;
      blind += run.metrics.blind_time_s;
      duration += run.metrics.duration_s;
      samples += run.metrics.samples;
      compute += run.compute_seconds;
    }
    chain.fault_free_h = fault_free / 3600.0;
    chain.false_alarms_per_hour =
        fault_free > 0.0 ? static_cast<double>(chain.false_alarms) / chain.fault_free_h : kNaN;
    chain.blind_share = duration > 0.0 ? blind / duration : kNaN;
    chain.us_per_sample = samples > 0 ? 1e6 * compute / static_cast<double>(samples) : kNaN;
    bool any = false;
    for (const auto& fault : faults) {
      BenchFigures f = chain;
      f.fault = fault;
      std::vector<double> delays;
      std::int64_t isolated = 0, held = 0;
      for (std::size_t r = 0; r < runs; ++r) {
        for (const auto& e : results.results[c * runs + r].metrics.episodes) {
          if (e.fault != fault) continue;
          ++f.episodes;
          if (!e.detected) continue;
          ++f.detected;
          delays.push_back(e.delay_s);
          if (e.isolated_as == fault) ++isolated;
          if (e.held_share() >= kHeldShare) ++held;
        }
      }
      if (f.episodes == 0) continue;
      any = true;
      f.detection_rate = static_cast<double>(f.detected) / static_cast<double>(f.episodes);
      f.median_delay_s = Quantile(delays, 0.5);
      f.p90_delay_s = Quantile(delays, 0.9);
      f.isolation_accuracy =
          f.detected > 0 ? static_cast<double>(isolated) / static_cast<double>(f.detected) : kNaN;
      f.held_rate =
          f.detected > 0 ? static_cast<double>(held) / static_cast<double>(f.detected) : kNaN;
      figures.push_back(std::move(f));
    }
    if (!any) {
      chain.detection_rate = chain.median_delay_s = chain.p90_delay_s = kNaN;
      chain.isolation_accuracy = chain.held_rate = kNaN;
      figures.push_back(std::move(chain));
    }
  }
  return figures;
}

}  // namespace fdi
