// What the ship's residual bank costs (examples/ship/isolation.ini): the whole chain (three MLP
// relations, three normalised residuals, four CUSUMs, the decision with its isolation window)
// against its plant alone. The goal: at least 1 million samples per second with the plant, on
// one core.
//
// The config and the scenario files it names are copied into a temporary folder, the chain is
// built through a PluginLoader over the build tree's plugin folder (libfdi_NAME.so opened with
// Boost.DLL), trained once outside the timing (one restart of 30 epochs per relation: the cost
// of a sample does not depend on how well the weights fit) and calibrated on the config's 100
// fault-free hours. BM_Chain runs Chain::Run over the 9000-sample test scenario per iteration,
// without trace or event output; BM_Plant is its peer, the same ship_propulsion plugin made from
// the same [plant] section, Start and 9000 Plant::Step calls per iteration. BM_Adaptive is the
// same chain with its three networks adapting online ([adapt.bank] of examples/ship/adaptive.ini:
// 15 intervals of 600 s in the run, each ending in an update or a check). All repetitions are
// interleaved in random order; main prints the medians, their ratios and the goals at the end:
// at least 1 million samples per second with the plant, and adaptation costing at most 20 % of
// the chain's throughput.
//
//   bank_bench [--benchmark_repetitions=N] [other Google Benchmark flags]

#include <benchmark/benchmark.h>

#include "bench_support.hpp"
#include "temp_dir.hpp"

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "fdi/chain.hpp"
#include "fdi/config.hpp"
#include "fdi/loader.hpp"

namespace {

namespace fs = std::filesystem;

constexpr int kRepetitions = 9;
constexpr const char* kModels[] = {"model.fuel", "model.hull", "model.pitch"};

template <typename... Values>
std::string Format(const char* format, Values... values) {
  char text[256];
  std::snprintf(text, sizeof text, format, values...);
  return text;
}

int Main(int argc, char** argv) {
  if (!fdi::bench::InitializeInterleaved(argc, argv, kRepetitions)) return 1;

  fdi::test::TempDir dir;
  const fs::path ini =
      fdi::bench::CopyConfig(fs::path(FDI_SHIP_EXAMPLES_FOR_BENCH) / "isolation.ini", dir.path());
  fs::create_directories(dir.path() / "models");
  fdi::Config config = fdi::Config::FromFile(ini);
  for (const char* model : kModels) {
    config.Override(std::string(model) + ".restarts=1");
    config.Override(std::string(model) + ".epochs=30");
  }
  const fdi::PluginLoader loader({FDI_BUILD_PLUGIN_DIR_FOR_BENCH}, /*use_environment=*/false);
  std::unique_ptr<fdi::Chain> chain = fdi::Chain::Build(config, loader);
  std::ostringstream log;
  chain->Train(log);
  chain->Ready();
  const std::uint64_t seed = chain->default_seed();
  const fdi::RunResult first = chain->Run(seed);
  const std::int64_t samples = first.metrics.samples;
  std::cout << "test run (seed " << seed << "): " << samples << " samples, "
            << first.metrics.episodes.size() << " fault episodes, " << first.metrics.false_alarms
            << " false alarms\n"
            << std::flush;
  fdi::Instance<fdi::Plant> plant = fdi::bench::MakePlant(loader, config);
  fdi::Config adaptive_config = config;
  adaptive_config.Override("adapt.bank.models=model.fuel model.hull model.pitch");
  adaptive_config.Override("adapt.bank.curvature=model.hull");
  std::unique_ptr<fdi::Chain> adaptive = fdi::Chain::Build(adaptive_config, loader);
  adaptive->Ready();
  const fdi::RunResult adapted = adaptive->Run(seed);
  std::cout << "adaptive run: " << adapted.adaptation.dump() << "\n" << std::flush;

  const auto add = [](const std::string& name, auto function, auto... args) {
    return benchmark::RegisterBenchmark(name.c_str(), function, args...)
        ->UseRealTime()
        ->ReportAggregatesOnly(true)
        ->ComputeStatistics("min", &fdi::bench::Fastest)
        ->Unit(benchmark::kMillisecond);
  };
  add("BM_Chain", fdi::bench::BM_ChainRun, chain.get(), seed, samples);
  add("BM_Plant", fdi::bench::BM_Plant, plant.get(), seed, samples);
  add("BM_Adaptive", fdi::bench::BM_ChainRun, adaptive.get(), seed, samples);

  fdi::bench::MedianReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();

  const double chain_s = reporter.Median("BM_Chain");
  const double plant_s = reporter.Median("BM_Plant");
  const double adaptive_s = reporter.Median("BM_Adaptive");
  if (std::isnan(chain_s) || std::isnan(plant_s) || std::isnan(adaptive_s)) return 0;
  const auto n = static_cast<double>(samples);
  std::cout << "\nsummary (medians of the repetitions):\n"
            << Format("bank chain: %.3f M samples/s (%.1f ns/sample)\n", n / chain_s * 1e-6,
                      chain_s * 1e9 / n)
            << Format("plant alone: %.3f M samples/s (%.1f ns/sample)\n", n / plant_s * 1e-6,
                      plant_s * 1e9 / n)
            << Format("chain/plant time = %.2f; the bank's stages take %.1f ns/sample\n",
                      chain_s / plant_s, (chain_s - plant_s) * 1e9 / n)
            << Format("adaptive bank chain: %.3f M samples/s (%.1f ns/sample)\n",
                      n / adaptive_s * 1e-6, adaptive_s * 1e9 / n)
            << "goal bank chain at least 1 M samples/s: "
            << (n / chain_s >= 1e6 ? "met" : "NOT met") << Format(" (%.3f M)\n", n / chain_s * 1e-6)
            << Format(
                   "adaptation costs %.1f %% of the chain's throughput (1 - static/adaptive "
                   "time); goal at most 20 %%: ",
                   100.0 * (1.0 - chain_s / adaptive_s))
            << (1.0 - chain_s / adaptive_s <= 0.2 ? "met" : "NOT met") << "\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  return fdi::bench::Guarded("bank_bench", [&] { return Main(argc, argv); });
}
