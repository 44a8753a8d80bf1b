// linear: the affine least-squares estimator y = W x + b.
//
// Trained by linear least squares on fault-free data (complete orthogonal decomposition of
// [X 1], so collinear inputs give the minimum-norm solution rather than a failure), saved as JSON
// and exposed to thresholds as a one-layer network with identity activation.

#include <Eigen/QR>
#include <chrono>
#include <cmath>

#include "fdi/io.hpp"
#include "fdi/plugin.hpp"
#include "model_file.hpp"

namespace fdi::plugins {

class Linear final : public Model {
 public:
  static void DeclareParams(ParamSchema& s) { DeclareEstimatorParams(s); }

  explicit Linear(const Params& p) : Model(p) {
    DeclareEstimator(p);
    const auto n_in = static_cast<Eigen::Index>(inputs().size());
    const auto n_out = static_cast<Eigen::Index>(targets().size());
    weights_ = Eigen::MatrixXd::Zero(n_out, n_in);
    bias_ = Eigen::VectorXd::Zero(n_out);
  }

 private:
  void DoPredict(std::span<const double> in, std::span<double> out) override {
    const Eigen::Map<const Eigen::VectorXd> x(in.data(), static_cast<Eigen::Index>(in.size()));
    Eigen::Map<Eigen::VectorXd> y(out.data(), static_cast<Eigen::Index>(out.size()));
    y.noalias() = weights_ * x;
    y += bias_;
  }

  bool DoTrainable() const override { return true; }
  bool DoTrained() const override { return trained_; }

  TrainSummary DoTrain(const TrainingSet& data) override {
    const auto started = std::chrono::steady_clock::now();
    const Eigen::Index n = data.inputs.rows();
    Eigen::MatrixXd a(n, data.inputs.cols() + 1);
    a << data.inputs, Eigen::VectorXd::Ones(n);
    const Eigen::MatrixXd beta = a.completeOrthogonalDecomposition().solve(data.targets);
    weights_ = beta.topRows(data.inputs.cols()).transpose();
    bias_ = beta.bottomRows(1).transpose();
    trained_ = true;
    TrainSummary summary;
    summary.stop_reason = "solved (linear least squares)";
    summary.epochs = 1;
    summary.train_mse = Mse(data.inputs, data.targets);
    summary.validation_mse = data.validation_inputs.rows() > 0
                                 ? Mse(data.validation_inputs, data.validation_targets)
                                 : summary.train_mse;
    summary.seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    if (data.target_noise_std.size() > 0 && data.target_noise_std.minCoeff() > 0) {
      const double var =
          data.target_noise_std.squaredNorm() / static_cast<double>(data.target_noise_std.size());
      summary.details["validation_mse_over_noise_variance"] = summary.validation_mse / var;
    }
    report_ = summary;
    return summary;
  }

  double Mse(const Eigen::MatrixXd& x, const Eigen::MatrixXd& y) const {
    const Eigen::MatrixXd e = (x * weights_.transpose()).rowwise() + bias_.transpose() - y;
    return e.squaredNorm() / static_cast<double>(e.size());
  }

  void DoSave(const std::filesystem::path& file) const override {
    nlohmann::json j;
    j["format"] = linear::kModelFormat;
    j["version"] = linear::kModelFormatVersion;
    j["inputs"] = input_names();
    j["targets"] = targets();
    j["weights"] = nlohmann::json::array();
    for (Eigen::Index r = 0; r < weights_.rows(); ++r) {
      std::vector<double> row(weights_.cols());
      for (Eigen::Index c = 0; c < weights_.cols(); ++c)
        row[static_cast<std::size_t>(c)] = weights_(r, c);
      j["weights"].push_back(row);
    }
    j["bias"] = std::vector<double>(bias_.data(), bias_.data() + bias_.size());
    j["training"] = {{"stop_reason", report_.stop_reason},
                     {"train_mse", report_.train_mse},
                     {"validation_mse", report_.validation_mse}};
    WriteFileAtomically(file, j.dump(2) + "\n");
  }

  void DoLoad(const std::filesystem::path& file) override {
    const std::string where = "model file '" + file.string() + "' of [" + section() + "]";
    // A file that fails a check leaves the model as it was.
    linear::ModelFile m = linear::FromJson(ReadTextFile(file, linear::kMaxModelFileBytes), where,
                                           input_names(), targets());
    weights_ = std::move(m.weights);
    bias_ = std::move(m.bias);
    trained_ = true;
  }

  bool DoAdaptable() const override { return trained_; }

  void DoOutputLayerInputs(std::span<const double> in, std::span<double> features) const override {
    std::copy(in.begin(), in.end(), features.begin());  // the view's scaling is the identity
  }

  void DoSetOutputLayer(const Eigen::MatrixXd& weights, const Eigen::VectorXd& bias) override {
    weights_ = weights;
    bias_ = bias;
  }

  bool DoNetworkView(NetworkView& view) const override {
    if (!trained_) return false;
    view.input_offset = Eigen::VectorXd::Zero(weights_.cols());
    view.input_scale = Eigen::VectorXd::Ones(weights_.cols());
    view.output_offset = Eigen::VectorXd::Zero(weights_.rows());
    view.output_scale = Eigen::VectorXd::Ones(weights_.rows());
    view.layers = {DenseLayer{weights_, bias_, Activation::kIdentity}};
    return true;
  }

  Eigen::MatrixXd weights_;
  Eigen::VectorXd bias_;
  bool trained_ = false;
  TrainSummary report_;
};

}  // namespace fdi::plugins

FDI_PLUGIN(fdi::plugins::Linear, "1.0.0",
           "Affine least-squares estimator y = W x + b; trainable; one-layer network view")
