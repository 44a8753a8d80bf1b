// The per-sample cost of the three_tank plant (plants/three_tank): how many 1 s samples of the
// closed loop it simulates per second on one core. The goal is at least five million samples
// per second.
//
// BM_ThreeTank/plugin/noise is the plugin made through PluginLoader::BuiltIn()
// (fdi_three_tank_builtin linked in) with its default parameters, on a scenario written to a
// temporary folder: random set-point staircases on h1 and h2, no faults, 1e8 s long; each
// iteration is one Plant::Step (one controller tick, one RK4 step, 16 channels written).
// BM_ThreeTank/plugin/quiet is the same with noise = false. BM_ThreeTank/bare is the peer: the
// same physics (tank_model.hpp) driven by a hand loop, the PI loops on noisy levels and one RK4
// step per sample, without the plugin's scenario, faults, pump noise or channels. Repetitions are
// interleaved in random order; main prints the medians and the ratios at the end.
//
//   three_tank_bench [--benchmark_repetitions=N] [--benchmark_filter=...] [other flags]

#include <benchmark/benchmark.h>

#include "bench_support.hpp"
#include "temp_dir.hpp"

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "fdi/config.hpp"
#include "fdi/loader.hpp"
#include "fdi/random.hpp"
#include "fdi/stage.hpp"
#include "tank_model.hpp"

namespace {

constexpr int kRepetitions = 9;
constexpr std::uint64_t kSeed = 1;

constexpr const char* kScenario = R"(# three_tank_bench: fault-free, random set-point staircases
duration = 1e8
sample_period = 1
seed = 5
h1 = random
h1_levels = 0.35 0.55
h2 = random
h2_levels = 0.2 0.4
dwell = 300 900
)";

// The peer: the loops and the integration alone, set-points switched every 600 s.
void BM_Bare(benchmark::State& state) {
  namespace tt = fdi::three_tank;
  const tt::Model model;
  const tt::Parameters& p = model.parameters();
  const tt::Equilibrium e = model.EquilibriumAt(p.h1_set, p.h2_set);
  tt::State x{e.h};
  const tt::Faults none;
  fdi::NormalStream noise[3];
  for (int i = 0; i < 3; ++i) noise[i].Seed(kSeed + static_cast<std::uint64_t>(i));
  std::int64_t k = 0;
  for (auto _ : state) {
    const tt::SetPoints r =
        (k / 600) % 2 == 0 ? tt::SetPoints{0.5, 0.3} : tt::SetPoints{0.45, 0.35};
    const tt::Levels y{x.h.h1 + 1e-3 * noise[0](), x.h.h2 + 1e-3 * noise[1](),
                       x.h.h3 + 1e-3 * noise[2]()};
    const tt::Pumps q = model.Control(x, y, r);
    model.Step(x.h, q, none);
    benchmark::DoNotOptimize(x);
    benchmark::ClobberMemory();
    ++k;
  }
  fdi::bench::CountSamples(state, 1);
}

int Main(int argc, char** argv) {
  if (!fdi::bench::InitializeInterleaved(argc, argv, kRepetitions)) return 1;
  fdi::test::TempDir dir;
  {
    std::ofstream out(dir.path() / "scenario.ini", std::ios::binary);
    out << kScenario;
    if (!out) throw std::runtime_error("cannot write the scenario");
  }
  const fdi::PluginLoader loader = fdi::PluginLoader::BuiltIn();
  std::cout << "three_tank: " << loader.Open("three_tank")->file().string()
            << "; scenario: random set-point staircases, no faults, 1 s samples\n";
  std::vector<fdi::Instance<fdi::Plant>> plants;
  for (const bool noise : {true, false}) {
    const std::string text = "[plant]\nplugin = three_tank\nscenario = scenario.ini\nnoise = " +
                             std::string(noise ? "true" : "false") + "\n";
    plants.push_back(fdi::bench::MakePlant(
        loader, fdi::Config::FromText(text, "three_tank_bench.ini", dir.path())));
  }
  std::cout << "channels per sample: " << plants.front()->outputs().size() << "\n" << std::flush;
  const char* const names[] = {"BM_ThreeTank/plugin/noise", "BM_ThreeTank/plugin/quiet"};
  for (std::size_t i = 0; i < plants.size(); ++i) {
    benchmark::RegisterBenchmark(names[i], fdi::bench::BM_PlantStep, plants[i].get(), kSeed)
        ->Unit(benchmark::kNanosecond)
        ->UseRealTime()
        ->ReportAggregatesOnly(true);
  }
  benchmark::RegisterBenchmark("BM_ThreeTank/bare", BM_Bare)
      ->Unit(benchmark::kNanosecond)
      ->UseRealTime()
      ->ReportAggregatesOnly(true);

  fdi::bench::MedianReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();

  const double noisy = reporter.Median(names[0]);
  const double quiet = reporter.Median(names[1]);
  const double bare = reporter.Median("BM_ThreeTank/bare");
  char text[256];
  const auto line = [&](const char* what, double seconds) {
    if (std::isnan(seconds)) return;
    std::snprintf(text, sizeof text, "%-18s median %.1f ns/sample = %.2f million samples/s\n", what,
                  seconds * 1e9, 1e-6 / seconds);
    std::cout << text;
  };
  line("plugin, noise on:", noisy);
  line("plugin, noise off:", quiet);
  line("bare loop:", bare);
  if (!std::isnan(noisy) && !std::isnan(bare)) {
    std::snprintf(text, sizeof text, "median ratio plugin/bare = %.3f, noise/quiet = %.3f\n",
                  noisy / bare, noisy / quiet);
    std::cout << text;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  return fdi::bench::Guarded("three_tank_bench", [&] { return Main(argc, argv); });
}
