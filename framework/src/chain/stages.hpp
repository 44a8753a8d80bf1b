#pragma once

#include <map>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "fdi/config.hpp"
#include "fdi/error.hpp"
#include "fdi/loader.hpp"
#include "fdi/stage.hpp"

namespace fdi::chain {

/// A stage of the chain, with the plugin that made it and room for its gathered inputs.
struct Slot {
  std::shared_ptr<const Plugin> plugin;
  Instance<Stage> stage;
  std::vector<double> in;

  /// One sample of the stage, from `in` into `out`. Returns, for a threshold, whether it
  /// produced new limits; for a change detector, whether it is active; else false.
  bool Step(std::span<double> out) {
    switch (stage->role()) {
      case Role::kModel: static_cast<Model&>(*stage).Predict(in, out); return false;
      case Role::kResidualGenerator:
        static_cast<ResidualGenerator&>(*stage).Compute(in, out);
        return false;
      case Role::kThreshold: return static_cast<Threshold&>(*stage).Evaluate(in, out);
      case Role::kChangeDetector: return static_cast<ChangeDetector&>(*stage).Update(in, out);
      case Role::kPlant: break;
    }
    FDI_DEMAND(false, "the plant is not a slot");
    return false;
  }
};

/// A stage made from its section.
struct OpenedStage {
  std::shared_ptr<const Plugin> plugin;
  Instance<Stage> stage;
  Params params;
};

/// Opens the plugin `[section] plugin =` names, which must have `role`, resolves the section
/// against its schema and creates the stage.
OpenedStage OpenStage(const Config& config, const PluginLoader& loader, const std::string& section,
                      Role role);

/// The stages of the [model.*], [residual.*], [threshold.*] and [detector.*] sections, in that
/// order and then config order; their resolved parameters are appended to `resolved`, and each
/// model's `file` to `model_files`. Stages that read a model's inputs get them attached.
std::vector<Slot> OpenStages(const Config& config, const PluginLoader& loader,
                             std::vector<Params>& resolved,
                             std::map<std::string, std::string>& model_files);

/// Pointers to the slots' stages, in the slots' order.
std::vector<const Stage*> StagesOf(const std::vector<Slot>& slots);

/// Throws ConfigError for a network link that names no model of the chain.
void CheckNetworkLinks(const std::vector<Slot>& slots);

/// Loads every model that is not trained from its file.
void LoadModels(std::vector<Slot>& slots, const std::map<std::string, std::string>& model_files);

/// Binds each stage's networks (checked against their models) and prepares it.
void BindAndPrepare(std::vector<Slot>& slots, double sample_period);

}  // namespace fdi::chain
