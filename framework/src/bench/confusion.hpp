#pragma once

// The confusion matrices in the bench report: their markdown section of bench.md, confusion.csv,
// their part of bench.json, and each chain's heat map (confusion-N.gp, drawn to confusion-N.png).

#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "fdi/bench.hpp"

namespace fdi::confusion_report {

// The section of bench.md: what the columns mean, then one table per chain.
std::string Markdown(const std::vector<BenchConfusion>& confusion);

// Per chain: chain, faults, answers and episodes (a row per fault).
nlohmann::json Json(const std::vector<BenchConfusion>& confusion);

// Writes confusion.csv (chain, fault, answer, episodes: every cell of every matrix, zeros
// included) and confusion-N.gp per chain into `folder`.
void Write(const std::vector<BenchConfusion>& confusion, const std::string& campaign,
           const std::filesystem::path& folder);

// The name of chain N's figure (counting from 1): "confusion-N", its script confusion-N.gp and its
// plot confusion-N.png.
std::string Stem(std::size_t n);

}  // namespace fdi::confusion_report
