#pragma once

// Helpers for the tests of a plugin, in the fdi tree or out of it (installed with fdi): make a
// stage from INI text out of the plugins compiled into the test, run it on given samples,
// calibrate it, record a plant's run, and take the message of the error an action throws. A
// test links the plugin's sources with FDI_STATIC_PLUGIN (fdi_add_plugin_test does), so the
// stage it makes has the schema and factory the loadable library has.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "fdi/config.hpp"
#include "fdi/error.hpp"
#include "fdi/loader.hpp"
#include "fdi/stage.hpp"

namespace fdi::testkit {

/// Creates the stage of `section` in INI `text` (which sets `plugin =`) from the plugins compiled
/// into the test, with paths taken relative to `base_dir`. Throws ConfigError as a chain would.
template <class T = Stage>
Instance<T> MakeStage(const std::string& text, const std::string& section,
                      const std::filesystem::path& base_dir = std::filesystem::current_path()) {
  static const PluginLoader loader = PluginLoader::BuiltIn();
  const Config config = Config::FromText(text, "test.ini", base_dir);
  const auto plugin = loader.Open(config.Value(section, "plugin"));
  const Params params = Resolve(config, section, plugin->schema(), plugin->name());
  Instance<Stage> stage = plugin->Create(params);
  T* typed = dynamic_cast<T*>(stage.get());
  if (typed == nullptr) throw std::runtime_error("[" + section + "] has another role");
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
    throw std::out_of_range("no channel " + name);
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

/// Streams the fault-free `rows` (each the stage's inputs, in the order it declared them)
/// through the stage's calibration and finishes it; a stage that does not calibrate is left
/// as it is.
inline void Calibrate(Stage& stage, const std::vector<std::vector<double>>& rows,
                      double sample_period = 1.0) {
  stage.Prepare(sample_period);
  if (!stage.needs_calibration()) return;
  for (const auto& row : rows) stage.ObserveCalibration(row);
  stage.FinishCalibration();
}

/// Runs a model, residual generator, threshold or change detector on `rows` (each its inputs,
/// in the order it declared them) from its just-built state, and returns its outputs at every
/// row. A threshold's rows hold the limits in force; a detector's first output is `active`.
inline std::vector<std::vector<double>> RunStage(Stage& stage,
                                                 const std::vector<std::vector<double>>& rows,
                                                 double sample_period = 1.0) {
  stage.Prepare(sample_period);
  stage.Reset();
  std::vector<std::vector<double>> outputs;
  std::vector<double> out(stage.outputs().size());
  for (const auto& row : rows) {
    const std::span<const double> in(row);
    if (auto* m = dynamic_cast<Model*>(&stage)) {
      m->Predict(in, out);
    } else if (auto* r = dynamic_cast<ResidualGenerator*>(&stage)) {
      r->Compute(in, out);
    } else if (auto* t = dynamic_cast<Threshold*>(&stage)) {
      t->Evaluate(in, out);
    } else if (auto* d = dynamic_cast<ChangeDetector*>(&stage)) {
      d->Update(in, out);
    } else {
      throw std::invalid_argument("RunStage runs models, residuals, thresholds and detectors");
    }
    outputs.push_back(out);
  }
  return outputs;
}

/// The what() of the fdi::Error of type E that `action` throws, or nothing when it throws none.
template <class E = Error, class F>
std::optional<std::string> MessageOf(F&& action) {
  try {
    action();
  } catch (const E& e) {
    return std::string(e.what());
  }
  return std::nullopt;
}

}  // namespace fdi::testkit
