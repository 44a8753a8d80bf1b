// The per-sample cost of the ship_propulsion plant (plants/ship_propulsion): how many 1 s samples
// of the closed loop it simulates per second on one core. The goal is at least two
// million samples per second.
//
// The plant is made through PluginLoader::BuiltIn() (fdi_ship_propulsion_builtin linked in), with
// default parameters, from a scenario written to a temporary folder: combinator mode, a seeded
// random lever staircase (levels 0.35 to 1.0, each held 300 to 900 s, as the training scenario of
// examples/ship), no faults, 1e8 s long. Start is called once per benchmark, outside the timing;
// each iteration is one Plant::Step (one sample: 10 controller ticks of 0.1 s, `substeps` RK4
// steps each). BM_Ship/noise has the sensor noise on, BM_Ship/quiet is the same plant with
// noise = false, so the cost of the noise is the ratio of the two. Both run for substeps = 1 (the
// default) and 2. Repetitions are interleaved in random order; only the aggregates are shown, and
// main prints the medians and the ratios at the end.
//
//   ship_bench [--benchmark_repetitions=N] [--benchmark_filter=...] [other Google Benchmark flags]

#include <benchmark/benchmark.h>

#include "bench_support.hpp"
#include "temp_dir.hpp"

#include <stdlib.h>  // mkdtemp

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "fdi/config.hpp"
#include "fdi/loader.hpp"
#include "fdi/stage.hpp"

namespace {

namespace fs = std::filesystem;

constexpr int kRepetitions = 9;
constexpr std::uint64_t kSeed = 1;

// Fault-free, combinator mode, a lever staircase over the operating range. Long enough that no
// benchmark reaches its end (it would be restarted, outside the timing).
constexpr const char* kScenario = R"(# ship_bench: fault-free combinator run, random lever staircase
duration = 1e8
sample_period = 1.0
seed = 21
mode = combinator
initial_lever = 0.7
lever = random
lever_levels = 0.35 1.0
lever_dwell = 300 900
)";

using fdi::test::TempDir;

// A ship_propulsion plant from the built-in registry.
fdi::Instance<fdi::Plant> MakePlant(const fdi::PluginLoader& loader, const fs::path& dir,
                                    bool noise, int substeps) {
  const std::string text = "[plant]\nplugin = ship_propulsion\nscenario = scenario.ini\nnoise = " +
                           std::string(noise ? "true" : "false") +
                           "\nsubsteps = " + std::to_string(substeps) + "\n";
  return fdi::bench::MakePlant(loader, fdi::Config::FromText(text, "ship_bench.ini", dir));
}

int Main(int argc, char** argv) {
  if (!fdi::bench::InitializeInterleaved(argc, argv, kRepetitions)) return 1;

  TempDir dir;
  {
    std::ofstream out(dir.path() / "scenario.ini", std::ios::binary);
    out << kScenario;
    if (!out) throw std::runtime_error("cannot write the scenario");
  }
  const fdi::PluginLoader loader = fdi::PluginLoader::BuiltIn();
  std::cout << "ship_propulsion: " << loader.Open("ship_propulsion")->file().string()
            << "; scenario: combinator, random lever staircase, no faults, 1 s samples\n";

  const int substeps[] = {1, 2};
  std::vector<fdi::Instance<fdi::Plant>> plants;
  std::vector<std::string> names;
  for (const int s : substeps) {
    for (const bool noise : {true, false}) {
      plants.push_back(MakePlant(loader, dir.path(), noise, s));
      names.push_back(std::string("BM_Ship/") + (noise ? "noise" : "quiet") +
                      "/substeps:" + std::to_string(s));
    }
  }
  std::cout << "channels per sample: " << plants.front()->outputs().size() << "\n" << std::flush;
  for (std::size_t i = 0; i < plants.size(); ++i) {
    benchmark::RegisterBenchmark(names[i].c_str(), fdi::bench::BM_PlantStep, plants[i].get(), kSeed)
        ->Unit(benchmark::kNanosecond)
        ->UseRealTime()
        ->ReportAggregatesOnly(true);
  }

  fdi::bench::MedianReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();

  for (const int s : substeps) {
    const std::string tail = "/substeps:" + std::to_string(s);
    const double noisy = reporter.Median("BM_Ship/noise" + tail);
    const double quiet = reporter.Median("BM_Ship/quiet" + tail);
    char text[256];
    if (!std::isnan(noisy)) {
      std::snprintf(text, sizeof text,
                    "substeps %d, noise on:  median %.1f ns/sample = %.3f million samples/s\n", s,
                    noisy * 1e9, 1e-6 / noisy);
      std::cout << text;
    }
    if (!std::isnan(quiet)) {
      std::snprintf(text, sizeof text,
                    "substeps %d, noise off: median %.1f ns/sample = %.3f million samples/s\n", s,
                    quiet * 1e9, 1e-6 / quiet);
      std::cout << text;
    }
    if (!std::isnan(noisy) && !std::isnan(quiet)) {
      std::snprintf(text, sizeof text, "substeps %d, median ratio noise/quiet = %.3f\n", s,
                    noisy / quiet);
      std::cout << text;
    }
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  return fdi::bench::Guarded("ship_bench", [&] { return Main(argc, argv); });
}
