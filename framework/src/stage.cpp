#include "fdi/stage.hpp"

#include <algorithm>
#include <cmath>

#include "fdi/error.hpp"
#include "fdi/params.hpp"

namespace fdi {

const char* RoleName(Role role) {
  switch (role) {
    case Role::kPlant: return "plant";
    case Role::kModel: return "model";
    case Role::kResidualGenerator: return "residual";
    case Role::kThreshold: return "threshold";
    case Role::kChangeDetector: return "detector";
  }
  return "?";
}

Stage::Stage(Role role, const Params& params)
    : role_(role),
      section_(params.section()),
      plugin_(params.plugin()),
      who_(SectionLabel(section_, plugin_)) {}

Stage::~Stage() = default;

InputSlot Stage::DeclareInput(std::string_view channel) {
  inputs_.push_back(ChannelRef::Parse(channel, "[" + section_ + "]"));
  return InputSlot(inputs_.size() - 1);
}

OutputSlot Stage::DeclareOutput(std::string name, ChannelKind kind, double noise_std) {
  const ChannelRef ref = ChannelRef::Parse(name, "[" + section_ + "]");
  if (ref.delay != 0) {
    throw ConfigError("[" + section_ + "]: output channel '" + name + "' cannot carry a delay.");
  }
  for (const auto& out : outputs_) {
    if (out.name == name) {
      throw ConfigError("[" + section_ + "]: output channel '" + name + "' is declared twice.");
    }
  }
  outputs_.push_back(ChannelDecl{std::move(name), kind, noise_std});
  return OutputSlot(outputs_.size() - 1);
}

void Stage::DeclareNetwork(std::string model_section, bool read_inputs) {
  if (read_inputs) {
    FDI_DEMAND(network_inputs_of_.empty(), "a stage reads the inputs of one network at most");
    network_inputs_of_ = model_section;
  }
  network_links_.push_back(std::move(model_section));
}

void Stage::AttachNetworkInputs(const std::vector<ChannelRef>& model_inputs) {
  FDI_DEMAND(!network_inputs_of_.empty() && network_inputs_begin_ < 0,
             "network inputs are attached once, to a stage that declared them");
  network_inputs_begin_ = static_cast<int>(inputs_.size());
  inputs_.insert(inputs_.end(), model_inputs.begin(), model_inputs.end());
}

void Stage::CheckSpans(std::size_t in, std::size_t out) const {
  FDI_DEMAND(in == inputs_.size(), "the chain passes one value per declared input");
  FDI_DEMAND(out == outputs_.size(), "the chain passes one slot per declared output");
}

void Stage::Prepare(double sample_period) {
  FDI_DEMAND(sample_period > 0.0, "the sample period is positive");
  sample_period_ = sample_period;
  DoPrepare();
}

void Stage::Reset() {
  ResetRole();
  DoReset();
}

void Stage::BindNetwork(const std::string& model_section, const NetworkView& view) {
  view.Check();
  DoBindNetwork(model_section, view);
}

void Stage::CalibrateOnFaultFreeData(CalibrationRows rows) {
  calibrates_ = true;
  held_out_ = rows == CalibrationRows::kHeldOut;
}

void Stage::ObserveCalibration(std::span<const double> in) {
  FDI_DEMAND(needs_calibration(), "only a stage that still needs calibration observes");
  FDI_DEMAND(in.size() == inputs_.size(), "calibration passes one value per declared input");
  DoObserveCalibration(in);
}

void Stage::FinishCalibration() {
  FDI_DEMAND(needs_calibration(), "a calibrating stage finishes its calibration once");
  calibration_ = DoFinishCalibration();
  calibrated_ = true;
}

Plant::Plant(const Params& params) : Stage(Role::kPlant, params) {}
Plant::~Plant() = default;

void Plant::Start(std::uint64_t seed) {
  DoStart(seed);
  stepped_ = missing_ = gap_ = 0;
}

bool Plant::Step(std::span<double> out) {
  CheckSpans(0, out.size());
  if (!DoStep(out)) return false;
  gap_ = DoGap();
  FDI_DEMAND(gap_ >= 0, "a plant's gap is a count of missing sample periods");
  missing_ += gap_;
  ++stepped_;
  return true;
}

double Plant::time() const {
  return start_time() + static_cast<double>(stepped_ - 1 + missing_) * plant_sample_period();
}

double Plant::plant_sample_period() const {
  const double ts = DoSamplePeriod();
  if (!(ts > 0.0) || !std::isfinite(ts)) {
    throw ConfigError(who() + ": the sample period " + std::to_string(ts) +
                      " s is not a positive number.");
  }
  return ts;
}

Model::Model(const Params& params) : Stage(Role::kModel, params) {}
Model::~Model() = default;

void Model::DeclareEstimatorParams(ParamSchema& s) {
  s.Required("inputs", ParamType::kList, "",
             "Input channels, with delays if wanted: theta_m Y_m U_m[-25]");
  s.Required("target", ParamType::kList, "", "The measured channel(s) the model learns");
  s.Add("output", ParamType::kList, "", "",
        "The estimate channel(s) it writes (default: <target>_hat)");
  s.Add("clip", ParamType::kList, "", "target unit",
        "LO HI: clip each estimate to the range its target can take (0 1 for a fuel index), "
        "so a saturated target is not compared with an estimate beyond its limit");
}

void Model::DeclareEstimator(const Params& p) {
  for (const auto& in : p.GetList("inputs")) DeclareInput(in);
  if (inputs().empty()) throw ConfigError("[" + section() + "]: inputs is empty.");
  const auto targets = p.GetList("target");
  auto outputs = p.GetList("output");
  if (outputs.empty()) {
    for (const auto& t : targets) outputs.push_back(t + "_hat");
  }
  if (targets.empty() || outputs.size() != targets.size()) {
    throw ConfigError("[" + section() + "]: output names " + std::to_string(outputs.size()) +
                      " channels for " + std::to_string(targets.size()) +
                      " targets; give one per target.");
  }
  for (std::size_t i = 0; i < targets.size(); ++i) {
    DeclareTarget(targets[i]);
    DeclareOutput(outputs[i]);
  }
  const auto clip = p.GetList("clip");
  if (!clip.empty()) {
    const auto lo = clip.size() == 2 ? parse::Double(clip[0]) : std::nullopt;
    const auto hi = clip.size() == 2 ? parse::Double(clip[1]) : std::nullopt;
    if (!lo || !hi || !(*lo < *hi)) {
      throw ConfigError(who() + ": key 'clip' = '" + p.values().at("clip").front() +
                        "' is not valid: expected two numbers LO HI with LO < HI.");
    }
    clip_ = {*lo, *hi};
  }
}

void Model::DeclareTarget(std::string channel) {
  const ChannelRef ref = ChannelRef::Parse(channel, "[" + section() + "]");
  if (ref.delay != 0) {
    throw ConfigError("[" + section() + "]: target channel '" + channel +
                      "' cannot carry a delay.");
  }
  targets_.push_back(std::move(channel));
}

void Model::Predict(std::span<const double> in, std::span<double> out) {
  CheckSpans(in.size(), out.size());
  DoPredict(in, out);
  if (clip_) {
    for (double& v : out) v = std::clamp(v, clip_->first, clip_->second);
  }
}

TrainSummary Model::Train(const TrainingSet& data) {
  if (!trainable()) {
    throw ConfigError("[" + section() + "]: plugin " + plugin() + " is not trainable.");
  }
  const auto rows = data.inputs.rows();
  if (rows == 0 || data.targets.rows() != rows ||
      data.inputs.cols() != static_cast<Eigen::Index>(inputs().size()) ||
      data.targets.cols() != static_cast<Eigen::Index>(targets_.size()) ||
      data.validation_inputs.cols() != data.inputs.cols() ||
      data.validation_targets.cols() != data.targets.cols() ||
      data.validation_inputs.rows() != data.validation_targets.rows()) {
    throw Error("[" + section() + "]: the training set has " + std::to_string(rows) + " rows of " +
                std::to_string(data.inputs.cols()) + " inputs and " +
                std::to_string(data.targets.cols()) + " targets; the model needs " +
                std::to_string(inputs().size()) + " inputs and " + std::to_string(targets_.size()) +
                " targets and at least one row.");
  }
  if (!data.inputs.allFinite() || !data.targets.allFinite()) {
    throw Error("[" + section() + "]: the training set has a non-finite value.");
  }
  return DoTrain(data);
}

std::vector<std::string> Model::input_names() const {
  std::vector<std::string> names;
  for (const auto& in : inputs()) names.push_back(in.ToString());
  return names;
}

std::vector<std::string> Model::output_names() const {
  std::vector<std::string> names;
  for (const auto& out : outputs()) names.push_back(out.name);
  return names;
}

const NetworkView* Model::network_view() const {
  if (!DoNetworkView(view_)) return nullptr;
  view_.inputs = input_names();
  view_.outputs = output_names();
  return &view_;
}

void Model::OutputLayerInputs(std::span<const double> in, std::span<double> features) const {
  DoOutputLayerInputs(in, features);
}

void Model::DoOutputLayerInputs(std::span<const double> in, std::span<double> features) const {
  const NetworkView* view = network_view();
  FDI_DEMAND(view != nullptr && !view->layers.empty(), "an adaptable model has a network view");
  const Eigen::Map<const Eigen::VectorXd> x(in.data(), static_cast<Eigen::Index>(in.size()));
  Eigen::VectorXd z = (x - view->input_offset).cwiseProduct(view->input_scale);
  for (std::size_t l = 0; l + 1 < view->layers.size(); ++l) {
    const DenseLayer& layer = view->layers[l];
    Eigen::VectorXd a = layer.weights * z + layer.bias;
    ActivateAll(layer.activation, a.data(), a.size());
    z = std::move(a);
  }
  FDI_DEMAND(z.size() == static_cast<Eigen::Index>(features.size()),
             "one feature per input of the last layer");
  std::copy(z.data(), z.data() + z.size(), features.begin());
}

void Model::SetOutputLayer(const Eigen::MatrixXd& weights, const Eigen::VectorXd& bias) {
  const NetworkView* view = network_view();
  FDI_DEMAND(view != nullptr && DoAdaptable(), "only an adaptable model takes a new output layer");
  const DenseLayer& last = view->layers.back();
  FDI_DEMAND(weights.rows() == last.weights.rows() && weights.cols() == last.weights.cols() &&
                 bias.size() == last.bias.size(),
             "a new output layer has the shapes of the old one");
  DoSetOutputLayer(weights, bias);
}

void Model::DoSetOutputLayer(const Eigen::MatrixXd&, const Eigen::VectorXd&) {
  FDI_DEMAND(false, "an adaptable model overrides DoSetOutputLayer");
}

void Model::Save(const std::filesystem::path& file) const {
  DoSave(file);
}
void Model::Load(const std::filesystem::path& file) {
  DoLoad(file);
}

TrainSummary Model::DoTrain(const TrainingSet&) {
  FDI_DEMAND(false, "a trainable model overrides DoTrain");
}
void Model::DoSave(const std::filesystem::path&) const {
  throw ConfigError("[" + section() + "]: plugin " + plugin() + " cannot be saved to a file.");
}
void Model::DoLoad(const std::filesystem::path&) {
  throw ConfigError("[" + section() + "]: plugin " + plugin() + " cannot be loaded from a file.");
}

ResidualGenerator::ResidualGenerator(const Params& params)
    : Stage(Role::kResidualGenerator, params) {}
ResidualGenerator::~ResidualGenerator() = default;

void ResidualGenerator::Compute(std::span<const double> in, std::span<double> out) {
  CheckSpans(in.size(), out.size());
  DoCompute(in, out);
}

Threshold::Threshold(const Params& params) : Stage(Role::kThreshold, params) {
  DeclareOutput(section() + ".lo");
  DeclareOutput(section() + ".hi");
}
Threshold::~Threshold() = default;

bool Threshold::Evaluate(std::span<const double> in, std::span<double> out) {
  CheckSpans(in.size(), out.size());
  FDI_DEMAND(!needs_calibration(), "the chain calibrates a stage before it runs it");
  const std::optional<Limits> limits = DoEvaluate(in, out);
  if (limits) {
    if (!(limits->lo <= limits->hi)) {
      throw Error(who() + ": limits lo = " + parse::Format(limits->lo) + " and hi = " +
                  parse::Format(limits->hi) + " are not ordered (lo must not exceed hi).");
    }
    limits_ = *limits;
  }
  out[0] = limits_.lo;
  out[1] = limits_.hi;
  return limits.has_value();
}

ChangeDetector::ChangeDetector(const Params& params) : Stage(Role::kChangeDetector, params) {
  DeclareOutput(section() + ".active");
}
ChangeDetector::~ChangeDetector() = default;

bool ChangeDetector::Update(std::span<const double> in, std::span<double> out) {
  CheckSpans(in.size(), out.size());
  FDI_DEMAND(!needs_calibration(), "the chain calibrates a stage before it runs it");
  const bool active = DoUpdate(in, out);
  out[0] = active ? 1.0 : 0.0;
  if (direction_ != 0 && !active) out[direction_] = 0.0;
  return active;
}

OutputSlot ChangeDetector::DeclareDirection() {
  FDI_DEMAND(direction_ == 0, "a detector declares its direction once");
  const OutputSlot slot = DeclareOutput(section() + std::string(kDirectionSuffix));
  direction_ = slot.index();
  return slot;
}

}  // namespace fdi
