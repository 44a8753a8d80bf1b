#pragma once

// Helpers shared by the tests: make a stage from INI text through the built-in plugin registry,
// temporary folders, small file helpers, and the message of the error an action throws.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <optional>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "fdi/config.hpp"
#include "fdi/error.hpp"
#include "fdi/loader.hpp"
#include "fdi/stage.hpp"
#include "fdi/testkit.hpp"
#include "temp_dir.hpp"

namespace fdi::test {

inline void WriteText(const std::filesystem::path& file, const std::string& text) {
  std::ofstream out(file, std::ios::binary);
  out << text;
}

// Whether a file of this path is mapped into this process (a loaded library).
inline bool Mapped(const std::string& library_file) {
  std::ifstream maps("/proc/self/maps");
  std::string line;
  while (std::getline(maps, line)) {
    if (line.find(library_file) != std::string::npos) return true;
  }
  return false;
}

inline std::string ReadText(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

/// Runs `action` and returns the what() of the fdi::Error it throws, or "" when it throws none.
/// Other exceptions pass through.
template <class F>
std::string ErrorOf(F&& action) {
  return testkit::MessageOf<Error>(std::forward<F>(action)).value_or("");
}

/// Runs `action` and returns the what() of the ConfigError it throws; fails the test when it
/// throws nothing. Other exceptions (other fdi::Errors too) pass through.
template <class F>
std::string ConfigErrorOf(F&& action) {
  std::optional<std::string> message = testkit::MessageOf<ConfigError>(std::forward<F>(action));
  if (!message) ADD_FAILURE() << "expected a ConfigError";
  return message.value_or("");
}

/// Mean and sample standard deviation, in two passes.
struct MeanStd {
  double mean;
  double std;
};
inline MeanStd TwoPass(const std::vector<double>& x) {
  double sum = 0.0;
  for (const double v : x) sum += v;
  const double mean = sum / static_cast<double>(x.size());
  double squares = 0.0;
  for (const double v : x) squares += (v - mean) * (v - mean);
  return {mean, std::sqrt(squares / static_cast<double>(x.size() - 1))};
}

/// n draws of N(mean, sigma^2) from a seeded std::mt19937_64.
inline std::vector<double> Gaussian(std::size_t n, double mean, double sigma, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(mean, sigma);
  std::vector<double> x(n);
  for (auto& v : x) v = normal(rng);
  return x;
}

using testkit::MakeStage;
using testkit::Record;
using testkit::Trace;

}  // namespace fdi::test
