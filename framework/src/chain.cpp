#include "fdi/chain.hpp"

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <ostream>
#include <set>

#include "fdi/error.hpp"

namespace fdi {

namespace fs = std::filesystem;

namespace {

// The framework's own sections and their keys.
void DeclareRunParams(ParamSchema& s) {
  s.Add("seed", 1, "", "Seed of the plant's random generators for `fdi run`").Min(0);
  s.Add("grace", 30.0, "s",
        "After each fault episode, alarms within this time are not counted as false")
      .Min(0);
}
void DeclareTrainParams(ParamSchema& s) {
  s.Add("data", ParamType::kList, "", "",
        "Sections [data.NAME] of fault-free plants (simulated or recorded) to train and "
        "calibrate on");
  s.Add("validation_fraction", 0.2, "1",
        "Share of each data source, taken from its end, held out for validation")
      .Min(0.0)
      .Max(0.9);
  s.Add("seed", 1, "", "Seed of the data plants' noise and of training").Min(0);
}
void DeclareTestParams(ParamSchema& s) {
  s.Required("residual", ParamType::kString, "", "The residual channel this test judges");
  s.Optional("threshold", ParamType::kString, "",
             "A [threshold.NAME] section whose limits judge the residual");
  s.Optional("detector", ParamType::kString, "",
             "A [detector.NAME] section run on the residual whose state is the alarm");
  s.Add("gates", ParamType::kList, "", "",
        "[detector.NAME] sections on the inputs: the test is suspended while any is active");
  s.Add("faults", ParamType::kList, "", "", "The faults this test indicates (its signature)");
}

const ParamSchema& RunSchema() {
  static const ParamSchema schema = [] {
    ParamSchema s;
    DeclareRunParams(s);
    return s;
  }();
  return schema;
}
const ParamSchema& TrainSchema() {
  static const ParamSchema schema = [] {
    ParamSchema s;
    DeclareTrainParams(s);
    return s;
  }();
  return schema;
}
const ParamSchema& TestSchema() {
  static const ParamSchema schema = [] {
    ParamSchema s;
    DeclareTestParams(s);
    return s;
  }();
  return schema;
}

// Section prefixes and the role each expects.
struct SectionKind {
  std::string_view prefix;
  Role role;
};
constexpr SectionKind kStageSections[] = {
    {"model", Role::kModel},
    {"residual", Role::kResidualGenerator},
    {"threshold", Role::kThreshold},
    {"detector", Role::kChangeDetector},
};

int RoleRank(Role role) {
  return static_cast<int>(role);
}

std::string Join(const std::vector<std::string>& words, std::string_view separator = ", ") {
  std::string text;
  for (std::size_t i = 0; i < words.size(); ++i) {
    if (i > 0) text += separator;
    text += words[i];
  }
  return text;
}

std::string Describe(const Stage& stage) {
  return "[" + stage.section() + "] (plugin " + stage.plugin() + ")";
}

struct Tap {
  int channel;
  int delay;
};

// A model that exposes a network view promises that the view computes what Predict does: check
// at the input centre and at one scale step either side of it, channel by channel in turn.
void CheckNetworkView(Model& model, const NetworkView& view) {
  view.Check();
  const auto n = static_cast<std::size_t>(view.input_size());
  if (n != model.inputs().size() ||
      static_cast<std::size_t>(view.output_size()) != model.outputs().size()) {
    throw DataError(Describe(model) + ": its network view has " + std::to_string(n) +
                    " inputs and " + std::to_string(view.output_size()) +
                    " outputs; the model has " + std::to_string(model.inputs().size()) + " and " +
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
        throw DataError(Describe(model) + ": its network view gives " + parse::Format(e) +
                        " for output '" + model.outputs()[o].name + "' where the model predicts " +
                        parse::Format(y[o]) + "; a stage bounding the network would bound " +
                        "something else, so the chain refuses to run.");
      }
    }
  }
  model.Reset();
}

}  // namespace

// A stage in run order, with the plugin that made it.
struct Slot {
  std::shared_ptr<const Plugin> plugin;
  Instance<Stage> stage;
  std::vector<double> in;
  bool flag = false;  // threshold: evaluated at this sample; detector: active

  // One sample of the stage, from the gathered inputs `in` into `out`.
  void Step(std::span<double> out) {
    switch (stage->role()) {
      case Role::kModel: static_cast<Model&>(*stage).Predict(in, out); break;
      case Role::kResidualGenerator:
        static_cast<ResidualGenerator&>(*stage).Compute(in, out);
        break;
      case Role::kThreshold: flag = static_cast<Threshold&>(*stage).Evaluate(in, out); break;
      case Role::kChangeDetector:
        flag = static_cast<ChangeDetector&>(*stage).Update(in, out);
        break;
      case Role::kPlant: FDI_DEMAND(false, "the plant is not a slot");
    }
  }
};

// A test resolved to bus indices.
struct TestSlot {
  TestSpec spec;
  int residual = -1;
  int threshold_slot = -1;
  int lo = -1;
  int hi = -1;
  int detector = -1;  // index of the detector's `active` channel
  std::vector<int> gates;
  int alarm_channel = -1;
  std::uint64_t bit = 0;
  // run state
  bool open_since_evaluation = true;  // gate open at every sample since the last evaluation
  bool alarm = false;
};

// The chain bound to one plant: names resolved to indices, buffers allocated.
struct Wiring {
  Plant* plant = nullptr;
  std::vector<std::string> names;  // bus channel names; 0 is `t`
  std::vector<ChannelKind> kinds;
  std::vector<double> bus;
  int plant_begin = 1;
  int plant_count = 0;
  std::vector<int> out_begin;                // per slot
  std::vector<std::vector<Tap>> taps;        // per slot
  std::vector<int> history_depth;            // per channel: longest delay read (0 = none)
  std::vector<std::vector<double>> history;  // per channel: ring of >= depth + 1 samples
  std::vector<std::int64_t> history_mask;    // per channel: ring size - 1 (a power of two)
  std::vector<std::vector<int>> tapped_out;  // per producer (0 = plant, s + 1 = slot s)
  std::vector<int> producer;                 // per channel: -1 plant/t, else slot
  int warmup = 0;

  int Find(std::string_view name) const {
    for (std::size_t i = 0; i < names.size(); ++i) {
      if (names[i] == name) return static_cast<int>(i);
    }
    return -1;
  }

  void Push(int producer_index, std::int64_t k) {
    for (const int ch : tapped_out[producer_index]) {
      history[ch][static_cast<std::size_t>(k & history_mask[ch])] = bus[ch];
    }
  }

  void Gather(std::size_t slot, std::int64_t k, std::vector<double>& in) const {
    const auto& t = taps[slot];
    for (std::size_t i = 0; i < t.size(); ++i) {
      const Tap& tap = t[i];
      if (tap.delay == 0) {
        in[i] = bus[tap.channel];
      } else {
        const std::int64_t at = std::max<std::int64_t>(k - tap.delay, 0);
        in[i] = history[tap.channel][static_cast<std::size_t>(at & history_mask[tap.channel])];
      }
    }
  }
};

struct Chain::Impl {
  std::vector<Params> resolved;
  std::shared_ptr<const Plugin> plant_plugin;
  Instance<Stage> plant_stage;
  Plant* plant = nullptr;
  std::vector<Slot> slots;
  std::vector<TestSlot> tests;
  std::vector<TestSpec> test_specs;
  std::vector<std::string> isolation_labels;
  std::vector<std::pair<std::uint64_t, int>> signatures;  // fault class signature -> label
  int unknown_label = -1;
  int ambiguous_label = -1;

  int Isolate(std::uint64_t pattern) const;
  Wiring main;
  Params run_params;
  Params train_params;
  bool has_train = false;
  std::vector<std::pair<std::string, std::shared_ptr<const Plugin>>> data_plugins;
  std::vector<Params> data_params;
  std::map<std::string, std::string> model_files;  // section -> file
  bool ready = false;
  double sample_period = 1.0;

  Wiring Wire(Plant& plant, bool main_plant) const;
  Instance<Stage> MakeDataPlant(std::size_t i) const;
  void Calibrate();
  TrainingSet Assemble(const Model& model) const;
};

Wiring Chain::Impl::Wire(Plant& p, bool main_plant) const {
  Wiring w;
  w.plant = &p;
  w.names.push_back("t");
  w.kinds.push_back(ChannelKind::kDerived);
  w.producer.push_back(-1);
  const auto add = [&](const ChannelDecl& decl, int producer, const std::string& who) {
    const int existing = w.Find(decl.name);
    if (existing >= 0) {
      const std::string first =
          w.producer[existing] < 0
              ? (existing == 0 ? std::string("the chain (time)") : Describe(*w.plant))
              : Describe(*slots[w.producer[existing]].stage);
      throw ConfigError(who + " writes channel '" + decl.name + "', which " + first +
                        " writes already: every channel has one writer.");
    }
    w.names.push_back(decl.name);
    w.kinds.push_back(decl.kind);
    w.producer.push_back(producer);
  };
  for (const auto& decl : p.outputs()) add(decl, -1, Describe(p));
  w.plant_count = static_cast<int>(p.outputs().size());
  for (std::size_t s = 0; s < slots.size(); ++s) {
    w.out_begin.push_back(static_cast<int>(w.names.size()));
    for (const auto& decl : slots[s].stage->outputs()) {
      add(decl, static_cast<int>(s), Describe(*slots[s].stage));
    }
  }
  w.history_depth.assign(w.names.size(), 0);
  for (std::size_t s = 0; s < slots.size(); ++s) {
    const Stage& stage = *slots[s].stage;
    std::vector<Tap> taps;
    for (const auto& ref : stage.inputs()) {
      const int ch = w.Find(ref.name);
      if (ch < 0) {
        std::vector<std::string> available(w.names.begin(), w.names.end());
        throw ConfigError(Describe(stage) + " reads channel '" + ref.name + "', which " +
                          (main_plant ? "nothing in the chain" : Describe(p) + " and the chain") +
                          " writes. The channels are: " + Join(available) + ".");
      }
      if (w.producer[ch] >= static_cast<int>(s)) {
        throw ConfigError(Describe(stage) + " reads channel '" + ref.name + "', written by " +
                          Describe(*slots[w.producer[ch]].stage) +
                          ", which runs later: the stages form a cycle.");
      }
      taps.push_back(Tap{ch, ref.delay});
      w.history_depth[ch] = std::max(w.history_depth[ch], ref.delay);
      w.warmup = std::max(w.warmup, ref.delay);
    }
    w.taps.push_back(std::move(taps));
  }
  w.history.resize(w.names.size());
  w.history_mask.assign(w.names.size(), 0);
  w.tapped_out.resize(slots.size() + 1);
  for (std::size_t ch = 0; ch < w.names.size(); ++ch) {
    if (w.history_depth[ch] == 0) continue;
    // A power of two, so the ring index is a mask, not a division, at every sample.
    const std::size_t size = std::bit_ceil(static_cast<std::size_t>(w.history_depth[ch]) + 1);
    w.history[ch].assign(size, 0.0);
    w.history_mask[ch] = static_cast<std::int64_t>(size) - 1;
    w.tapped_out[static_cast<std::size_t>(w.producer[ch] + 1)].push_back(static_cast<int>(ch));
  }
  w.bus.assign(w.names.size(), 0.0);
  return w;
}

std::unique_ptr<Chain> Chain::Build(const Config& config, const PluginLoader& loader) {
  auto impl = std::make_unique<Impl>();
  // Every section must be one the framework knows.
  std::vector<std::string> stage_sections;
  for (const auto& section : config.sections()) {
    const std::string& name = section.name;
    const auto dot = name.find('.');
    const std::string prefix = name.substr(0, dot);
    // [scenario] belongs to plants whose `scenario =` names this very file.
    const bool known = name == "plant" || name == "run" || name == "train" || name == "scenario" ||
                       (dot != std::string::npos &&
                        (prefix == "model" || prefix == "residual" || prefix == "threshold" ||
                         prefix == "detector" || prefix == "test" || prefix == "data"));
    if (!known) {
      std::string suggestion;
      std::size_t best = 99;
      for (const char* candidate : {"plant", "run", "train", "model", "residual", "threshold",
                                    "detector", "test", "data"}) {
        const std::size_t d = parse::EditDistance(prefix, candidate);
        if (d < best) {
          best = d;
          suggestion = candidate;
        }
      }
      throw ConfigError(section.origin + ": unknown section [" + name +
                        "]. Sections are [plant], [run], [train], [scenario], and [model.NAME], "
                        "[residual.NAME], [threshold.NAME], [detector.NAME], [test.NAME], "
                        "[data.NAME]" +
                        (best <= 2 ? "; did you mean [" + suggestion +
                                         (dot == std::string::npos ? "" : name.substr(dot)) + "]?"
                                   : "."));
    }
  }

  const auto open_stage = [&](const std::string& section, Role role) {
    const std::string plugin_name = config.Value(section, "plugin");
    const std::string where = config.Origin(section) + ": [" + section + "]";
    if (plugin_name.empty()) {
      throw ConfigError(where + " needs 'plugin = NAME' (a " + RoleName(role) +
                        "; `fdi plugins` lists them).");
    }
    auto plugin = loader.Open(plugin_name, &role, where);
    Params params = Resolve(config, section, plugin->schema(), plugin->name());
    auto stage = plugin->Create(params);
    impl->resolved.push_back(params);
    return std::make_tuple(plugin, std::move(stage), params);
  };

  if (config.Find("plant") == nullptr) {
    throw ConfigError(config.name() + ": the chain needs a [plant] section.");
  }
  {
    auto [plugin, stage, params] = open_stage("plant", Role::kPlant);
    impl->plant_plugin = plugin;
    impl->plant_stage = std::move(stage);
    impl->plant = static_cast<Plant*>(impl->plant_stage.get());
  }
  impl->sample_period = impl->plant->plant_sample_period();

  std::vector<Slot> unordered;
  for (const auto& kind : kStageSections) {
    for (const auto& section : config.SectionsWithPrefix(kind.prefix)) {
      auto [plugin, stage, params] = open_stage(section, kind.role);
      if (kind.role == Role::kModel && params.Has("file")) {
        impl->model_files[section] = params.GetPath("file").string();
      }
      Slot slot;
      slot.plugin = plugin;
      slot.stage = std::move(stage);
      slot.in.assign(slot.stage->inputs().size(), 0.0);
      unordered.push_back(std::move(slot));
    }
  }

  // Stages that read a model's inputs get them now, before the graph is ordered.
  for (auto& slot : unordered) {
    const std::string& of = slot.stage->network_inputs_of();
    if (of.empty()) continue;
    const auto model = std::find_if(unordered.begin(), unordered.end(), [&](const Slot& o) {
      return o.stage->section() == of && o.stage->role() == Role::kModel;
    });
    if (model == unordered.end()) {
      throw ConfigError(Describe(*slot.stage) + " reads the inputs of [" + of +
                        "], which is not a [model.NAME] section of this config.");
    }
    slot.stage->AttachNetworkInputs(model->stage->inputs());
    slot.in.assign(slot.stage->inputs().size(), 0.0);
  }

  // Order the stages so each runs after the writers of the channels it reads (Kahn's
  // algorithm; among stages that may run, the earlier role and then config order go first).
  std::map<std::string, std::size_t> writer;
  for (std::size_t s = 0; s < unordered.size(); ++s) {
    for (const auto& out : unordered[s].stage->outputs()) {
      std::string first;
      if (out.name == "t") first = "the chain (time)";
      for (const auto& p : impl->plant->outputs()) {
        if (p.name == out.name) first = Describe(*impl->plant);
      }
      if (auto it = writer.find(out.name); it != writer.end()) {
        first = Describe(*unordered[it->second].stage);
      }
      if (!first.empty()) {
        throw ConfigError(Describe(*unordered[s].stage) + " writes channel '" + out.name +
                          "', which " + first + " writes already: every channel has one writer.");
      }
      writer.emplace(out.name, s);
    }
  }
  std::vector<std::set<std::size_t>> needs(unordered.size());
  for (std::size_t s = 0; s < unordered.size(); ++s) {
    for (const auto& in : unordered[s].stage->inputs()) {
      if (auto it = writer.find(in.name); it != writer.end() && it->second != s) {
        needs[s].insert(it->second);
      }
    }
  }
  std::vector<bool> placed(unordered.size(), false);
  for (std::size_t round = 0; round < unordered.size(); ++round) {
    std::size_t pick = unordered.size();
    for (std::size_t s = 0; s < unordered.size(); ++s) {
      if (placed[s]) continue;
      const bool free =
          std::all_of(needs[s].begin(), needs[s].end(), [&](std::size_t n) { return placed[n]; });
      if (free && (pick == unordered.size() || RoleRank(unordered[s].stage->role()) <
                                                   RoleRank(unordered[pick].stage->role()))) {
        pick = s;
      }
    }
    if (pick == unordered.size()) {
      std::vector<std::string> stuck;
      for (std::size_t s = 0; s < unordered.size(); ++s) {
        if (!placed[s]) stuck.push_back("[" + unordered[s].stage->section() + "]");
      }
      throw ConfigError(config.name() + ": the stages " + Join(stuck) +
                        " read each other's channels in a cycle.");
    }
    placed[pick] = true;
    impl->slots.push_back(std::move(unordered[pick]));
  }

  // Network links must name model sections.
  for (const auto& slot : impl->slots) {
    for (const auto& link : slot.stage->network_links()) {
      const bool found = std::any_of(impl->slots.begin(), impl->slots.end(), [&](const Slot& o) {
        return o.stage->section() == link && o.stage->role() == Role::kModel;
      });
      if (!found) {
        throw ConfigError(Describe(*slot.stage) + " consumes the network of [" + link +
                          "], which is not a [model.NAME] section of this config.");
      }
    }
  }

  impl->main = impl->Wire(*impl->plant, true);
  Wiring& w = impl->main;

  // Framework sections.
  impl->run_params = Resolve(config, "run", RunSchema(), "", {});
  impl->resolved.push_back(impl->run_params);
  impl->has_train = config.Find("train") != nullptr;
  impl->train_params = Resolve(config, "train", TrainSchema(), "", {});
  if (impl->has_train) impl->resolved.push_back(impl->train_params);
  for (const auto& name : impl->train_params.GetList("data")) {
    if (config.Find(name) == nullptr || !name.starts_with("data.")) {
      throw ConfigError(config.Origin("train") + ": [train] data names '" + name +
                        "', which is not a [data.NAME] section of this config.");
    }
  }
  for (const auto& section : config.SectionsWithPrefix("data")) {
    auto [plugin, stage, params] = open_stage(section, Role::kPlant);
    const auto& data = impl->train_params.GetList("data");
    if (std::find(data.begin(), data.end(), section) == data.end()) {
      throw ConfigError(config.Origin(section) + ": [" + section +
                        "] is not used: list it in [train] data.");
    }
    // Check now that the data plant provides what the stages read.
    auto* data_plant = static_cast<Plant*>(stage.get());
    impl->Wire(*data_plant, false);
    if (std::abs(data_plant->plant_sample_period() - impl->sample_period) >
        1e-9 * impl->sample_period) {
      throw ConfigError(config.Origin(section) + ": [" + section + "] samples every " +
                        parse::Format(data_plant->plant_sample_period()) + " s, [plant] every " +
                        parse::Format(impl->sample_period) +
                        " s: delays are counted in samples, so they must agree.");
    }
    impl->data_plugins.emplace_back(section, plugin);
    impl->data_params.push_back(params);
  }

  // Residual tests and the fault-signature table.
  const auto slot_of = [&](const std::string& section, Role role, const std::string& who) {
    for (std::size_t s = 0; s < impl->slots.size(); ++s) {
      if (impl->slots[s].stage->section() == section) {
        if (impl->slots[s].stage->role() != role) {
          throw ConfigError(who + " names [" + section + "], which is a " +
                            RoleName(impl->slots[s].stage->role()) + ", not a " + RoleName(role) +
                            ".");
        }
        return static_cast<int>(s);
      }
    }
    throw ConfigError(who + " names [" + section + "], which is not a section of this config.");
  };
  std::vector<std::string> faults;
  const auto test_sections = config.SectionsWithPrefix("test");
  if (test_sections.size() > 64) throw ConfigError(config.name() + ": more than 64 tests.");
  for (const auto& section : test_sections) {
    Params params = Resolve(config, section, TestSchema(), "", {});
    impl->resolved.push_back(params);
    const std::string who = config.Origin(section) + ": [" + section + "]";
    TestSlot t;
    t.spec.section = section;
    t.spec.residual = params.GetString("residual");
    t.spec.threshold = params.Has("threshold") ? params.GetString("threshold") : "";
    t.spec.detector = params.Has("detector") ? params.GetString("detector") : "";
    t.spec.gates = params.GetList("gates");
    t.spec.faults = params.GetList("faults");
    t.residual = w.Find(t.spec.residual);
    if (t.residual < 0) {
      throw ConfigError(who + " judges residual channel '" + t.spec.residual +
                        "', which nothing in the chain writes. The channels are: " + Join(w.names) +
                        ".");
    }
    if (t.spec.threshold.empty() == t.spec.detector.empty()) {
      throw ConfigError(who +
                        " needs exactly one of 'threshold = [threshold.NAME]' and "
                        "'detector = [detector.NAME]'.");
    }
    if (!t.spec.threshold.empty()) {
      t.threshold_slot = slot_of(t.spec.threshold, Role::kThreshold, who);
      t.lo = w.out_begin[static_cast<std::size_t>(t.threshold_slot)];
      t.hi = t.lo + 1;
    } else {
      const int s = slot_of(t.spec.detector, Role::kChangeDetector, who);
      t.detector = w.out_begin[static_cast<std::size_t>(s)];
    }
    for (const auto& gate : t.spec.gates) {
      t.gates.push_back(
          w.out_begin[static_cast<std::size_t>(slot_of(gate, Role::kChangeDetector, who))]);
    }
    for (const auto& f : t.spec.faults) {
      if (std::find(faults.begin(), faults.end(), f) == faults.end()) faults.push_back(f);
    }
    t.bit = std::uint64_t{1} << impl->tests.size();
    t.alarm_channel = static_cast<int>(w.names.size());
    w.names.push_back(section + ".alarm");
    w.kinds.push_back(ChannelKind::kDerived);
    w.producer.push_back(-1);
    impl->test_specs.push_back(t.spec);
    impl->tests.push_back(std::move(t));
  }
  w.names.push_back("blind");
  w.kinds.push_back(ChannelKind::kDerived);
  w.producer.push_back(-1);
  w.bus.assign(w.names.size(), 0.0);
  w.history_depth.resize(w.names.size(), 0);
  w.history.resize(w.names.size());
  w.history_mask.resize(w.names.size(), 0);

  // Each fault's signature is the set of tests that list it; faults with equal signatures share
  // a label ("a|b"). See Impl::Isolate for how an alarm pattern is matched to them.
  std::map<std::uint64_t, std::vector<std::string>> by_pattern;
  for (const auto& f : faults) {
    std::uint64_t pattern = 0;
    for (const auto& t : impl->tests) {
      if (std::find(t.spec.faults.begin(), t.spec.faults.end(), f) != t.spec.faults.end()) {
        pattern |= t.bit;
      }
    }
    by_pattern[pattern].push_back(f);
  }
  for (const auto& [pattern, names] : by_pattern) {
    impl->signatures.emplace_back(pattern, static_cast<int>(impl->isolation_labels.size()));
    impl->isolation_labels.push_back(Join(names, "|"));
  }
  impl->unknown_label = static_cast<int>(impl->isolation_labels.size());
  impl->isolation_labels.push_back("unknown");
  impl->ambiguous_label = static_cast<int>(impl->isolation_labels.size());
  impl->isolation_labels.push_back("ambiguous");

  return std::unique_ptr<Chain>(new Chain(std::move(impl)));
}

Chain::Chain(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

Chain::~Chain() {
  // Stages die before the plugins (and so the libraries) that made them.
  if (impl_) {
    impl_->slots.clear();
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
  return impl_->main.names;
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
  for (const auto& [section, plugin] : impl_->data_plugins) add(section, *plugin);
  return list;
}

Instance<Stage> Chain::Impl::MakeDataPlant(std::size_t i) const {
  return data_plugins[i].second->Create(data_params[i]);
}

TrainingSet Chain::Impl::Assemble(const Model& model) const {
  const auto& data = train_params.GetList("data");
  if (!has_train || data.empty()) {
    throw ConfigError("[" + model.section() +
                      "] needs training data: add a [train] section "
                      "with data = data.NAME and a [data.NAME] plant (csv_replay of a fault-free "
                      "recording, or a simulated plant).");
  }
  const double fraction = train_params.GetDouble("validation_fraction");
  const auto seed = static_cast<std::uint64_t>(train_params.GetInt("seed"));
  std::vector<std::vector<double>> x_train, y_train, x_valid, y_valid;
  Eigen::VectorXd noise = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(model.targets().size()));
  for (std::size_t i = 0; i < data_plugins.size(); ++i) {
    auto stage = MakeDataPlant(i);
    auto& source = static_cast<Plant&>(*stage);
    const std::string who = Describe(source);
    // The columns this model needs, as plant channel indices.
    std::vector<int> input_channels, target_channels;
    int depth = 0;
    const auto channel = [&](const std::string& name) {
      for (std::size_t c = 0; c < source.outputs().size(); ++c) {
        if (source.outputs()[c].name == name) return static_cast<int>(c);
      }
      throw ConfigError(who + " has no channel '" + name + "', which [" + model.section() +
                        "] needs to train; a model trains on plant channels only.");
    };
    for (const auto& ref : model.inputs()) {
      input_channels.push_back(channel(ref.name));
      depth = std::max(depth, ref.delay);
    }
    for (std::size_t m = 0; m < model.targets().size(); ++m) {
      const int c = channel(model.targets()[m]);
      target_channels.push_back(c);
      noise[static_cast<Eigen::Index>(m)] = source.outputs()[static_cast<std::size_t>(c)].noise_std;
    }
    source.Start(seed + i);
    std::vector<double> sample(source.outputs().size());
    std::vector<std::vector<double>> rows;
    while (source.Step(sample)) rows.push_back(sample);
    const auto n = static_cast<std::int64_t>(rows.size());
    const std::int64_t usable = n - depth;
    if (usable < 2) {
      throw ConfigError(who + " gave " + std::to_string(n) + " samples, too few to train [" +
                        model.section() + "] with delays up to " + std::to_string(depth) + ".");
    }
    const auto n_valid =
        static_cast<std::int64_t>(std::floor(fraction * static_cast<double>(usable)));
    for (std::int64_t k = depth; k < n; ++k) {
      std::vector<double> x, y;
      for (std::size_t j = 0; j < input_channels.size(); ++j) {
        x.push_back(rows[static_cast<std::size_t>(k - model.inputs()[j].delay)]
                        [static_cast<std::size_t>(input_channels[j])]);
      }
      for (const int c : target_channels)
        y.push_back(rows[static_cast<std::size_t>(k)][static_cast<std::size_t>(c)]);
      const bool validation = k >= n - n_valid;
      (validation ? x_valid : x_train).push_back(std::move(x));
      (validation ? y_valid : y_train).push_back(std::move(y));
    }
  }
  const auto to_matrix = [](const std::vector<std::vector<double>>& rows, std::size_t cols) {
    Eigen::MatrixXd m(static_cast<Eigen::Index>(rows.size()), static_cast<Eigen::Index>(cols));
    for (std::size_t r = 0; r < rows.size(); ++r) {
      for (std::size_t c = 0; c < cols; ++c) {
        m(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c)) = rows[r][c];
      }
    }
    return m;
  };
  TrainingSet set;
  set.inputs = to_matrix(x_train, model.inputs().size());
  set.targets = to_matrix(y_train, model.targets().size());
  set.validation_inputs = to_matrix(x_valid, model.inputs().size());
  set.validation_targets = to_matrix(y_valid, model.targets().size());
  set.target_noise_std = noise;
  set.seed = seed;
  return set;
}

std::vector<TrainReport> Chain::Train(std::ostream& log) {
  std::vector<TrainReport> reports;
  for (auto& slot : impl_->slots) {
    if (slot.stage->role() != Role::kModel) continue;
    auto& model = static_cast<Model&>(*slot.stage);
    if (!model.trainable()) continue;
    const auto file = impl_->model_files.find(model.section());
    if (file == impl_->model_files.end()) {
      throw ConfigError("[" + model.section() + "] (plugin " + model.plugin() +
                        ") is trainable but has no 'file = PATH' to save the trained model to.");
    }
    TrainReport report;
    report.section = model.section();
    report.file = file->second;
    const TrainingSet data = impl_->Assemble(model);
    report.training_rows = data.inputs.rows();
    report.validation_rows = data.validation_inputs.rows();
    log << "training [" << model.section() << "] (plugin " << model.plugin() << ") on "
        << report.training_rows << " samples, validating on " << report.validation_rows << "\n";
    report.summary = model.Train(data);
    std::error_code ec;
    fs::create_directories(report.file.parent_path(), ec);
    model.Save(report.file);
    log << "  stopped: " << report.summary.stop_reason << " after " << report.summary.epochs
        << " epochs, " << report.summary.seconds << " s\n"
        << "  train MSE " << report.summary.train_mse << ", validation MSE "
        << report.summary.validation_mse << "\n";
    // The model's own figures, those that fit on a line (lists and tables stay in the file).
    for (const auto& [key, value] : report.summary.details.items()) {
      if (value.is_primitive()) log << "  " << key << ": " << value.dump() << "\n";
    }
    log << "  saved to " << report.file.string() << "\n";
    reports.push_back(std::move(report));
  }
  impl_->ready = false;
  return reports;
}

void Chain::Ready() {
  if (impl_->ready) return;
  for (auto& slot : impl_->slots) {
    if (slot.stage->role() != Role::kModel) continue;
    auto& model = static_cast<Model&>(*slot.stage);
    if (model.trained()) continue;
    const auto file = impl_->model_files.find(model.section());
    if (file == impl_->model_files.end()) {
      throw ConfigError("[" + model.section() + "] (plugin " + model.plugin() +
                        ") is not trained and has no 'file = PATH' to load it from.");
    }
    std::error_code ec;
    if (!fs::exists(file->second, ec)) {
      throw ConfigError("[" + model.section() + "] (plugin " + model.plugin() + "): model file '" +
                        file->second + "' does not exist; run `fdi train CONFIG` first.");
    }
    model.Load(file->second);
  }
  for (auto& slot : impl_->slots) {
    for (const auto& link : slot.stage->network_links()) {
      for (const auto& other : impl_->slots) {
        if (other.stage->section() != link) continue;
        const NetworkView* view = static_cast<const Model&>(*other.stage).network_view();
        if (view == nullptr) {
          throw ConfigError(Describe(*slot.stage) + " consumes the network of " +
                            Describe(*other.stage) + ", which does not expose one.");
        }
        CheckNetworkView(static_cast<Model&>(*other.stage), *view);
        slot.stage->BindNetwork(link, *view);
      }
    }
    slot.stage->Prepare(impl_->sample_period);
  }
  impl_->Calibrate();
  impl_->ready = true;
}

void Chain::Impl::Calibrate() {
  const auto pending = [&] {
    return std::any_of(slots.begin(), slots.end(),
                       [](const Slot& s) { return s.stage->needs_calibration(); });
  };
  if (!pending()) return;
  if (!has_train || data_plugins.empty()) {
    std::vector<std::string> names;
    for (const auto& s : slots) {
      if (s.stage->needs_calibration()) names.push_back(Describe(*s.stage));
    }
    throw ConfigError(Join(names) +
                      " calibrate on fault-free data: add a [train] section with "
                      "data = data.NAME and a [data.NAME] source.");
  }
  const auto seed = static_cast<std::uint64_t>(train_params.GetInt("seed"));
  // Each pass calibrates the stages whose inputs come from stages that are ready; a stage that
  // reads a stage still calibrating waits for the next pass.
  for (std::size_t pass = 0; pending(); ++pass) {
    FDI_DEMAND(pass <= slots.size(), "calibration passes are bounded by the stage count");
    std::vector<char> is_ready(slots.size()), observe(slots.size());
    for (std::size_t i = 0; i < data_plugins.size(); ++i) {
      auto stage = MakeDataPlant(i);
      auto& source = static_cast<Plant&>(*stage);
      Wiring w = Wire(source, false);
      for (std::size_t s = 0; s < slots.size(); ++s) {
        bool inputs_ready = true;
        for (const auto& tap : w.taps[s]) {
          const int p = w.producer[static_cast<std::size_t>(tap.channel)];
          if (p >= 0 && !is_ready[static_cast<std::size_t>(p)]) inputs_ready = false;
        }
        const bool needs = slots[s].stage->needs_calibration();
        is_ready[s] = inputs_ready && !needs;
        observe[s] = inputs_ready && needs;
      }
      // The held-out rows, for stages that observe only those: the last
      // floor(fraction * (n - warm-up)) samples, a subset of what each model held out in
      // Assemble (all rows when nothing is held out).
      std::int64_t held_out_from = 0;
      const bool held_out = std::any_of(slots.begin(), slots.end(), [](const Slot& s) {
        return s.stage->needs_calibration() && s.stage->calibrates_on_held_out();
      });
      if (held_out) {
        std::int64_t n = source.expected_samples();
        if (n < 0) {
          source.Start(seed + i);
          std::vector<double> sample(source.outputs().size());
          for (n = 0; source.Step(sample);) ++n;
        }
        const double fraction = train_params.GetDouble("validation_fraction");
        const auto n_valid = static_cast<std::int64_t>(
            std::floor(fraction * static_cast<double>(std::max<std::int64_t>(n - w.warmup, 0))));
        held_out_from = n_valid > 0 ? n - n_valid : 0;
      }
      source.Start(seed + i);
      for (auto& slot : slots) slot.stage->Reset();
      const std::span<double> plant_out(w.bus.data() + w.plant_begin,
                                        static_cast<std::size_t>(w.plant_count));
      for (std::int64_t k = 0; source.Step(plant_out); ++k) {
        w.bus[0] = source.start_time() + static_cast<double>(k) * sample_period;
        w.Push(0, k);
        for (std::size_t s = 0; s < slots.size(); ++s) {
          if (!is_ready[s] && !observe[s]) continue;
          Slot& slot = slots[s];
          w.Gather(s, k, slot.in);
          if (observe[s]) {
            if (k >= w.warmup && (k >= held_out_from || !slot.stage->calibrates_on_held_out())) {
              slot.stage->ObserveCalibration(slot.in);
            }
            continue;
          }
          const std::span<double> out(w.bus.data() + w.out_begin[s], slot.stage->outputs().size());
          slot.Step(out);
          w.Push(static_cast<int>(s) + 1, k);
        }
      }
    }
    for (std::size_t s = 0; s < slots.size(); ++s) {
      if (observe[s]) slots[s].stage->FinishCalibration();
    }
  }
  for (auto& slot : slots) slot.stage->Reset();
}

// The alarm pattern p is explained by the fault classes whose signature contains it (every
// alarmed test is one the fault sets off); of those, the most specific (fewest tests in its
// signature) wins. No class: "unknown"; several equally specific: "ambiguous".
int Chain::Impl::Isolate(std::uint64_t pattern) const {
  if (pattern == 0) return -1;
  int best = unknown_label;
  int best_size = 65;
  for (const auto& [signature, label] : signatures) {
    if ((pattern & ~signature) != 0) continue;
    const int size = std::popcount(signature);
    if (size < best_size) {
      best = label;
      best_size = size;
    } else if (size == best_size) {
      best = ambiguous_label;
    }
  }
  return best;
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
  Wiring& w = impl.main;
  Plant& plant = *impl.plant;
  plant.Start(seed);
  for (auto& slot : impl.slots) slot.stage->Reset();
  for (auto& t : impl.tests) {
    t.alarm = false;
    t.open_since_evaluation = true;
  }
  std::vector<int> fault_channels;
  std::vector<std::string> fault_names;
  for (int c = 0; c < w.plant_count; ++c) {
    const std::string& name = w.names[static_cast<std::size_t>(w.plant_begin + c)];
    if (name.starts_with(kFaultFlagPrefix)) {
      fault_channels.push_back(w.plant_begin + c);
      fault_names.push_back(name.substr(kFaultFlagPrefix.size()));
    }
  }
  MetricsAccumulator metrics(fault_names, impl.isolation_labels, impl.sample_period,
                             impl.run_params.GetDouble("grace"));
  std::vector<double> flags(fault_channels.size());
  const int blind_channel = static_cast<int>(w.names.size()) - 1;
  const std::span<double> plant_out(w.bus.data() + w.plant_begin,
                                    static_cast<std::size_t>(w.plant_count));
  bool was_blind = false;
  int was_isolated = -1;
  std::uint64_t last_pattern = 0;
  int last_isolated = -1;
  std::int64_t k = 0;
  std::size_t current = 0;  // the slot running, for error messages
  const auto started = std::chrono::steady_clock::now();
  try {
    for (; plant.Step(plant_out); ++k) {
      const double t = plant.start_time() + static_cast<double>(k) * impl.sample_period;
      w.bus[0] = t;
      w.Push(0, k);
      for (current = 0; current < impl.slots.size(); ++current) {
        Slot& slot = impl.slots[current];
        w.Gather(current, k, slot.in);
        const std::span<double> out(w.bus.data() + w.out_begin[current],
                                    slot.stage->outputs().size());
        slot.Step(out);
        for (const double v : out) {
          if (std::isnan(v)) throw RunError("it wrote NaN");
        }
        w.Push(static_cast<int>(current) + 1, k);
      }
      current = impl.slots.size();

      // The decision stage.
      const bool warmup = k < w.warmup;
      bool blind = false;
      std::uint64_t pattern = 0;
      for (auto& test : impl.tests) {
        bool gate_open = true;
        for (const int g : test.gates)
          gate_open = gate_open && w.bus[static_cast<std::size_t>(g)] == 0.0;
        blind = blind || !gate_open;
        // A threshold judges at its evaluations, and only when the gate was open at every
        // sample since the previous one (the paper's window rule); a detector judges at each
        // sample. Nothing alarms while the gate is closed or during warm-up.
        const bool judging = gate_open && !warmup;
        test.open_since_evaluation = test.open_since_evaluation && judging;
        bool alarm = test.alarm;
        if (test.threshold_slot >= 0) {
          if (impl.slots[static_cast<std::size_t>(test.threshold_slot)].flag) {
            const double r = w.bus[static_cast<std::size_t>(test.residual)];
            alarm = test.open_since_evaluation && (r < w.bus[static_cast<std::size_t>(test.lo)] ||
                                                   r > w.bus[static_cast<std::size_t>(test.hi)]);
            test.open_since_evaluation = true;
          }
          alarm = alarm && judging;
        } else {
          alarm = judging && w.bus[static_cast<std::size_t>(test.detector)] != 0.0;
        }
        if (alarm != test.alarm && outputs.events != nullptr) {
          outputs.events->Write(k, t, alarm ? "alarm_on" : "alarm_off", test.spec.section, "");
        }
        test.alarm = alarm;
        w.bus[static_cast<std::size_t>(test.alarm_channel)] = alarm ? 1.0 : 0.0;
        if (alarm) pattern |= test.bit;
      }
      if (pattern != last_pattern) {
        last_pattern = pattern;
        last_isolated = impl.Isolate(pattern);
      }
      const int isolated = last_isolated;
      if (outputs.events != nullptr) {
        if (blind != was_blind) {
          outputs.events->Write(k, t, blind ? "gate_closed" : "gate_open", "decision", "");
        }
        if (isolated != was_isolated && isolated >= 0) {
          outputs.events->Write(k, t, "isolated", "decision",
                                impl.isolation_labels[static_cast<std::size_t>(isolated)]);
        }
      }
      was_blind = blind;
      was_isolated = isolated;
      w.bus[static_cast<std::size_t>(blind_channel)] = blind ? 1.0 : 0.0;
      for (std::size_t f = 0; f < fault_channels.size(); ++f) {
        flags[f] = w.bus[static_cast<std::size_t>(fault_channels[f])];
      }
      metrics.Observe(t, flags, pattern != 0, isolated, blind, warmup);
      if (outputs.traces != nullptr) outputs.traces->Write(w.bus);
    }
  } catch (const ConfigError&) {
    throw;
  } catch (const std::exception& e) {
    const std::string who =
        current < impl.slots.size()
            ? Describe(*impl.slots[current].stage)
            : (current == impl.slots.size() && k >= 0 ? Describe(plant) : std::string("the chain"));
    throw RunError(who + " failed at sample " + std::to_string(k) + " (t = " +
                   parse::Format(plant.start_time() + static_cast<double>(k) * impl.sample_period) +
                   " s): " + e.what());
  }
  RunResult result;
  result.compute_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  result.metrics = metrics.Finish();
  result.seed = seed;
  return result;
}

EventWriter::EventWriter(const fs::path& file) : file_(file) {
  stream_ = std::fopen(file.c_str(), "wb");
  if (stream_ == nullptr) {
    throw RunError("Cannot write '" + file.string() + "': " + std::strerror(errno) + ".");
  }
  std::fputs("sample,t,event,source,detail\n", stream_);
}

EventWriter::~EventWriter() {
  if (stream_ != nullptr) std::fclose(stream_);
}

void EventWriter::Write(std::int64_t sample, double t, std::string_view event,
                        std::string_view source, std::string_view detail) {
  std::fprintf(stream_, "%lld,%s,%.*s,%.*s,%.*s\n", static_cast<long long>(sample),
               parse::Format(t).c_str(), static_cast<int>(event.size()), event.data(),
               static_cast<int>(source.size()), source.data(), static_cast<int>(detail.size()),
               detail.data());
}

void EventWriter::Close() {
  if (stream_ == nullptr) return;
  const bool ok = std::ferror(stream_) == 0;
  const bool closed = std::fclose(stream_) == 0;
  stream_ = nullptr;
  if (!ok || !closed) throw RunError("Cannot write '" + file_.string() + "'.");
}

}  // namespace fdi
