#include "fdi/run.hpp"

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <sstream>

#include "fdi/config.hpp"
#include "fdi/error.hpp"
#include "fdi/events.hpp"
#include "fdi/io.hpp"
#include "fdi/run_folder.hpp"

namespace fdi {

namespace fs = std::filesystem;

nlohmann::json MakeSummary(const Chain& chain, const RunResult& result) {
  nlohmann::json summary = result.metrics.ToJson();
  summary["seed"] = result.seed;
  summary["compute_seconds"] = result.compute_seconds;
  summary["compute_seconds_per_sample"] =
      result.metrics.samples > 0
          ? result.compute_seconds / static_cast<double>(result.metrics.samples)
          : 0.0;
  summary["warmup_samples"] = chain.warmup_samples();
  nlohmann::json config = nlohmann::json::object();
  for (const auto& params : chain.resolved()) {
    nlohmann::json section = nlohmann::json::object();
    if (!params.plugin().empty()) section["plugin"] = params.plugin();
    for (const auto& [key, values] : params.values()) {
      section[key] = values.size() == 1 ? nlohmann::json(values.front()) : nlohmann::json(values);
    }
    config[params.section()] = std::move(section);
  }
  summary["config"] = std::move(config);
  summary["plugins"] = chain.plugins();
  summary["calibration"] = chain.calibration();
  if (!result.adaptation.empty()) summary["adaptation"] = result.adaptation;
  nlohmann::json tests = nlohmann::json::array();
  for (const auto& t : chain.tests()) {
    tests.push_back({{"section", t.section},
                     {"residual", t.residual},
                     {"threshold", t.threshold},
                     {"detector", t.detector},
                     {"gates", t.gates},
                     {"faults", SignedFaults(t)},
                     {"hold", t.hold}});
  }
  summary["tests"] = std::move(tests);
  summary["fdi_version"] = FDI_VERSION;
  return summary;
}

RunResult RunToFolder(Chain& chain, const fs::path& folder, bool force, std::uint64_t seed) {
  RefuseInput(folder, chain.input_files(), "The run folder");
  RunFolder run(folder, force);
  chain.Ready();
  std::vector<std::string> header = chain.channel_names();
  CsvWriter traces(run.File("traces.csv"), header);
  EventWriter events(run.File("events.csv"));
  RunResult result = chain.Run(seed, RunOutputs{&traces, &events});
  traces.Close();
  events.Close();
  if (!chain.adapted_models().empty()) {
    fs::create_directories(run.File("adapted"));
    chain.SaveAdaptedModels(run.File("adapted"));
  }
  WriteFileAtomically(run.File("summary.json"), MakeSummary(chain, result).dump(2) + "\n");
  WriteFileAtomically(run.File("config.ini"),
                      "# The resolved config of this run: every key, defaults included.\n" +
                          ToIni(chain.resolved()));
  run.Commit();
  return result;
}

namespace {
// Whether `file` starts with the line `header` (comma-separated), as simulate writes it.
bool HasHeader(const fs::path& file, const std::vector<std::string>& header) {
  std::string expected;
  for (std::size_t i = 0; i < header.size(); ++i) expected += (i > 0 ? "," : "") + header[i];
  std::ifstream in(file, std::ios::binary);
  std::string line(expected.size() + 1, '\0');
  in.read(line.data(), static_cast<std::streamsize>(line.size()));
  line.resize(static_cast<std::size_t>(in.gcount()));
  return line == expected + "\n";
}
}  // namespace

std::int64_t SimulateToCsv(Plant& plant, const fs::path& file, bool force, std::uint64_t seed,
                           std::span<const InputFile> inputs) {
  plant.plant_sample_period();  // refuses a bad period before the file is touched
  std::vector<std::string> header{"t"};
  for (const auto& out : plant.outputs()) header.push_back(out.name);
  RefuseInput(file, inputs, "The output file");
  std::error_code ec;
  if (fs::is_directory(file, ec)) {
    throw ConfigError("'" + file.string() + "' is a folder; simulate writes a CSV file.");
  }
  CheckReplace("The output file", file, force, HasHeader(file, header),
               "a CSV file of this plant's channels (what fdi simulate writes)");
  RemoveLeftovers(file.has_parent_path() ? file.parent_path() : fs::path("."));
  const fs::path partial = Sibling(file, "partial");
  const Temporary registered(partial);
  const std::int64_t expected = plant.expected_samples();
  constexpr std::int64_t kMeasured = 1000;  // rows written before the size is extrapolated
  std::int64_t k = 0;
  try {
    CsvWriter csv(partial, header);
    std::vector<double> row(header.size());
    plant.Start(seed);
    const std::span<double> out(row.data() + 1, row.size() - 1);
    for (; plant.Step(out); ++k) {
      row[0] = plant.time();
      csv.Write(row);
      if (k + 1 == kMeasured && expected > kMeasured) {
        const double per_row = static_cast<double>(csv.bytes()) / static_cast<double>(kMeasured);
        // The rows to come, with a tenth more: later values may print longer.
        const double rest = 1.1 * per_row * static_cast<double>(expected - kMeasured);
        CheckFreeSpace(file, static_cast<std::uintmax_t>(rest),
                       "the other " + std::to_string(expected - kMeasured) + " samples of " +
                           std::to_string(header.size()) + " columns");
      }
    }
    csv.Close();
  } catch (...) {
    fs::remove(partial, ec);
    throw;
  }
  fs::rename(partial, file, ec);
  if (ec) {
    fs::remove(partial, ec);
    throw RunError("Cannot rename '" + partial.string() + "' to '" + file.string() + "'.");
  }
  return k;
}

namespace {
std::string Number(double value, int precision = 3) {
  std::ostringstream text;
  text << std::setprecision(precision) << value;
  return text.str();
}

}  // namespace

void PrintDetectionTable(std::ostream& out, const MetricsSummary& m) {
  out << "| fault | start [s] | end [s] | detected | delay [s] | isolated as |\n"
      << "| --- | ---: | ---: | --- | ---: | --- |\n";
  for (const auto& e : m.episodes) {
    out << "| " << e.fault << " | " << Number(e.start_s, 6) << " | " << Number(e.end_s, 6) << " | "
        << (e.detected ? "yes" : "no") << " | " << (e.detected ? Number(e.delay_s, 6) : "-")
        << " | " << (e.isolated_as.empty() ? "-" : e.isolated_as) << " |\n";
  }
  if (m.episodes.empty()) out << "| (no fault episodes in the ground truth) | | | | | |\n";
  out << "\nfalse alarms: " << m.false_alarms << " in " << Number(m.fault_free_s / 3600.0)
      << " fault-free hours (" << Number(m.false_alarms_per_hour)
      << " per hour); alarms in all: " << m.alarms << "; blind time: " << Number(m.blind_time_s, 6)
      << " s of " << Number(m.duration_s, 6) << " s\n";
}

}  // namespace fdi
