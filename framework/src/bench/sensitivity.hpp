#pragma once

// The sensitivity tables in the bench report: their markdown section of bench.md,
// sensitivity.csv and their part of bench.json.

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "fdi/bench.hpp"

namespace fdi::sensitivity_report {

// The section of bench.md: what the cells mean, then one table per chain (a row per fault, a
// column per residual, the shift with one decimal and its sign; "-" where it is undefined).
std::string Markdown(const std::vector<BenchSensitivity>& sensitivity);

// Per chain: chain, faults, residuals, shift_sigma (null where undefined), samples and
// fault_free_samples.
nlohmann::json Json(const std::vector<BenchSensitivity>& sensitivity);

// Writes sensitivity.csv (chain, fault, residual, shift_sigma, samples: every cell of every
// table; an empty shift where it is undefined) into `folder`.
void Write(const std::vector<BenchSensitivity>& sensitivity, const std::filesystem::path& folder);

}  // namespace fdi::sensitivity_report
