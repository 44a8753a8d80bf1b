#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "fdi/channel.hpp"
#include "fdi/export.hpp"
#include "fdi/network_view.hpp"
#include "fdi/params.hpp"

namespace fdi {

/// The five roles of an FDI chain (README.md, Plugins). The section prefix of a config names the
/// role it expects: `[plant]`, `[model.*]`, `[residual.*]`, `[threshold.*]`, `[detector.*]`.
enum class Role { kPlant, kModel, kResidualGenerator, kThreshold, kChangeDetector };

FDI_EXPORT const char* RoleName(Role role);

/// Where a declared input is in the input span a stage's hooks are handed: DeclareInput returns
/// it, and it converts to that index, so a stage reads `in[x_]`.
class InputSlot {
 public:
  constexpr InputSlot() = default;
  constexpr explicit InputSlot(std::size_t index) : index_(index) {}
  constexpr std::size_t index() const { return index_; }
  constexpr operator std::size_t() const { return index_; }  // NOLINT(google-explicit-constructor)

 private:
  std::size_t index_ = static_cast<std::size_t>(-1);
};

/// Where a declared output is in the output span: DeclareOutput returns it, and a stage writes
/// `out[g_]`.
class OutputSlot {
 public:
  constexpr OutputSlot() = default;
  constexpr explicit OutputSlot(std::size_t index) : index_(index) {}
  constexpr std::size_t index() const { return index_; }
  constexpr operator std::size_t() const { return index_; }  // NOLINT(google-explicit-constructor)

 private:
  std::size_t index_ = static_cast<std::size_t>(-1);
};

/// Base of every stage. A stage's constructor declares the channels it reads and writes; the chain
/// resolves names to indices once, when it is built, and hands each call contiguous spans in
/// declaration order, indexed by the slots the declarations returned. Public methods are
/// non-virtual and check; plugins override the private `Do...` hooks.
class FDI_EXPORT Stage {
 public:
  virtual ~Stage();
  Stage(const Stage&) = delete;
  Stage& operator=(const Stage&) = delete;

  Role role() const { return role_; }
  /// The config section of this instance ("threshold.speed") and its plugin name.
  const std::string& section() const { return section_; }
  const std::string& plugin() const { return plugin_; }
  /// "[section] (plugin name)", the prefix of the stage's messages (SectionLabel).
  const std::string& who() const { return who_; }
  const std::vector<ChannelRef>& inputs() const { return inputs_; }
  const std::vector<ChannelDecl>& outputs() const { return outputs_; }
  /// Sections of models whose network view this stage consumes (see DeclareNetwork).
  const std::vector<std::string>& network_links() const { return network_links_; }
  /// The model section whose inputs this stage reads too ("" when none; see DeclareNetwork).
  const std::string& network_inputs_of() const { return network_inputs_of_; }
  /// Called by the chain when it builds: appends the inputs of the model `network_inputs_of()`
  /// names to this stage's inputs, after the stage's own.
  void AttachNetworkInputs(const std::vector<ChannelRef>& model_inputs);

  /// Called once by the chain before the first sample, with the chain's sample period [s].
  void Prepare(double sample_period);
  double sample_period() const { return sample_period_; }
  /// Returns the stage to its just-built state: run state is cleared, trained weights and
  /// calibration are kept.
  void Reset();

  /// Called by the chain for each network this stage declared, before Prepare.
  void BindNetwork(const std::string& model_section, const NetworkView& view);

  /// Calibration on fault-free data, for stages that learn figures such as a residual standard
  /// deviation (see CalibrateOnFaultFreeData). The chain streams fault-free samples (the stage's
  /// own inputs) through Observe, then calls FinishCalibration once.
  bool needs_calibration() const { return calibrates_ && !calibrated_; }
  void ObserveCalibration(std::span<const double> in);
  void FinishCalibration();
  /// What calibration found, for the summary: empty until the stage is calibrated, and for a
  /// stage that does not calibrate.
  nlohmann::json calibration() const { return calibration_; }
  /// True when the stage wants only the held-out (validation) rows of the fault-free data
  /// observed, as figures of a model's error must be; the stage still runs on every row.
  bool calibrates_on_held_out() const { return held_out_; }

 protected:
  Stage(Role role, const Params& params);

  /// Declares an input channel (`name` or `name[-d]`); returns its slot in the input span.
  InputSlot DeclareInput(std::string_view channel);
  /// Declares an output channel; returns its slot in the output span.
  OutputSlot DeclareOutput(std::string name, ChannelKind kind = ChannelKind::kDerived,
                           double noise_std = 0.0);
  /// Declares that this stage consumes the network view of the model in `model_section`. With
  /// `read_inputs`, the chain also feeds the stage that model's input channels (delays
  /// included), after the stage's own declared inputs; at most one network per stage may.
  void DeclareNetwork(std::string model_section, bool read_inputs = false);
  /// Where the model's inputs start in the input span (-1 until the chain attached them).
  int network_inputs_begin() const { return network_inputs_begin_; }

  /// Which fault-free rows a calibrating stage observes: all of them, or only the held-out
  /// (validation) rows.
  enum class CalibrationRows { kAll, kHeldOut };
  /// Says, in the constructor, that this stage calibrates on fault-free data: until the chain
  /// has streamed the rows through DoObserveCalibration and called DoFinishCalibration once,
  /// needs_calibration() is true and calibration() empty; then calibration() is what
  /// DoFinishCalibration returned. A stage that does not call it is never calibrated.
  void CalibrateOnFaultFreeData(CalibrationRows rows = CalibrationRows::kAll);

  /// Checks the spans the chain hands over against the declarations.
  void CheckSpans(std::size_t in, std::size_t out) const;

 private:
  virtual void DoPrepare() {}
  virtual void DoReset() {}
  /// For the role bases: their own run state, cleared before DoReset.
  virtual void ResetRole() {}
  virtual void DoBindNetwork(const std::string& /*model_section*/, const NetworkView& /*view*/) {}
  virtual void DoObserveCalibration(std::span<const double> /*in*/) {}
  /// Turns what was observed into the stage's figures; returns them for calibration().
  virtual nlohmann::json DoFinishCalibration() { return {}; }

  Role role_;
  std::string section_;
  std::string plugin_;
  std::string who_;
  std::vector<ChannelRef> inputs_;
  std::vector<ChannelDecl> outputs_;
  std::vector<std::string> network_links_;
  std::string network_inputs_of_;
  int network_inputs_begin_ = -1;
  double sample_period_ = 0.0;
  bool calibrates_ = false;
  bool held_out_ = false;
  bool calibrated_ = false;
  nlohmann::json calibration_;
};

/// A source of samples: a simulator or a recording. It has no inputs; each Step writes one
/// sample of every declared output (measured channels, references, ground truth, fault flags).
class FDI_EXPORT Plant : public Stage {
 public:
  ~Plant() override;

  /// Starts (or restarts) the plant from its initial state with the given seed.
  void Start(std::uint64_t seed);
  /// Writes the next sample; returns false when the plant has no more samples.
  bool Step(std::span<double> out);
  /// The sample period [s] (the time between two Step calls).
  double plant_sample_period() const;
  /// The time of sample 0 [s].
  double start_time() const { return DoStartTime(); }
  /// Number of samples if known in advance, else -1 (for progress bars and preallocation).
  std::int64_t expected_samples() const { return DoExpectedSamples(); }
  /// Sample periods missing just before the sample the last Step wrote (0 when it follows the
  /// one before): a gap in a recording. A sample after a gap has no history before it, so the
  /// chain starts its warm-up afresh there.
  std::int64_t gap() const { return gap_; }
  /// The time of the sample the last Step wrote [s]: the start time plus a sample period for
  /// each sample and each missing period before it.
  double time() const;

 protected:
  explicit Plant(const Params& params);

 private:
  virtual void DoStart(std::uint64_t seed) = 0;
  virtual bool DoStep(std::span<double> out) = 0;
  virtual double DoSamplePeriod() const = 0;
  virtual double DoStartTime() const { return 0.0; }
  virtual std::int64_t DoExpectedSamples() const { return -1; }
  /// The gap before the sample the last DoStep wrote (see gap()); a plant without gaps keeps 0.
  virtual std::int64_t DoGap() const { return 0; }

  std::int64_t stepped_ = 0;  // samples written since Start
  std::int64_t missing_ = 0;  // periods missing before the last of them
  std::int64_t gap_ = 0;
};

/// Training data for a model: one row per sample, columns in the order of the model's inputs
/// (delays applied) and targets; the validation rows are held out for early stopping.
struct TrainingSet {
  Eigen::MatrixXd inputs;
  Eigen::MatrixXd targets;
  Eigen::MatrixXd validation_inputs;
  Eigen::MatrixXd validation_targets;
  /// Noise standard deviation of each target channel as the plant declares it (0 = unknown).
  Eigen::VectorXd target_noise_std;
  std::uint64_t seed = 1;
};

/// What a training run did and reached.
struct TrainSummary {
  std::string stop_reason;
  int epochs = 0;
  double seconds = 0.0;
  double train_mse = 0.0;
  double validation_mse = 0.0;
  /// Anything else the model wants in the report and the model file.
  nlohmann::json details = nlohmann::json::object();
};

/// Estimates plant outputs from named input channels (docs/method.md eq. 4, 7). A trainable model
/// learns its target channels from fault-free data, saves itself to a file and loads it back.
class FDI_EXPORT Model : public Stage {
 public:
  ~Model() override;

  /// One estimate per output, from the current inputs, clipped to `clip` when it is set (a
  /// network view and training see the model unclipped).
  void Predict(std::span<const double> in, std::span<double> out);

  /// The measured channels the model learns (one per output).
  const std::vector<std::string>& targets() const { return targets_; }
  bool trainable() const { return DoTrainable(); }
  bool trained() const { return DoTrained(); }
  TrainSummary Train(const TrainingSet& data);
  void Save(const std::filesystem::path& file) const;
  void Load(const std::filesystem::path& file);
  /// The model as a feed-forward network, if it is one (else nullptr); its input and output
  /// names are the model's channels.
  const NetworkView* network_view() const;

  /// Online adaptation ([adapt.NAME], docs/adaptation.md) updates the last layer of a model's
  /// network view, where the model is linear in its weights. Whether this model lets it.
  bool adaptable() const { return DoAdaptable() && network_view() != nullptr; }
  /// The inputs of the network view's last layer for the model's inputs `in`: the last hidden
  /// layer's outputs (the scaled inputs for a one-layer view). Called after Predict on the same
  /// inputs, so a model may hand over what Predict computed.
  void OutputLayerInputs(std::span<const double> in, std::span<double> features) const;
  /// Replaces the weights and bias of the network view's last layer (same shapes).
  void SetOutputLayer(const Eigen::MatrixXd& weights, const Eigen::VectorXd& bias);

  /// The keys of an estimator of `target` channels from `inputs` (with delays), written as
  /// `output` channels (default <target>_hat): for a model's DeclareParams.
  static void DeclareEstimatorParams(ParamSchema& s);

 protected:
  explicit Model(const Params& params);
  void DeclareTarget(std::string channel);
  /// Reads the keys of DeclareEstimatorParams and declares the inputs, targets and outputs;
  /// throws ConfigError for no inputs or an output count that differs from the targets'.
  void DeclareEstimator(const Params& params);
  /// The input channels as text, delays included ("U_m[-25]"), and the output channel names.
  std::vector<std::string> input_names() const;
  std::vector<std::string> output_names() const;

 private:
  virtual void DoPredict(std::span<const double> in, std::span<double> out) = 0;
  virtual bool DoTrainable() const { return false; }
  virtual bool DoTrained() const { return true; }
  virtual TrainSummary DoTrain(const TrainingSet& data);
  virtual void DoSave(const std::filesystem::path& file) const;
  virtual void DoLoad(const std::filesystem::path& file);
  /// Fills the layers and scaling of the model's network (the base fills the names); returns
  /// false when the model has none to show (not one, or not trained yet).
  virtual bool DoNetworkView(NetworkView& /*view*/) const { return false; }
  virtual bool DoAdaptable() const { return false; }
  /// The base computes them from the network view (allocating); override to do better.
  virtual void DoOutputLayerInputs(std::span<const double> in, std::span<double> features) const;
  virtual void DoSetOutputLayer(const Eigen::MatrixXd& weights, const Eigen::VectorXd& bias);

  std::vector<std::string> targets_;
  std::optional<std::pair<double, double>> clip_;  // `clip = LO HI`
  mutable NetworkView view_;
};

/// Turns measured and estimated channels into residual channels (docs/method.md eq. 5).
class FDI_EXPORT ResidualGenerator : public Stage {
 public:
  ~ResidualGenerator() override;
  void Compute(std::span<const double> in, std::span<double> out);

 protected:
  explicit ResidualGenerator(const Params& params);

 private:
  virtual void DoCompute(std::span<const double> in, std::span<double> out) = 0;
};

/// The residual limits [lo, hi] a threshold produces.
struct Limits {
  double lo = 0.0;
  double hi = 0.0;
};

/// Residual limits. The base declares two outputs, `<section>.lo` and `<section>.hi` (slots 0
/// and 1 of the output span) and writes into them at every sample the limits in force; a
/// threshold may declare more outputs after them. DoEvaluate returns new limits, or nothing to
/// keep the last ones (0 and 0 before the first, and again after Reset); limits with lo > hi are
/// an Error naming the stage. Evaluate returns true when new limits were produced.
class FDI_EXPORT Threshold : public Stage {
 public:
  ~Threshold() override;
  bool Evaluate(std::span<const double> in, std::span<double> out);
  /// The limits in force.
  const Limits& limits() const { return limits_; }

 protected:
  explicit Threshold(const Params& params);

 private:
  virtual std::optional<Limits> DoEvaluate(std::span<const double> in, std::span<double> out) = 0;
  void ResetRole() final { limits_ = Limits{}; }

  Limits limits_;
};

/// The suffix of a change detector's direction channel (see ChangeDetector::DeclareDirection).
inline constexpr std::string_view kDirectionSuffix = ".direction";

/// A change detector on any channels (docs/method.md eq. 12-16, or a CUSUM on a residual). The base
/// declares output 0, `<section>.active`, and writes it (1 while a change is detected); DoUpdate
/// returns that state and fills the plugin's own outputs (its statistic) at the slots
/// DeclareOutput returned.
class FDI_EXPORT ChangeDetector : public Stage {
 public:
  ~ChangeDetector() override;
  bool Update(std::span<const double> in, std::span<double> out);

 protected:
  explicit ChangeDetector(const Params& params);
  /// Declares `<section>.direction`, which tells the decision which way the change went: the
  /// detector writes +1 (up) or -1 (down) there while active; the base writes 0 otherwise.
  OutputSlot DeclareDirection();

 private:
  virtual bool DoUpdate(std::span<const double> in, std::span<double> out) = 0;

  std::size_t direction_ = 0;  // the direction's slot, 0 when not declared
};

}  // namespace fdi
