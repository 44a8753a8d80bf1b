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

namespace detail {
/// Runs `action`; the what() of the E it throws, or nothing when it throws none.
template <class E, class F>
std::optional<std::string> MessageOf(F&& action) {
  try {
    std::forward<F>(action)();
  } catch (const E& e) {
    return e.what();
  }
  return std::nullopt;
}
}  // namespace detail

/// Runs `action` and returns the what() of the fdi::Error it throws, or "" when it throws none.
/// Other exceptions pass through.
template <class F>
std::string ErrorOf(F&& action) {
  return detail::MessageOf<Error>(std::forward<F>(action)).value_or("");
}

/// Runs `action` and returns the what() of the ConfigError it throws; fails the test when it
/// throws nothing. Other exceptions (other fdi::Errors too) pass through.
template <class F>
std::string ConfigErrorOf(F&& action) {
  std::optional<std::string> message = detail::MessageOf<ConfigError>(std::forward<F>(action));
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

/// Creates the stage of `section` in INI `text` (which sets `plugin =`) from the plugins compiled
/// into the test (FDI_STATIC_PLUGIN), with paths taken relative to `base_dir`.
template <class T>
Instance<T> MakeStage(const std::string& text, const std::string& section,
                      const std::filesystem::path& base_dir = std::filesystem::current_path()) {
  static const PluginLoader loader = PluginLoader::BuiltIn();
  const Config config = Config::FromText(text, "test.ini", base_dir);
  const auto plugin = loader.Open(config.Value(section, "plugin"));
  const Params params = Resolve(config, section, plugin->schema(), plugin->name());
  Instance<Stage> stage = plugin->Create(params);
  T* typed = dynamic_cast<T*>(stage.get());
  if (typed == nullptr) throw std::runtime_error("the stage has another role");
  StageDeleter deleter = stage.get_deleter();
  stage.release();
  return Instance<T>(typed, std::move(deleter));
}

/// All samples of one run of a plant, by channel name.
struct Trace {
  std::vector<std::string> names;
  std::vector<std::vector<double>> rows;

  std::size_t Index(const std::string& name) const {
    for (std::size_t i = 0; i < names.size(); ++i) {
      if (names[i] == name) return i;
    }
    ADD_FAILURE() << "no channel " << name;
    return 0;
  }
  double At(const std::string& name, std::size_t k) const { return rows.at(k)[Index(name)]; }
  std::vector<double> Column(const std::string& name) const {
    const std::size_t i = Index(name);
    std::vector<double> column;
    for (const auto& row : rows) column.push_back(row[i]);
    return column;
  }
  std::size_t size() const { return rows.size(); }
};

/// Starts `plant` with `seed` and records every sample until it has no more.
inline Trace Record(Plant& plant, std::uint64_t seed = 1) {
  Trace trace;
  for (const auto& out : plant.outputs()) trace.names.push_back(out.name);
  plant.Start(seed);
  std::vector<double> row(plant.outputs().size());
  while (plant.Step(row)) trace.rows.push_back(row);
  return trace;
}

}  // namespace fdi::test
