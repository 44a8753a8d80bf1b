#pragma once

#include <cstdint>
#include <filesystem>
#include <ostream>
#include <span>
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
/// is refused unless `force`, and replaced only when fdi wrote it and it holds no input of the
/// chain (RunFolder, RefuseInput).
FDI_EXPORT RunResult RunToFolder(Chain& chain, const std::filesystem::path& folder, bool force,
                                 std::uint64_t seed);

/// Runs the plant alone and writes `t` and every plant channel to a CSV file, whole or not at
/// all. The file is never one of `inputs`; an existing file is replaced only with `force`, and
/// only when it is a CSV of the same columns (what simulate wrote before). After the first
/// rows, the size the whole file will take is checked against the free space.
FDI_EXPORT std::int64_t SimulateToCsv(Plant& plant, const std::filesystem::path& file, bool force,
                                      std::uint64_t seed, std::span<const InputFile> inputs);

/// Prints the detection table of one run (episodes, false alarms, blind time) as markdown.
FDI_EXPORT void PrintDetectionTable(std::ostream& out, const MetricsSummary& metrics);

}  // namespace fdi
