#include "fdi/chain.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <optional>

#include "adaptation.hpp"
#include "fdi/error.hpp"
#include "fdi/events.hpp"
#include "residual_tests.hpp"
#include "sections.hpp"
#include "stages.hpp"
#include "training.hpp"
#include "wiring.hpp"

namespace fdi {

namespace {

// The bus channels the metrics read: the plant's fault flags, and the judged residuals (each
// once, in test order).
struct MetricsChannels {
  std::vector<std::size_t> faults, residuals;
  std::vector<std::string> fault_names, residual_names;
};

MetricsChannels ListMetricsChannels(const chain::Wiring& w, const Decision& decision) {
  MetricsChannels m;
  const auto& names = w.channels.names();
  for (int c = 0; c < w.plant_count; ++c) {
    const auto channel = static_cast<std::size_t>(w.plant_begin + c);
    if (names[channel].starts_with(kFaultFlagPrefix)) {
      m.faults.push_back(channel);
      m.fault_names.push_back(names[channel].substr(kFaultFlagPrefix.size()));
    }
  }
  for (const JudgedTest& test : decision.tests()) {
    const auto channel = static_cast<std::size_t>(test.residual);
    if (std::find(m.residuals.begin(), m.residuals.end(), channel) != m.residuals.end()) continue;
    m.residuals.push_back(channel);
    m.residual_names.push_back(names[channel]);
  }
  return m;
}

}  // namespace

struct Chain::Impl {
  std::vector<Params> resolved;
  std::shared_ptr<const Plugin> plant_plugin;
  Instance<Stage> plant_stage;
  Plant* plant = nullptr;
  std::vector<chain::Slot> slots;  // in run order
  chain::Wiring main;
  Params run_params;
  std::optional<chain::TrainingData> training;
  std::optional<Decision> decision;
  std::optional<chain::Adaptation> adaptation;
  std::vector<TestSpec> test_specs;
  std::map<std::string, std::string> model_files;  // section -> file
  std::vector<std::filesystem::path> config_files;
  std::vector<char> evaluated;  // per slot: produced limits at this sample
  bool ready = false;
  double sample_period = 1.0;
};

std::unique_ptr<Chain> Chain::Build(const Config& config, const PluginLoader& loader) {
  chain::CheckSections(config);
  if (config.Find("plant") == nullptr) {
    throw ConfigError(config.name() + ": the chain needs a [plant] section.");
  }
  auto impl = std::make_unique<Impl>();
  impl->config_files = config.files();
  chain::OpenedStage plant = chain::OpenStage(config, loader, "plant", Role::kPlant);
  impl->resolved.push_back(plant.params);
  impl->plant_plugin = std::move(plant.plugin);
  impl->plant_stage = std::move(plant.stage);
  impl->plant = static_cast<Plant*>(impl->plant_stage.get());
  impl->sample_period = impl->plant->plant_sample_period();

  std::vector<chain::Slot> unordered =
      chain::OpenStages(config, loader, impl->resolved, impl->model_files);
  const std::vector<const Stage*> stages = chain::StagesOf(unordered);
  const auto order =
      chain::OrderStages(stages, chain::ListChannels(*impl->plant, stages), config.name());
  for (const std::size_t s : order) impl->slots.push_back(std::move(unordered[s]));
  chain::CheckNetworkLinks(impl->slots);
  impl->main = chain::Wire(*impl->plant, chain::StagesOf(impl->slots), true, &config);

  impl->run_params = Resolve(config, "run", chain::RunSchema(), "", {});
  impl->resolved.push_back(impl->run_params);
  impl->training.emplace(config, loader, chain::StagesOf(impl->slots), impl->sample_period,
                         impl->resolved);
  impl->decision =
      chain::MakeDecision(config, impl->slots, impl->main, impl->sample_period, impl->resolved);
  for (const auto& t : impl->decision->tests()) impl->test_specs.push_back(t.spec);
  impl->adaptation.emplace(config, impl->slots, impl->main, impl->sample_period, impl->resolved);
  impl->evaluated.assign(impl->slots.size(), 0);
  return std::unique_ptr<Chain>(new Chain(std::move(impl)));
}

Chain::Chain(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

Chain::~Chain() {
  // Stages die before the plugins (and so the libraries) that made them.
  if (impl_) {
    impl_->slots.clear();
    impl_->training.reset();
    impl_->plant_stage.reset();
  }
}

Plant& Chain::plant() const {
  return *impl_->plant;
}

std::vector<Stage*> Chain::stages() const {
  std::vector<Stage*> stages;
  for (const auto& slot : impl_->slots) stages.push_back(slot.stage.get());
  return stages;
}

const std::vector<TestSpec>& Chain::tests() const {
  return impl_->test_specs;
}

const std::vector<std::string>& Chain::channel_names() const {
  return impl_->main.channels.names();
}

const std::vector<Params>& Chain::resolved() const {
  return impl_->resolved;
}

std::int64_t Chain::warmup_samples() const {
  return impl_->main.warmup;
}

std::uint64_t Chain::default_seed() const {
  return static_cast<std::uint64_t>(impl_->run_params.GetInt("seed"));
}

std::vector<InputFile> Chain::input_files(bool trained_models) const {
  std::vector<InputFile> files;
  for (std::size_t i = 0; i < impl_->config_files.size(); ++i) {
    files.push_back(
        {impl_->config_files[i], i == 0 ? "the chain's config" : "a config it includes"});
  }
  std::vector<std::string> trainable;
  for (const auto& slot : impl_->slots) {
    if (slot.stage->role() == Role::kModel && static_cast<const Model&>(*slot.stage).trainable()) {
      trainable.push_back(slot.stage->section());
    }
  }
  for (const auto& params : impl_->resolved) {
    const bool trains =
        std::find(trainable.begin(), trainable.end(), params.section()) != trainable.end();
    for (const auto& [key, path] : params.Paths()) {
      if (trains && key == "file" && !trained_models) continue;
      files.push_back({path, "[" + params.section() + "] " + key});
    }
  }
  return files;
}

nlohmann::json Chain::plugins() const {
  nlohmann::json list = nlohmann::json::array();
  const auto add = [&](const std::string& section, const Plugin& p) {
    list.push_back({{"section", section},
                    {"name", p.name()},
                    {"version", p.version()},
                    {"role", RoleName(p.role())}});
  };
  add("plant", *impl_->plant_plugin);
  for (const auto& slot : impl_->slots) add(slot.stage->section(), *slot.plugin);
  for (const auto& [section, plugin] : impl_->training->plugins()) add(section, *plugin);
  return list;
}

std::vector<TrainReport> Chain::Train(std::ostream& log, bool if_changed) {
  chain::CheckModelFiles(impl_->slots, impl_->model_files, input_files(false));
  auto reports = chain::TrainModels(impl_->slots, *impl_->training, impl_->model_files,
                                    impl_->resolved, if_changed, log);
  impl_->ready = false;
  return reports;
}

void Chain::Ready() {
  if (impl_->ready) return;
  chain::LoadModels(impl_->slots, impl_->model_files);
  chain::BindAndPrepare(impl_->slots, impl_->sample_period);
  chain::Calibrate(impl_->slots, *impl_->training,
                   impl_->run_params.GetBool("restart_after_warmup"));
  impl_->adaptation->Prepare(impl_->slots, *impl_->training);
  impl_->ready = true;
}

std::vector<std::string> Chain::adapted_models() const {
  return impl_->adaptation->models();
}

std::vector<std::filesystem::path> Chain::SaveAdaptedModels(
    const std::filesystem::path& folder) const {
  std::vector<std::filesystem::path> files;
  for (const std::string& section : impl_->adaptation->models()) {
    for (const auto& slot : impl_->slots) {
      if (slot.stage->section() != section) continue;
      files.push_back(folder / (section + ".json"));
      static_cast<const Model&>(*slot.stage).Save(files.back());
    }
  }
  return files;
}

nlohmann::json Chain::calibration() const {
  nlohmann::json result = nlohmann::json::object();
  for (const auto& slot : impl_->slots) {
    nlohmann::json c = slot.stage->calibration();
    if (!c.is_null()) result[slot.stage->section()] = std::move(c);
  }
  return result;
}

RunResult Chain::Run(std::uint64_t seed, const RunOutputs& outputs) {
  Ready();
  Impl& impl = *impl_;
  chain::Wiring& w = impl.main;
  Plant& plant = *impl.plant;
  Decision& decision = *impl.decision;
  plant.Start(seed);
  w.Resume(0);
  impl.adaptation->Reset(impl.slots);
  for (auto& slot : impl.slots) slot.stage->Reset();
  decision.Reset();
  const MetricsChannels read = ListMetricsChannels(w, decision);
  MetricsAccumulator metrics(read.fault_names, decision.labels(), impl.sample_period,
                             impl.run_params.GetDouble("grace"), read.residual_names);
  std::vector<double> flags(read.faults.size());
  std::vector<double> residuals(read.residuals.size());
  const std::span<double> plant_out(w.bus.data() + w.plant_begin,
                                    static_cast<std::size_t>(w.plant_count));
  std::int64_t k = 0;
  const Stage* running = &plant;  // for messages; null while the chain itself works
  const auto started = std::chrono::steady_clock::now();
  try {
    for (;; ++k) {
      running = &plant;
      if (!plant.Step(plant_out)) break;
      const double t = plant.time();
      if (plant.gap() > 0) {
        // After a gap in the recording the chain starts again: its stages from scratch, its
        // delayed reads and its warm-up from this sample.
        w.Resume(k);
        for (auto& slot : impl.slots) slot.stage->Reset();
        if (outputs.events != nullptr) {
          const std::int64_t gap = plant.gap();
          outputs.events->Write(k, t, "gap", "plant",
                                std::to_string(gap) + (gap == 1 ? " sample" : " samples") +
                                    " missing; warm-up restarts");
        }
      }
      w.bus[0] = t;
      w.Push(0, k);
      // The stages start afresh once every delayed tap holds real samples, so nothing they
      // accumulated from the repeated first sample carries over.
      if (w.warmed(k) && impl.run_params.GetBool("restart_after_warmup")) {
        for (auto& slot : impl.slots) slot.stage->Reset();
      }
      for (std::size_t s = 0; s < impl.slots.size(); ++s) {
        chain::Slot& slot = impl.slots[s];
        running = slot.stage.get();
        w.Gather(s, k, slot.in);
        const std::span<double> out(w.bus.data() + w.out_begin[s], slot.stage->outputs().size());
        impl.evaluated[s] = slot.Step(out);
        for (const double v : out) {
          if (std::isnan(v)) throw RunError("it wrote NaN");
        }
        w.Push(static_cast<int>(s) + 1, k);
      }
      running = nullptr;
      const bool warmup = w.warming(k);
      const Decision::Verdict verdict =
          decision.Judge(k, t, w.bus, impl.evaluated, warmup, outputs.events);
      for (std::size_t f = 0; f < flags.size(); ++f) flags[f] = w.bus[read.faults[f]];
      for (std::size_t j = 0; j < residuals.size(); ++j) residuals[j] = w.bus[read.residuals[j]];
      metrics.Observe(t, flags, verdict.alarm, verdict.isolated, verdict.blind, warmup, residuals);
      if (!warmup && !impl.adaptation->empty()) {
        impl.adaptation->Observe(k, t, w, impl.slots, verdict.alarm, verdict.blind, outputs.events);
      }
      if (outputs.traces != nullptr) outputs.traces->Write(w.bus);
    }
  } catch (const ConfigError&) {
    throw;
  } catch (const std::exception& e) {
    const std::string who = running != nullptr ? running->who() : std::string("the chain");
    const std::string message = who + " failed at sample " + std::to_string(k) +
                                " (t = " + parse::Format(plant.time()) + " s): " + e.what();
    // A bad data file stays a bad input; anything else is a failure while running.
    if (dynamic_cast<const DataError*>(&e) != nullptr) throw DataError(message);
    throw RunError(message);
  }
  RunResult result;
  result.compute_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  result.metrics = metrics.Finish();
  result.seed = seed;
  result.adaptation = impl.adaptation->Report();
  return result;
}

}  // namespace fdi
