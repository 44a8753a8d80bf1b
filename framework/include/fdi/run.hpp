#pragma once

#include <cstdint>
#include <filesystem>
#include <ostream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "fdi/chain.hpp"
#include "fdi/export.hpp"

namespace fdi {

/// The summary of one run: the metrics plus what is needed to reproduce it (resolved config,
/// plugins and versions, seed, calibration, timings).
FDI_EXPORT nlohmann::json MakeSummary(const Chain& chain, const RunResult& result);

/// Runs the chain once and writes the run folder whole (`traces.csv`, `events.csv`,
/// `summary.json`, `config.ini`): into a temporary folder, renamed at the end. An existing folder
/// is refused unless `force`.
FDI_EXPORT RunResult RunToFolder(Chain& chain, const std::filesystem::path& folder, bool force,
                                 std::uint64_t seed);

/// Runs the plant alone and writes `t` and every plant channel to a CSV file, whole or not at
/// all. An existing file is refused unless `force`.
FDI_EXPORT std::int64_t SimulateToCsv(Plant& plant, const std::filesystem::path& file, bool force,
                                      std::uint64_t seed);

/// Prints the detection table of one run (episodes, false alarms, blind time) as markdown.
FDI_EXPORT void PrintDetectionTable(std::ostream& out, const MetricsSummary& metrics);

}  // namespace fdi
