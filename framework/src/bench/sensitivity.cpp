// The sensitivity of each chain's judged residuals to each fault (their mean shift during the
// fault's episodes, in fault-free standard deviations), and its place in the report: bench.md,
// sensitivity.csv and bench.json.

#include "sensitivity.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "bench_text.hpp"
#include "fdi/error.hpp"
#include "fdi/io.hpp"

namespace fdi {

namespace {

using bench_text::CsvField;
using bench_text::Full;
using bench_text::kNaN;

// The moments of `fault` in `m`; empty ones appended when `m` has none.
RunningStats& FaultStats(ResidualMoments& m, const std::string& fault) {
  const auto it = std::find_if(m.faults.begin(), m.faults.end(),
                               [&](const auto& f) { return f.first == fault; });
  if (it != m.faults.end()) return it->second;
  return m.faults.emplace_back(fault, RunningStats()).second;
}

// The moments of chain c's residuals, its runs merged in job order.
std::vector<ResidualMoments> ChainMoments(const BenchResults& results, std::size_t c) {
  std::vector<ResidualMoments> merged;
  const std::size_t runs = results.runs.size();
  for (std::size_t r = 0; r < runs; ++r) {
    for (const ResidualMoments& run : results.results[c * runs + r].metrics.residuals) {
      auto into = std::find_if(merged.begin(), merged.end(), [&](const ResidualMoments& m) {
        return m.residual == run.residual;
      });
      if (into == merged.end())
        into = merged.insert(merged.end(), ResidualMoments{run.residual, {}, {}});
      into->fault_free.Merge(run.fault_free);
      for (const auto& [fault, stats] : run.faults) FaultStats(*into, fault).Merge(stats);
    }
  }
  return merged;
}

double Shift(const RunningStats& in_fault, const RunningStats& fault_free) {
  const double sigma = fault_free.stddev();
  if (in_fault.count() == 0 || !(sigma > 0.0) || !std::isfinite(sigma)) return kNaN;
  return (in_fault.mean() - fault_free.mean()) / sigma;
}

// "+8.1", "-0.3"; "-" for NaN.
std::string Sigmas(double shift) {
  if (std::isnan(shift)) return "-";
  char text[32];
  std::snprintf(text, sizeof text, "%+.1f", std::abs(shift) < 0.05 ? 0.0 : shift);
  return text;
}

}  // namespace

std::vector<BenchSensitivity> ComputeSensitivity(const BenchResults& results) {
  FDI_DEMAND(results.jobs.size() == results.chains.size() * results.runs.size(),
             "the sensitivity tables need every job (merge the shards first)");
  std::vector<BenchSensitivity> out;
  for (std::size_t c = 0; c < results.chains.size(); ++c) {
    std::vector<ResidualMoments> moments = ChainMoments(results, c);
    BenchSensitivity s;
    s.chain = results.chains[c].name;
    for (const ResidualMoments& m : moments) {
      s.residuals.push_back(m.residual);
      s.fault_free_samples.push_back(m.fault_free.count());
      for (const auto& fault : m.faults) s.faults.push_back(fault.first);
    }
    std::sort(s.faults.begin(), s.faults.end());
    s.faults.erase(std::unique(s.faults.begin(), s.faults.end()), s.faults.end());
    for (const std::string& fault : s.faults) {
      std::vector<double> shifts;
      std::vector<std::int64_t> samples;
      for (ResidualMoments& m : moments) {
        const RunningStats& in_fault = FaultStats(m, fault);
        shifts.push_back(Shift(in_fault, m.fault_free));
        samples.push_back(in_fault.count());
      }
      s.shift_sigma.push_back(std::move(shifts));
      s.samples.push_back(std::move(samples));
    }
    out.push_back(std::move(s));
  }
  return out;
}

namespace sensitivity_report {

std::string Markdown(const std::vector<BenchSensitivity>& sensitivity) {
  std::ostringstream md;
  md << "\n## Sensitivity\n\nHow far each judged residual (columns) moves during each fault "
        "(rows): its mean inside the fault's episodes minus its fault-free mean, in fault-free "
        "standard deviations, over all the chain's runs. Fault-free samples are those the false "
        "alarms count (outside episodes and their grace periods); warm-up is left out, samples "
        "with a gate closed count. `-`: no samples in the fault's episodes.\n";
  for (const auto& s : sensitivity) {
    md << "\n### " << s.chain << "\n\n";
    if (s.residuals.empty() || s.faults.empty()) {
      md << (s.residuals.empty() ? "No judged residual.\n" : "No fault.\n");
      continue;
    }
    md << "| fault |";
    for (const auto& r : s.residuals) md << " " << r << " |";
    md << "\n| --- |";
    for (std::size_t j = 0; j < s.residuals.size(); ++j) md << " ---: |";
    md << "\n";
    for (std::size_t f = 0; f < s.faults.size(); ++f) {
      md << "| " << s.faults[f] << " |";
      for (const double shift : s.shift_sigma[f]) md << " " << Sigmas(shift) << " |";
      md << "\n";
    }
  }
  return md.str();
}

nlohmann::json Json(const std::vector<BenchSensitivity>& sensitivity) {
  nlohmann::json array = nlohmann::json::array();
  for (const auto& s : sensitivity) {
    nlohmann::json shifts = nlohmann::json::array();
    for (const auto& row : s.shift_sigma) {
      nlohmann::json cells = nlohmann::json::array();
      for (const double v : row)
        cells.push_back(std::isnan(v) ? nlohmann::json(nullptr) : nlohmann::json(v));
      shifts.push_back(std::move(cells));
    }
    array.push_back({{"chain", s.chain},
                     {"faults", s.faults},
                     {"residuals", s.residuals},
                     {"shift_sigma", std::move(shifts)},
                     {"samples", s.samples},
                     {"fault_free_samples", s.fault_free_samples}});
  }
  return array;
}

void Write(const std::vector<BenchSensitivity>& sensitivity, const std::filesystem::path& folder) {
  std::string csv = "chain,fault,residual,shift_sigma,samples\n";
  for (const auto& s : sensitivity) {
    for (std::size_t f = 0; f < s.faults.size(); ++f) {
      for (std::size_t j = 0; j < s.residuals.size(); ++j) {
        csv += CsvField(s.chain) + "," + CsvField(s.faults[f]) + "," + CsvField(s.residuals[j]) +
               "," + Full(s.shift_sigma[f][j]) + "," + std::to_string(s.samples[f][j]) + "\n";
      }
    }
  }
  WriteFileAtomically(folder / "sensitivity.csv", csv);
}

}  // namespace sensitivity_report

}  // namespace fdi
