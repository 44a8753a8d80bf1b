#include "training.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "../digest.hpp"
#include "fdi/error.hpp"
#include "fdi/io.hpp"
#include "sections.hpp"
#include "wiring.hpp"

namespace fdi::chain {

namespace fs = std::filesystem;

namespace {

std::string Join(const std::vector<std::string>& words) {
  std::string text;
  for (std::size_t i = 0; i < words.size(); ++i) text += (i > 0 ? ", " : "") + words[i];
  return text;
}

Eigen::MatrixXd ToMatrix(const std::vector<std::vector<double>>& rows, std::size_t cols) {
  Eigen::MatrixXd m(static_cast<Eigen::Index>(rows.size()), static_cast<Eigen::Index>(cols));
  for (std::size_t r = 0; r < rows.size(); ++r) {
    for (std::size_t c = 0; c < cols; ++c) {
      m(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c)) = rows[r][c];
    }
  }
  return m;
}

bool Pending(const std::vector<Slot>& slots) {
  return std::any_of(slots.begin(), slots.end(),
                     [](const Slot& s) { return s.stage->needs_calibration(); });
}

// What one calibration pass does with each stage: runs it (its inputs are ready and it needs no
// calibration), observes its inputs (they are ready and it needs calibration), or skips it.
struct PassPlan {
  std::vector<char> run, observe;
};

PassPlan PlanPass(const std::vector<Slot>& slots, const Wiring& w) {
  PassPlan plan{std::vector<char>(slots.size()), std::vector<char>(slots.size())};
  for (std::size_t s = 0; s < slots.size(); ++s) {
    bool inputs_ready = true;
    for (const auto& tap : w.taps[s]) {
      const int p = w.channels.writer(static_cast<std::size_t>(tap.channel));
      if (p >= 0 && !plan.run[static_cast<std::size_t>(p)]) inputs_ready = false;
    }
    const bool needs = slots[s].stage->needs_calibration();
    plan.run[s] = inputs_ready && !needs;
    plan.observe[s] = inputs_ready && needs;
  }
  return plan;
}

// The first held-out sample of data plant `source` for stages that observe only those: the last
// floor(fraction * (n - warm-up)) samples, a subset of what each model held out in Assemble (all
// rows, so 0, when nothing is held out or no stage asks).
std::int64_t HeldOutFrom(const std::vector<Slot>& slots, Plant& source, std::uint64_t seed,
                         double fraction, int warmup) {
  const bool held_out = std::any_of(slots.begin(), slots.end(), [](const Slot& s) {
    return s.stage->needs_calibration() && s.stage->calibrates_on_held_out();
  });
  if (!held_out) return 0;
  std::int64_t n = source.expected_samples();
  if (n < 0) {
    source.Start(seed);
    std::vector<double> sample(source.outputs().size());
    for (n = 0; source.Step(sample);) ++n;
  }
  const auto n_valid = static_cast<std::int64_t>(
      std::floor(fraction * static_cast<double>(std::max<std::int64_t>(n - warmup, 0))));
  return n_valid > 0 ? n - n_valid : 0;
}

// Streams data plant `i` through the stages of one pass.
void CalibrationRun(std::vector<Slot>& slots, const TrainingData& data, std::size_t i,
                    bool restart_after_warmup, const std::vector<const Stage*>& stages,
                    PassPlan& plan) {
  auto stage = data.MakePlant(i);
  auto& source = static_cast<Plant&>(*stage);
  Wiring w = Wire(source, stages, false);
  plan = PlanPass(slots, w);
  const std::uint64_t seed = data.seed() + i;
  // A plant no model trained on is held out from its first row.
  const std::int64_t held_out_from =
      data.trains_on(i) ? HeldOutFrom(slots, source, seed,
                                      data.params().GetDouble("validation_fraction"), w.warmup)
                        : 0;
  source.Start(seed);
  for (auto& slot : slots) slot.stage->Reset();
  const std::span<double> plant_out(w.bus.data() + w.plant_begin,
                                    static_cast<std::size_t>(w.plant_count));
  for (std::int64_t k = 0; source.Step(plant_out); ++k) {
    w.bus[0] = source.time();
    if (source.gap() > 0) {
      w.Resume(k);  // as in a run: start again after a gap
      for (auto& slot : slots) slot.stage->Reset();
    }
    w.Push(0, k);
    if (w.warmed(k) && restart_after_warmup) {
      for (auto& slot : slots) slot.stage->Reset();  // as in a run: start after the warm-up
    }
    for (std::size_t s = 0; s < slots.size(); ++s) {
      if (!plan.run[s] && !plan.observe[s]) continue;
      Slot& slot = slots[s];
      w.Gather(s, k, slot.in);
      if (plan.observe[s]) {
        if (!w.warming(k) && (k >= held_out_from || !slot.stage->calibrates_on_held_out())) {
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

}  // namespace

TrainingData::TrainingData(const Config& config, const PluginLoader& loader,
                           const std::vector<const Stage*>& stages, double sample_period,
                           std::vector<Params>& resolved) {
  present_ = config.Find("train") != nullptr;
  params_ = Resolve(config, "train", TrainSchema(), "", {});
  if (present_) resolved.push_back(params_);
  const auto data = params_.GetList("data");
  const auto calibrate_on = params_.GetList("calibrate_on");
  for (const auto& [key, names] : {std::pair{"data", data}, {"calibrate_on", calibrate_on}}) {
    for (const auto& name : names) {
      if (config.Find(name) == nullptr || !name.starts_with("data.")) {
        throw ConfigError(config.Origin("train") + ": [train] " + key + " names '" + name +
                          "', which is not a [data.NAME] section of this config.");
      }
    }
  }
  const auto listed = [](const std::vector<std::string>& names, const std::string& section) {
    return std::find(names.begin(), names.end(), section) != names.end();
  };
  for (const auto& section : config.SectionsWithPrefix("data")) {
    OpenedStage opened = OpenStage(config, loader, section, Role::kPlant);
    resolved.push_back(opened.params);
    if (!listed(data, section) && !listed(calibrate_on, section)) {
      throw ConfigError(config.Origin(section) + ": [" + section +
                        "] is not used: list it in [train] data (or calibrate_on).");
    }
    if (listed(data, section)) training_.push_back(plugins_.size());
    if (calibrate_on.empty() ? listed(data, section) : listed(calibrate_on, section)) {
      calibration_.push_back(plugins_.size());
    }
    // Check now that the data plant provides what the stages read.
    const auto& plant = static_cast<const Plant&>(*opened.stage);
    Wire(plant, stages, false, &config);
    if (std::abs(plant.plant_sample_period() - sample_period) > 1e-9 * sample_period) {
      throw ConfigError(config.Origin(section) + ": [" + section + "] samples every " +
                        parse::Format(plant.plant_sample_period()) + " s, [plant] every " +
                        parse::Format(sample_period) +
                        " s: delays are counted in samples, so they must agree.");
    }
    plugins_.emplace_back(section, std::move(opened.plugin));
    data_params_.push_back(std::move(opened.params));
  }
}

Instance<Stage> TrainingData::MakePlant(std::size_t i) const {
  return plugins_[i].second->Create(data_params_[i]);
}

TrainingSet TrainingData::Assemble(const Model& model) const {
  if (!present_ || params_.GetList("data").empty()) {
    throw ConfigError("[" + model.section() +
                      "] needs training data: add a [train] section "
                      "with data = data.NAME and a [data.NAME] plant (csv_replay of a fault-free "
                      "recording, or a simulated plant).");
  }
  const double fraction = params_.GetDouble("validation_fraction");
  std::vector<std::vector<double>> x_train, y_train, x_valid, y_valid;
  Eigen::VectorXd noise = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(model.targets().size()));
  for (const std::size_t i : training_) {
    auto stage = MakePlant(i);
    auto& source = static_cast<Plant&>(*stage);
    const std::string who = source.who();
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
    source.Start(seed() + i);
    std::vector<double> sample(source.outputs().size());
    std::vector<std::vector<double>> rows;
    std::vector<std::int64_t> segment;  // per row: the first row after the last gap before it
    while (source.Step(sample)) {
      const auto k = static_cast<std::int64_t>(rows.size());
      segment.push_back(source.gap() > 0 || k == 0 ? k : segment.back());
      rows.push_back(sample);
    }
    const auto n = static_cast<std::int64_t>(rows.size());
    const std::int64_t usable = n - depth;
    if (usable < 2) {
      throw ConfigError(who + " gave " + std::to_string(n) + " samples, too few to train [" +
                        model.section() + "] with delays up to " + std::to_string(depth) + ".");
    }
    const auto n_valid =
        static_cast<std::int64_t>(std::floor(fraction * static_cast<double>(usable)));
    for (std::int64_t k = depth; k < n; ++k) {
      if (k - depth < segment[static_cast<std::size_t>(k)]) continue;  // its delays cross a gap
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
  TrainingSet set;
  set.inputs = ToMatrix(x_train, model.inputs().size());
  set.targets = ToMatrix(y_train, model.targets().size());
  set.validation_inputs = ToMatrix(x_valid, model.inputs().size());
  set.validation_targets = ToMatrix(y_valid, model.targets().size());
  set.target_noise_std = noise;
  set.seed = seed();
  return set;
}

void CheckModelFiles(const std::vector<Slot>& slots,
                     const std::map<std::string, std::string>& model_files,
                     std::span<const InputFile> inputs) {
  std::vector<std::pair<std::string, fs::path>> written;  // section, file
  for (const auto& slot : slots) {
    if (slot.stage->role() != Role::kModel) continue;
    if (!static_cast<const Model&>(*slot.stage).trainable()) continue;
    const auto it = model_files.find(slot.stage->section());
    if (it == model_files.end()) continue;  // TrainModels says so
    const fs::path file = it->second;
    const std::string what = "The model file of " + slot.stage->who();
    for (const auto& [section, other] : written) {
      if (SameFile(file, other)) {
        throw ConfigError(what + " '" + file.string() + "' is also the file of [" + section +
                          "]: each model needs a file of its own.");
      }
    }
    RefuseInput(file, inputs, what);
    std::error_code ec;
    if (fs::exists(fs::symlink_status(file, ec)) && !JsonFormat(file).starts_with("fdi.")) {
      throw ConfigError(what + " '" + file.string() +
                        "' exists and is not an fdi model file (a JSON object with \"format\": "
                        "\"fdi.NAME\"), so fdi train does not replace it. Remove it yourself, or "
                        "set another 'file'.");
    }
    written.emplace_back(slot.stage->section(), file);
  }
}

namespace {

// A section's resolved values as text, one key a line; a path key by its file's content.
std::string SectionText(const Params& params, std::string_view skip = "") {
  std::map<std::string, std::string> paths;
  for (const auto& [key, path] : params.Paths()) paths[key] += " " + FileDigest(path);
  std::string text = "[" + params.section() + "] " + params.plugin() + "\n";
  for (const auto& [key, values] : params.values()) {
    if (key == skip) continue;
    text += key + " =";
    if (const auto it = paths.find(key); it != paths.end()) {
      text += " file" + it->second;
    } else {
      for (const auto& v : values) text += " " + v;
    }
    text += "\n";
  }
  return text;
}

std::string PluginText(const Plugin& plugin) {
  return "plugin " + plugin.name() + " " + plugin.version() + " " + FileDigest(plugin.file()) +
         "\n";
}

}  // namespace

std::string TrainingDigest(const Slot& slot, const TrainingData& data,
                           const std::vector<Params>& resolved) {
  std::string text = "fdi " FDI_VERSION "\n" + PluginText(*slot.plugin);
  for (const auto& params : resolved) {
    if (params.section() == slot.stage->section()) text += SectionText(params, "file");
  }
  text += SectionText(data.params());
  for (const std::size_t i : data.training_plants()) {
    text += PluginText(*data.plugins()[i].second) + SectionText(data.data_params(i));
  }
  return Hex(Fnv1a(text));
}

fs::path TrainedFromFile(const fs::path& model_file) {
  return fs::path(model_file.string() + ".trained-from");
}

std::vector<TrainReport> TrainModels(std::vector<Slot>& slots, const TrainingData& data,
                                     const std::map<std::string, std::string>& model_files,
                                     const std::vector<Params>& resolved, bool if_changed,
                                     std::ostream& log) {
  std::vector<TrainReport> reports;
  for (auto& slot : slots) {
    if (slot.stage->role() != Role::kModel) continue;
    auto& model = static_cast<Model&>(*slot.stage);
    if (!model.trainable()) continue;
    const auto file = model_files.find(model.section());
    if (file == model_files.end()) {
      throw ConfigError(model.who() +
                        " is trainable but has no 'file = PATH' to save the trained model to.");
    }
    TrainReport report;
    report.section = model.section();
    report.file = file->second;
    const std::string digest = TrainingDigest(slot, data, resolved);
    const std::string record = "trained_from " + digest + "\nmodel_file ";
    const fs::path record_file = TrainedFromFile(report.file);
    if (if_changed && fs::exists(report.file) && fs::exists(record_file) &&
        ReadTextFile(record_file) == record + FileDigest(report.file) + "\n") {
      log << model.who() << " is up to date: " << report.file.string()
          << " was trained from the same config, data and plugins\n";
      report.skipped = true;
      reports.push_back(std::move(report));
      continue;
    }
    const TrainingSet set = data.Assemble(model);
    report.training_rows = set.inputs.rows();
    report.validation_rows = set.validation_inputs.rows();
    log << "training " << model.who() << " on " << report.training_rows
        << " samples, validating on " << report.validation_rows << "\n";
    report.summary = model.Train(set);
    std::error_code ec;
    fs::create_directories(report.file.parent_path(), ec);
    RemoveLeftovers(report.file.parent_path());
    model.Save(report.file);
    WriteFileAtomically(record_file, record + FileDigest(report.file) + "\n");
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
  return reports;
}

void Calibrate(std::vector<Slot>& slots, const TrainingData& data, bool restart_after_warmup) {
  if (!Pending(slots)) return;
  if (!data.has_data()) {
    std::vector<std::string> names;
    for (const auto& s : slots) {
      if (s.stage->needs_calibration()) names.push_back(s.stage->who());
    }
    throw ConfigError(Join(names) +
                      " calibrate on fault-free data: add a [train] section with "
                      "data = data.NAME and a [data.NAME] source.");
  }
  const std::vector<const Stage*> stages = StagesOf(slots);
  // A stage that reads a stage still calibrating waits for the next pass.
  for (std::size_t pass = 0; Pending(slots); ++pass) {
    FDI_DEMAND(pass <= slots.size(), "calibration passes are bounded by the stage count");
    PassPlan plan;
    for (const std::size_t i : data.calibration_plants()) {
      CalibrationRun(slots, data, i, restart_after_warmup, stages, plan);
    }
    for (std::size_t s = 0; s < slots.size(); ++s) {
      if (plan.observe[s]) slots[s].stage->FinishCalibration();
    }
  }
  for (auto& slot : slots) slot.stage->Reset();
}

}  // namespace fdi::chain
