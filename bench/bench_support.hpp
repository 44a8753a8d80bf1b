#pragma once

// What the fdi benchmarks share: Google Benchmark started with interleaved repetitions, a
// console reporter that keeps the median (and fastest) repetition of each benchmark for the
// ratios a program prints at its end, and a chain's config copied with its scenarios, its plant
// made alone and timed as the chain drives it.

#include <benchmark/benchmark.h>

#include <unistd.h>  // isatty

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <exception>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include <filesystem>
#include <span>
#include <stdexcept>
#include <utility>

#include "fdi/chain.hpp"
#include "fdi/config.hpp"
#include "fdi/loader.hpp"
#include "fdi/stage.hpp"

namespace fdi::bench {

/// Initializes Google Benchmark with random interleaving and `repetitions` by default, so load
/// on the machine hits the compared cases alike; a flag given on the command line wins (it comes
/// later). Returns false when an argument was not recognized (reported on stderr).
inline bool InitializeInterleaved(int argc, char** argv, int repetitions) {
  std::vector<char*> args{argv[0]};
  std::string interleave = "--benchmark_enable_random_interleaving=true";
  std::string count = "--benchmark_repetitions=" + std::to_string(repetitions);
  args.push_back(interleave.data());
  args.push_back(count.data());
  for (int i = 1; i < argc; ++i) args.push_back(argv[i]);
  int args_count = static_cast<int>(args.size());
  args.push_back(nullptr);
  benchmark::Initialize(&args_count, args.data());
  return !benchmark::ReportUnrecognizedArguments(args_count, args.data());
}

/// The "min" statistic of the repetitions (the fastest), for ComputeStatistics("min", &Fastest);
/// MedianReporter keeps it.
inline double Fastest(const std::vector<double>& v) {
  double m = HUGE_VAL;
  for (const double x : v) m = std::min(m, x);
  return m;
}

/// The console output as usual (colour on a terminal only), plus, per benchmark (by the name it
/// was registered with), the median repetition and, when the benchmark computes the "min"
/// statistic, the fastest one.
class MedianReporter : public benchmark::ConsoleReporter {
 public:
  MedianReporter() : ConsoleReporter(isatty(STDOUT_FILENO) ? OO_ColorTabular : OO_Tabular) {}
  void ReportRuns(const std::vector<Run>& reports) override {
    for (const Run& run : reports) {
      if (run.run_type != Run::RT_Aggregate || run.error_occurred) continue;
      if (run.aggregate_name != "median" && run.aggregate_name != "min") continue;
      const double seconds =
          run.GetAdjustedRealTime() / benchmark::GetTimeUnitMultiplier(run.time_unit);
      (run.aggregate_name == "median" ? medians_ : minimums_)[run.run_name.function_name] = seconds;
    }
    ConsoleReporter::ReportRuns(reports);
  }
  /// Seconds per iteration of a benchmark's median (or fastest) repetition, or NaN when it did
  /// not run with repetitions (or, for Min, does not compute "min").
  double Median(const std::string& name) const { return Find(medians_, name); }
  double Min(const std::string& name) const { return Find(minimums_, name); }

 private:
  static double Find(const std::map<std::string, double>& m, const std::string& name) {
    const auto it = m.find(name);
    return it == m.end() ? std::nan("") : it->second;
  }
  std::map<std::string, double> medians_;
  std::map<std::string, double> minimums_;
};

/// Reports `samples` per iteration as items per second and as the seconds per sample
/// (`per_sample`, shown as e.g. 600n: the inverse of items_per_second).
inline void CountSamples(benchmark::State& state, std::int64_t samples) {
  state.SetItemsProcessed(state.iterations() * samples);
  state.counters["per_sample"] = benchmark::Counter(
      static_cast<double>(samples),
      benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

/// One whole run of `chain` with `seed` per iteration, without trace output.
inline void BM_ChainRun(benchmark::State& state, fdi::Chain* chain, std::uint64_t seed,
                        std::int64_t samples) {
  for (auto _ : state) {
    fdi::RunResult result = chain->Run(seed);
    benchmark::DoNotOptimize(result);
  }
  CountSamples(state, samples);
}

/// A plant made from the [plant] section of `config` through `loader`, as the chain makes it.
inline fdi::Instance<fdi::Plant> MakePlant(const fdi::PluginLoader& loader,
                                           const fdi::Config& config) {
  const auto plugin = loader.Open(config.Value("plant", "plugin"));
  const fdi::Params params = fdi::Resolve(config, "plant", plugin->schema(), plugin->name());
  fdi::Instance<fdi::Stage> stage = plugin->Create(params);
  auto* plant = dynamic_cast<fdi::Plant*>(stage.get());
  if (plant == nullptr) throw std::runtime_error(plugin->name() + " is not a plant");
  fdi::StageDeleter deleter = stage.get_deleter();
  stage.release();
  return fdi::Instance<fdi::Plant>(plant, std::move(deleter));
}

/// Copies `source` (a chain config) and every scenario file its sections name into `dir`, so the
/// chain's relative paths (the model file among them) land there. Returns the copy.
inline std::filesystem::path CopyConfig(const std::filesystem::path& source,
                                        const std::filesystem::path& dir) {
  const fdi::Config config = fdi::Config::FromFile(source);
  std::filesystem::copy_file(source, dir / source.filename());
  for (const auto& section : config.sections()) {
    const std::string scenario = config.Value(section.name, "scenario");
    if (scenario.empty()) continue;
    const std::filesystem::path to = dir / scenario;
    if (std::filesystem::exists(to)) continue;
    std::filesystem::create_directories(to.parent_path());
    std::filesystem::copy_file(source.parent_path() / scenario, to);
  }
  return dir / source.filename();
}

/// Start and the whole scenario per iteration, as Chain::Run drives the plant.
inline void BM_Plant(benchmark::State& state, fdi::Plant* plant, std::uint64_t seed,
                     std::int64_t samples) {
  std::vector<double> out(plant->outputs().size());
  const std::span<double> span(out);
  for (auto _ : state) {
    plant->Start(seed);
    std::int64_t k = 0;
    while (plant->Step(span)) {
      benchmark::DoNotOptimize(out.data());
      benchmark::ClobberMemory();
      ++k;
    }
    if (k != samples) {
      state.SkipWithError("the plant gave another number of samples than the chain");
      break;
    }
  }
  CountSamples(state, samples);
}

/// One Plant::Step per iteration, from one Start with `seed` (the end of the scenario starts it
/// again, untimed): the cost of a sample.
inline void BM_PlantStep(benchmark::State& state, fdi::Plant* plant, std::uint64_t seed) {
  std::vector<double> out(plant->outputs().size());
  const std::span<double> span(out);
  plant->Start(seed);
  for (auto _ : state) {
    if (!plant->Step(span)) {
      state.PauseTiming();
      plant->Start(seed);
      state.ResumeTiming();
      continue;
    }
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  CountSamples(state, 1);
}

/// Runs `main` and turns an exception into a message naming the program and exit status 1.
template <class F>
int Guarded(const char* program, F&& main) {
  try {
    return main();
  } catch (const std::exception& e) {
    std::cerr << program << ": " << e.what() << "\n";
    return 1;
  }
}

}  // namespace fdi::bench
