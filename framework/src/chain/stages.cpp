#include "stages.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "fdi/error.hpp"
#include "sections.hpp"
#include "wiring.hpp"

namespace fdi::chain {

namespace fs = std::filesystem;

namespace {

// A model that exposes a network view promises that the view computes what Predict does: check
// at the input centre and at one scale step either side of it, channel by channel in turn.
void CheckNetworkView(Model& model, const NetworkView& view) {
  view.Check();
  const auto n = static_cast<std::size_t>(view.input_size());
  if (n != model.inputs().size() ||
      static_cast<std::size_t>(view.output_size()) != model.outputs().size()) {
    throw DataError(model.who() + ": its network view has " + std::to_string(n) + " inputs and " +
                    std::to_string(view.output_size()) + " outputs; the model has " +
                    std::to_string(model.inputs().size()) + " and " +
                    std::to_string(model.outputs().size()) + ".");
  }
  std::vector<double> x(n), y(model.outputs().size());
  for (int probe = 0; probe < 3; ++probe) {
    Eigen::VectorXd xv(static_cast<Eigen::Index>(n));
    for (std::size_t c = 0; c < n; ++c) {
      const auto i = static_cast<Eigen::Index>(c);
      const double step = view.input_scale[i] != 0.0 ? 1.0 / view.input_scale[i] : 1.0;
      const double sign = probe == 0 ? 0.0 : ((c + static_cast<std::size_t>(probe)) % 2 ? 1 : -1);
      x[c] = xv[i] = view.input_offset[i] + sign * step;
    }
    model.Predict(x, y);
    const Eigen::VectorXd expected = view.Evaluate(xv);
    for (std::size_t o = 0; o < y.size(); ++o) {
      const double e = expected[static_cast<Eigen::Index>(o)];
      if (!(std::abs(y[o] - e) <= 1e-9 * (1.0 + std::abs(e)))) {
        throw DataError(model.who() + ": its network view gives " + parse::Format(e) +
                        " for output '" + model.outputs()[o].name + "' where the model predicts " +
                        parse::Format(y[o]) + "; a stage bounding the network would bound " +
                        "something else, so the chain refuses to run.");
      }
    }
  }
  model.Reset();
}

// The slot of model `section`, or null; `Slots` is a vector of slots, const or not.
template <class Slots>
auto FindModel(Slots& slots, const std::string& section) -> decltype(&slots.front()) {
  const auto it = std::find_if(slots.begin(), slots.end(), [&](const Slot& o) {
    return o.stage->section() == section && o.stage->role() == Role::kModel;
  });
  return it == slots.end() ? nullptr : &*it;
}

}  // namespace

OpenedStage OpenStage(const Config& config, const PluginLoader& loader, const std::string& section,
                      Role role) {
  const std::string plugin_name = config.Value(section, "plugin");
  const std::string where = config.Origin(section) + ": [" + section + "]";
  if (plugin_name.empty()) {
    throw ConfigError(where + " needs 'plugin = NAME' (a " + RoleName(role) +
                      "; `fdi plugins` lists them).");
  }
  OpenedStage opened;
  opened.plugin = loader.Open(plugin_name, &role, where);
  opened.params = Resolve(config, section, opened.plugin->schema(), opened.plugin->name());
  opened.stage = opened.plugin->Create(opened.params);
  return opened;
}

std::vector<Slot> OpenStages(const Config& config, const PluginLoader& loader,
                             std::vector<Params>& resolved,
                             std::map<std::string, std::string>& model_files) {
  std::vector<Slot> slots;
  for (const auto& kind : kSectionKinds) {
    if (!kind.named || !kind.role || *kind.role == Role::kPlant) continue;
    for (const auto& section : config.SectionsWithPrefix(kind.prefix)) {
      OpenedStage opened = OpenStage(config, loader, section, *kind.role);
      resolved.push_back(opened.params);
      if (*kind.role == Role::kModel && opened.params.Has("file")) {
        model_files[section] = opened.params.GetPath("file").string();
      }
      Slot slot;
      slot.plugin = std::move(opened.plugin);
      slot.stage = std::move(opened.stage);
      slots.push_back(std::move(slot));
    }
  }
  // Stages that read a model's inputs get them now, before the graph is ordered.
  for (auto& slot : slots) {
    const std::string& of = slot.stage->network_inputs_of();
    if (of.empty()) continue;
    const Slot* model = FindModel(slots, of);
    if (model == nullptr) {
      throw ConfigError(slot.stage->who() + " reads the inputs of [" + of +
                        "], which is not a [model.NAME] section of this config.");
    }
    slot.stage->AttachNetworkInputs(model->stage->inputs());
  }
  for (auto& slot : slots) slot.in.assign(slot.stage->inputs().size(), 0.0);
  return slots;
}

std::vector<const Stage*> StagesOf(const std::vector<Slot>& slots) {
  std::vector<const Stage*> stages;
  stages.reserve(slots.size());
  for (const auto& slot : slots) stages.push_back(slot.stage.get());
  return stages;
}

void CheckNetworkLinks(const std::vector<Slot>& slots) {
  for (const auto& slot : slots) {
    for (const auto& link : slot.stage->network_links()) {
      if (FindModel(slots, link) == nullptr) {
        throw ConfigError(slot.stage->who() + " consumes the network of [" + link +
                          "], which is not a [model.NAME] section of this config.");
      }
    }
  }
}

void LoadModels(std::vector<Slot>& slots, const std::map<std::string, std::string>& model_files) {
  for (auto& slot : slots) {
    if (slot.stage->role() != Role::kModel) continue;
    auto& model = static_cast<Model&>(*slot.stage);
    if (model.trained()) continue;
    const auto file = model_files.find(model.section());
    if (file == model_files.end()) {
      throw ConfigError(model.who() + " is not trained and has no 'file = PATH' to load it from.");
    }
    std::error_code ec;
    if (!fs::exists(file->second, ec)) {
      throw ConfigError(model.who() + ": model file '" + file->second +
                        "' does not exist; run `fdi train CONFIG` first.");
    }
    model.Load(file->second);
  }
}

void BindAndPrepare(std::vector<Slot>& slots, double sample_period) {
  for (auto& slot : slots) {
    for (const auto& link : slot.stage->network_links()) {
      Slot& other = *FindModel(slots, link);
      auto& model = static_cast<Model&>(*other.stage);
      const NetworkView* view = model.network_view();
      if (view == nullptr) {
        throw ConfigError(slot.stage->who() + " consumes the network of " + model.who() +
                          ", which does not expose one.");
      }
      CheckNetworkView(model, *view);
      slot.stage->BindNetwork(link, *view);
    }
    slot.stage->Prepare(sample_period);
  }
}

}  // namespace fdi::chain
