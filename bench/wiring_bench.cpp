// How the time to build and wire a chain grows with its number of sections: a csv_replay plant
// and N difference residuals, each reading the one before (so ordering has a chain of N
// dependencies to follow), built from a Config written in code. Google Benchmark fits the
// complexity of the times over N = 64 .. 1024 (the config's section limit is 1000 stages and a
// few framework sections); a linear build reports O(N) with a small RMS.
//
//   wiring_bench [--benchmark_repetitions=N] [other Google Benchmark flags]

#include <benchmark/benchmark.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "fdi/chain.hpp"
#include "fdi/config.hpp"
#include "fdi/loader.hpp"
#include "temp_dir.hpp"

namespace {

namespace fs = std::filesystem;

fdi::Config Residuals(int n, const fs::path& dir) {
  fdi::Config config("wiring_bench", dir);
  config.Add("plant", "plugin", "csv_replay").Add("plant", "file", "data.csv");
  for (int i = 1; i <= n; ++i) {
    const std::string section = "residual.r" + std::to_string(i);
    config.Add(section, "plugin", "difference")
        .Add(section, "measured", i == 1 ? "u" : "r" + std::to_string(i - 1))
        .Add(section, "estimate", "v")
        .Add(section, "output", "r" + std::to_string(i));
  }
  return config;
}

void BM_BuildChain(benchmark::State& state) {
  const fdi::test::TempDir dir;
  std::ofstream(dir / "data.csv") << "t,u,v\n0,1,2\n1,2,3\n";
  const auto n = static_cast<int>(state.range(0));
  const fdi::Config config = Residuals(n, dir.path());
  const fdi::PluginLoader loader = fdi::PluginLoader::BuiltIn();
  for (auto _ : state) {
    auto chain = fdi::Chain::Build(config, loader);
    benchmark::DoNotOptimize(chain.get());
  }
  state.SetComplexityN(n);
}
BENCHMARK(BM_BuildChain)
    ->RangeMultiplier(2)
    ->Range(64, 1024)
    ->Complexity()
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
