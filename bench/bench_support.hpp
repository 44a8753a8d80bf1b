#pragma once

// What the fdi benchmarks share: Google Benchmark started with interleaved repetitions.

#include <benchmark/benchmark.h>

#include <string>
#include <vector>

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

}  // namespace fdi::bench
