// The per-sample cost of a chain of the five first plugins (csv_replay, linear, difference,
// fixed_threshold, two_sided_cusum) loaded as plugins, against the same classes linked statically.
//
// Both chains are built in this process from the same config text: one through a loader over the
// build tree's plugin folder (libfdi_NAME.so opened with Boost.DLL), one through
// PluginLoader::BuiltIn() (the same sources compiled with FDI_STATIC_PLUGIN and linked in). Each
// iteration replays the whole synthetic recording through the chain, without trace output. The
// two benchmarks run as interleaved repetitions, so machine noise hits both alike; the median of
// the repetitions of each is reported, and main prints their ratio.
//
//   fdi_chain_bench [--benchmark_repetitions=N] [other Google Benchmark flags]

#include <benchmark/benchmark.h>

#include "bench_support.hpp"
#include "temp_dir.hpp"

#include <stdlib.h>  // mkdtemp

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <numbers>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "fdi/chain.hpp"
#include "fdi/config.hpp"
#include "fdi/loader.hpp"

namespace {

namespace fs = std::filesystem;

constexpr int kRecordingRows = 200000;
constexpr int kTrainingRows = 3000;
constexpr int kRepetitions = 15;

// The synthetic plant of examples/synthetic/make_data.py: y = 2 u1 - 0.5 u2 + 1 with sensor noise
// (sigma 0.05), one sample a second; u1 a staircase (a new level every 200 s), u2 a slow sine plus
// noise. With `faults`, a sensor bias of +0.3 on y_m for 300 s in every 20000 s (10 episodes in
// the recording). The random numbers are drawn from std::mt19937_64 by hand (not through the
// standard distributions, whose output differs between libraries), so the bytes are the same
// everywhere.
class Noise {
 public:
  explicit Noise(std::uint64_t seed) : engine_(seed) {}
  double Uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  double Gauss(double sigma) {         // Box-Muller
    const double u = 1.0 - Uniform();  // in (0, 1]
    const double v = Uniform();
    return sigma * std::sqrt(-2.0 * std::log(u)) * std::cos(2.0 * std::numbers::pi * v);
  }

 private:
  std::mt19937_64 engine_;
};

void WriteRecording(const fs::path& file, std::uint64_t seed, int rows, bool faults) {
  Noise noise(seed);
  std::ofstream out(file, std::ios::binary);
  out << "t,u1,u2,y_m,fault_bias\n";
  double level = noise.Uniform();
  char line[128];
  for (int k = 0; k < rows; ++k) {
    if (k % 200 == 0) level = noise.Uniform();
    const double u1 = level;
    const double u2 = std::sin(2.0 * std::numbers::pi * k / 700.0) + noise.Gauss(0.02);
    const double y = 2.0 * u1 - 0.5 * u2 + 1.0;
    const bool fault = faults && k % 20000 >= 10000 && k % 20000 < 10300;
    const double y_m = y + noise.Gauss(0.05) + (fault ? 0.3 : 0.0);
    std::snprintf(line, sizeof line, "%d,%.6f,%.6f,%.6f,%d\n", k, u1, u2, y_m, fault ? 1 : 0);
    out << line;
  }
  out.close();
  if (!out) throw std::runtime_error("cannot write " + file.string());
}

// examples/synthetic/chain.ini, with the second input of the model delayed by 5 samples so a
// delayed tap is exercised.
constexpr const char* kConfig = R"(
[plant]
plugin = csv_replay
file = test.csv

[data.train]
plugin = csv_replay
file = train.csv

[train]
data = data.train

[model.y]
plugin = linear
inputs = u1 u2[-5]
target = y_m
output = y_hat
file = models/y_linear.json

[residual.y]
plugin = difference
measured = y_m
estimate = y_hat
output = r_y
window = 10

[residual.y_raw]
plugin = difference
measured = y_m
estimate = y_hat
output = r_y_raw

[threshold.y]
plugin = fixed_threshold
k = 5
residual = r_y

[detector.cusum_y]
plugin = two_sided_cusum
input = r_y_raw
drift = 1
threshold = 10
scale = sigma
restart = true

[test.limits]
residual = r_y
threshold = threshold.y
faults = bias

[test.cusum]
residual = r_y_raw
detector = detector.cusum_y
faults = bias

[run]
grace = 60
)";

constexpr const char* kPlugins[] = {"csv_replay", "linear", "difference", "fixed_threshold",
                                    "two_sided_cusum"};

using fdi::test::TempDir;

int Main(int argc, char** argv) {
  if (!fdi::bench::InitializeInterleaved(argc, argv, kRepetitions)) return 1;

  TempDir dir;
  WriteRecording(dir.path() / "test.csv", 2, kRecordingRows, true);
  WriteRecording(dir.path() / "train.csv", 1, kTrainingRows, false);
  fs::create_directories(dir.path() / "models");

  const fdi::Config config = fdi::Config::FromText(kConfig, "chain.ini", dir.path());
  const fdi::PluginLoader plugin_loader({FDI_BUILD_PLUGIN_DIR_FOR_BENCH},
                                        /*use_environment=*/false);
  const fdi::PluginLoader static_loader = fdi::PluginLoader::BuiltIn();
  std::unique_ptr<fdi::Chain> plugins = fdi::Chain::Build(config, plugin_loader);
  std::unique_ptr<fdi::Chain> statics = fdi::Chain::Build(config, static_loader);
  // Train once (the static chain writes the model file); both chains load it from that file.
  std::ostringstream log;
  statics->Train(log);
  statics = fdi::Chain::Build(config, static_loader);
  plugins->Ready();
  statics->Ready();

  // Where each chain's code comes from, and a check that both compute the same thing.
  for (const char* name : kPlugins) {
    std::cout << name << ": plugins " << plugin_loader.Open(name)->file().string() << ", static "
              << static_loader.Open(name)->file().string() << "\n";
  }
  const fdi::MetricsSummary a = plugins->Run(plugins->default_seed()).metrics;
  const fdi::MetricsSummary b = statics->Run(statics->default_seed()).metrics;
  if (a.ToJson() != b.ToJson()) {
    std::cerr << "the two chains disagree:\n"
              << a.ToJson().dump(2) << "\n"
              << b.ToJson().dump(2) << "\n";
    return 1;
  }
  std::cout << "recording: " << a.samples << " samples, " << a.episodes.size()
            << " fault episodes; both chains: " << a.alarms << " alarms, " << a.false_alarms
            << " false alarms\n"
            << std::flush;

  const std::int64_t samples = a.samples;
  for (const auto& [name, chain] : {std::pair{"BM_Chain/plugins", plugins.get()},
                                    std::pair{"BM_Chain/static", statics.get()}}) {
    benchmark::RegisterBenchmark(name, fdi::bench::BM_ChainRun, chain, chain->default_seed(),
                                 samples)
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime()
        ->ReportAggregatesOnly(true)
        ->ComputeStatistics("min", &fdi::bench::Fastest);
  }

  fdi::bench::MedianReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();

  const double p = reporter.Median("BM_Chain/plugins");
  const double s = reporter.Median("BM_Chain/static");
  if (std::isnan(p) || std::isnan(s)) {
    std::cout << "(no ratio: run both BM_Chain/plugins and BM_Chain/static with repetitions)\n";
    return 0;
  }
  const double per_sample = 1e9 / static_cast<double>(samples);
  char text[256];
  std::snprintf(text, sizeof text,
                "median ratio plugins/static = %.3f (per-sample medians: plugins %.1f ns, static "
                "%.1f ns)\n",
                p / s, p * per_sample, s * per_sample);
  std::cout << text;
  const double pm = reporter.Min("BM_Chain/plugins");
  const double sm = reporter.Min("BM_Chain/static");
  if (!std::isnan(pm) && !std::isnan(sm)) {
    std::snprintf(text, sizeof text,
                  "min ratio plugins/static    = %.3f (per-sample minimums: plugins %.1f ns, "
                  "static %.1f ns)\n",
                  pm / sm, pm * per_sample, sm * per_sample);
    std::cout << text;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  return fdi::bench::Guarded("fdi_chain_bench", [&] { return Main(argc, argv); });
}
