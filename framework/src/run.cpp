#include "fdi/run.hpp"

#include <algorithm>
#include <cstdio>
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
  RunFolder run(folder, force);
  chain.Ready();
  std::vector<std::string> header = chain.channel_names();
  CsvWriter traces(run.File("traces.csv"), header);
  EventWriter events(run.File("events.csv"));
  RunResult result = chain.Run(seed, RunOutputs{&traces, &events});
  traces.Close();
  events.Close();
  WriteFileAtomically(run.File("summary.json"), MakeSummary(chain, result).dump(2) + "\n");
  WriteFileAtomically(run.File("config.ini"),
                      "# The resolved config of this run: every key, defaults included.\n" +
                          ToIni(chain.resolved()));
  run.Commit();
  return result;
}

std::int64_t SimulateToCsv(Plant& plant, const fs::path& file, bool force, std::uint64_t seed) {
  std::error_code ec;
  if (fs::exists(file, ec) && !force) {
    throw ConfigError("'" + file.string() +
                      "' exists already; pass --force to replace it, or -o to pick another.");
  }
  const double ts = plant.plant_sample_period();
  std::vector<std::string> header{"t"};
  for (const auto& out : plant.outputs()) header.push_back(out.name);
  fs::path partial = file;
  partial += ".partial";
  std::int64_t k = 0;
  try {
    CsvWriter csv(partial, header);
    std::vector<double> row(header.size());
    plant.Start(seed);
    const std::span<double> out(row.data() + 1, row.size() - 1);
    for (; plant.Step(out); ++k) {
      row[0] = plant.start_time() + static_cast<double>(k) * ts;
      csv.Write(row);
    }
    csv.Close();
  } catch (...) {
    fs::remove(partial, ec);
    throw;
  }
  fs::rename(partial, file, ec);
  if (ec) throw RunError("Cannot rename '" + partial.string() + "' to '" + file.string() + "'.");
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
