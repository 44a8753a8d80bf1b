#pragma once

#include <algorithm>
#include <cstdint>
#include <map>
#include <memory>
#include <ostream>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "fdi/chain.hpp"
#include "stages.hpp"

namespace fdi::chain {

/// The `[train]` section and the fault-free `[data.NAME]` plants it lists: what models train on
/// and stages calibrate on.
class TrainingData {
 public:
  /// Reads [train] and opens each [data.NAME] plant, checking that it provides what `stages`
  /// (in run order) read and samples with `sample_period`; resolved sections are appended to
  /// `resolved`.
  TrainingData(const Config& config, const PluginLoader& loader,
               const std::vector<const Stage*>& stages, double sample_period,
               std::vector<Params>& resolved);

  /// Whether the config has a [train] section with data.
  bool has_data() const { return present_ && !plugins_.empty(); }
  /// The data plants models train on (`data`) and those stages calibrate on (`calibrate_on`,
  /// or `data`), as indices for MakePlant.
  const std::vector<std::size_t>& training_plants() const { return training_; }
  const std::vector<std::size_t>& calibration_plants() const { return calibration_; }
  /// Whether data plant i is one models train on (else each of its rows is held out).
  bool trains_on(std::size_t i) const {
    return std::find(training_.begin(), training_.end(), i) != training_.end();
  }
  const Params& params() const { return params_; }
  std::uint64_t seed() const { return static_cast<std::uint64_t>(params_.GetInt("seed")); }
  std::size_t size() const { return plugins_.size(); }
  /// A fresh instance of data plant i.
  Instance<Stage> MakePlant(std::size_t i) const;
  /// The resolved section of data plant i.
  const Params& data_params(std::size_t i) const { return data_params_[i]; }
  /// Section and plugin of each data plant.
  const std::vector<std::pair<std::string, std::shared_ptr<const Plugin>>>& plugins() const {
    return plugins_;
  }

  /// The rows `model` trains on: its inputs (delays applied) and targets from every data plant,
  /// the last `validation_fraction` of each held out.
  TrainingSet Assemble(const Model& model) const;

 private:
  bool present_ = false;
  Params params_;
  std::vector<std::pair<std::string, std::shared_ptr<const Plugin>>> plugins_;
  std::vector<Params> data_params_;
  std::vector<std::size_t> training_, calibration_;
};

/// Checks, before anything trains, that each trainable model may write its file: the file is
/// no input of the chain, no other model's file, and either new or an fdi model file (a JSON
/// object whose "format" is "fdi.NAME"). Throws ConfigError naming the section and file.
void CheckModelFiles(const std::vector<Slot>& slots,
                     const std::map<std::string, std::string>& model_files,
                     std::span<const InputFile> inputs);

/// The digest of what trains the model in `slot`: fdi's version, the model's plugin (name,
/// version, library) and resolved section, the [train] section, and each data plant it trains on
/// (plugin, section, and the content of every file the section names). A path enters by its
/// file's content, so a moved checkout trains nothing anew.
std::string TrainingDigest(const Slot& slot, const TrainingData& data,
                           const std::vector<Params>& resolved);

/// The record beside a model file of what trained it: FILE.trained-from, holding the training
/// digest and the model file's own, so that a model file replaced since is not taken for current.
std::filesystem::path TrainedFromFile(const std::filesystem::path& model_file);

/// Trains every trainable model on `data`, saves each to its file with its record of what
/// trained it, and logs figures to `log`. With `if_changed`, a model whose file and record show
/// it was trained from the same inputs is kept as it is (its report says `skipped`).
std::vector<TrainReport> TrainModels(std::vector<Slot>& slots, const TrainingData& data,
                                     const std::map<std::string, std::string>& model_files,
                                     const std::vector<Params>& resolved, bool if_changed,
                                     std::ostream& log);

/// Calibrates every stage that needs it on the fault-free data, in passes: each pass calibrates
/// the stages whose inputs come from stages that are ready. With `restart_after_warmup` the
/// stages are reset when the warm-up ends, as in a run. Stages are reset after.
void Calibrate(std::vector<Slot>& slots, const TrainingData& data, bool restart_after_warmup);

}  // namespace fdi::chain
