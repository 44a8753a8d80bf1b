#include "network.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "fdi/error.hpp"

namespace fdi::mlp {

double ActivationSlope(Activation f, double a) {
  switch (f) {
    case Activation::kIdentity: return 1.0;
    case Activation::kTanh: return 1.0 - a * a;
    case Activation::kLogistic: return a * (1.0 - a);
    case Activation::kRelu: return a > 0.0 ? 1.0 : 0.0;
  }
  return 1.0;
}

namespace {

// f applied to every entry, with the arithmetic of fdi::Activate (so that a batch and a single
// sample give the same bits).
void Apply(Activation f, Eigen::MatrixXd& z) {
  switch (f) {
    case Activation::kIdentity: return;
    case Activation::kTanh: z = z.unaryExpr([](double v) { return std::tanh(v); }); return;
    case Activation::kLogistic:
      z = z.unaryExpr([](double v) { return 1.0 / (1.0 + std::exp(-v)); });
      return;
    case Activation::kRelu: z = z.unaryExpr([](double v) { return v > 0.0 ? v : 0.0; }); return;
  }
}

// Multiplies each entry of `delta` by the activation's slope at the matching entry of `a`.
void TimesSlope(Activation f, const Eigen::MatrixXd& a, Eigen::MatrixXd& delta) {
  switch (f) {
    case Activation::kIdentity: return;
    case Activation::kTanh: delta.array() *= 1.0 - a.array().square(); return;
    case Activation::kLogistic: delta.array() *= a.array() * (1.0 - a.array()); return;
    case Activation::kRelu: delta.array() *= (a.array() > 0.0).cast<double>(); return;
  }
}

std::uint64_t SplitMix(std::uint64_t& x) {
  std::uint64_t z = (x += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

}  // namespace

Network::Network(int inputs, const std::vector<int>& hidden, int outputs,
                 Activation hidden_activation) {
  FDI_DEMAND(inputs > 0 && outputs > 0, "a network has inputs and outputs");
  std::vector<DenseLayer> layers;
  int width = inputs;
  for (const int h : hidden) {
    FDI_DEMAND(h > 0, "hidden layers have neurons");
    layers.push_back(
        {Eigen::MatrixXd::Zero(h, width), Eigen::VectorXd::Zero(h), hidden_activation});
    width = h;
  }
  layers.push_back({Eigen::MatrixXd::Zero(outputs, width), Eigen::VectorXd::Zero(outputs),
                    Activation::kIdentity});
  SetLayers(std::move(layers));
}

void Network::SetLayers(std::vector<DenseLayer> layers) {
  FDI_DEMAND(!layers.empty(), "a network has layers");
  for (std::size_t l = 1; l < layers.size(); ++l) {
    FDI_DEMAND(layers[l].weights.cols() == layers[l - 1].weights.rows(), "layer shapes chain");
  }
  layers_ = std::move(layers);
  parameter_count_ = 0;
  for (const auto& layer : layers_) {
    FDI_DEMAND(layer.bias.size() == layer.weights.rows(), "a bias per neuron");
    parameter_count_ += layer.weights.size() + layer.bias.size();
  }
  Allocate();
}

void Network::Allocate() {
  activations_.assign(layers_.size() + 1, Eigen::MatrixXd());
  deltas_.assign(layers_.size(), Eigen::MatrixXd());
  sample_.clear();
  sample_delta_.clear();
  for (const auto& layer : layers_) {
    sample_.emplace_back(Eigen::VectorXd::Zero(layer.bias.size()));
    sample_delta_.emplace_back(Eigen::VectorXd::Zero(layer.bias.size()));
  }
}

Eigen::VectorXd Network::Parameters() const {
  Eigen::VectorXd theta(parameter_count_);
  Eigen::Index p = 0;
  for (const auto& layer : layers_) {
    for (Eigen::Index j = 0; j < layer.weights.rows(); ++j) {
      for (Eigen::Index i = 0; i < layer.weights.cols(); ++i) theta[p++] = layer.weights(j, i);
      theta[p++] = layer.bias[j];
    }
  }
  return theta;
}

void Network::SetParameters(const Eigen::Ref<const Eigen::VectorXd>& theta) {
  FDI_DEMAND(theta.size() == parameter_count_, "one value per parameter");
  Eigen::Index p = 0;
  for (auto& layer : layers_) {
    for (Eigen::Index j = 0; j < layer.weights.rows(); ++j) {
      for (Eigen::Index i = 0; i < layer.weights.cols(); ++i) layer.weights(j, i) = theta[p++];
      layer.bias[j] = theta[p++];
    }
  }
}

void Network::Initialize(std::uint64_t seed) {
  std::uint64_t state = seed;
  const auto uniform = [&] {  // [-1, 1)
    return static_cast<double>(SplitMix(state) >> 11) * 0x1.0p-52 - 1.0;
  };
  for (auto& layer : layers_) {
    const double r = 1.0 / std::sqrt(static_cast<double>(layer.weights.cols()));
    for (Eigen::Index j = 0; j < layer.weights.rows(); ++j) {
      for (Eigen::Index i = 0; i < layer.weights.cols(); ++i) layer.weights(j, i) = r * uniform();
      layer.bias[j] = r * uniform();
    }
  }
}

const Eigen::MatrixXd& Network::Forward(const Eigen::Ref<const Eigen::MatrixXd>& x) {
  FDI_DEMAND(x.rows() == input_size(), "one row per network input");
  activations_[0] = x;
  for (std::size_t l = 0; l < layers_.size(); ++l) {
    const DenseLayer& layer = layers_[l];
    Eigen::MatrixXd& a = activations_[l + 1];
    a.noalias() = layer.weights * activations_[l];
    a.colwise() += layer.bias;
    Apply(layer.activation, a);
  }
  return activations_.back();
}

void Network::Jacobian(Eigen::MatrixXd& jacobian) const {
  const Eigen::Index n = activations_[0].cols();
  const Eigen::Index outputs = output_size();
  jacobian.resize(n * outputs, parameter_count_);
  const std::size_t last = layers_.size() - 1;
  for (Eigen::Index o = 0; o < outputs; ++o) {
    // d output o / d z_L: the unit row o, times the output activation's slope.
    deltas_[last] = Eigen::MatrixXd::Zero(outputs, n);
    deltas_[last].row(o).setOnes();
    TimesSlope(layers_[last].activation, activations_[last + 1], deltas_[last]);
    for (std::size_t l = last; l > 0; --l) {
      deltas_[l - 1].noalias() = layers_[l].weights.transpose() * deltas_[l];
      TimesSlope(layers_[l - 1].activation, activations_[l], deltas_[l - 1]);
    }
    // Rows o, o + outputs, ... of the Jacobian: one per sample.
    Eigen::Index column = 0;
    for (std::size_t l = 0; l < layers_.size(); ++l) {
      const Eigen::MatrixXd& in = activations_[l];
      for (Eigen::Index j = 0; j < layers_[l].weights.rows(); ++j) {
        const auto d = deltas_[l].row(j).transpose();
        for (Eigen::Index i = 0; i <= in.rows(); ++i, ++column) {
          Eigen::Map<Eigen::VectorXd, 0, Eigen::InnerStride<>> out(
              jacobian.col(column).data() + o, n, Eigen::InnerStride<>(outputs));
          if (i < in.rows()) {
            out = d.cwiseProduct(in.row(i).transpose());
          } else {
            out = d;  // the bias
          }
        }
      }
    }
  }
}

void Network::Gradient(const Eigen::Ref<const Eigen::MatrixXd>& error,
                       Eigen::VectorXd& gradient) const {
  FDI_DEMAND(error.rows() == output_size() && error.cols() == activations_[0].cols(),
             "one error per output of each sample of the last Forward");
  gradient.resize(parameter_count_);
  const std::size_t last = layers_.size() - 1;
  deltas_[last] = error;
  TimesSlope(layers_[last].activation, activations_[last + 1], deltas_[last]);
  for (std::size_t l = last; l > 0; --l) {
    deltas_[l - 1].noalias() = layers_[l].weights.transpose() * deltas_[l];
    TimesSlope(layers_[l - 1].activation, activations_[l], deltas_[l - 1]);
  }
  Eigen::Index p = 0;
  for (std::size_t l = 0; l < layers_.size(); ++l) {
    const Eigen::MatrixXd w = deltas_[l] * activations_[l].transpose();  // neurons x inputs
    const Eigen::VectorXd b = deltas_[l].rowwise().sum();
    for (Eigen::Index j = 0; j < w.rows(); ++j) {
      for (Eigen::Index i = 0; i < w.cols(); ++i) gradient[p++] = w(j, i);
      gradient[p++] = b[j];
    }
  }
}

Eigen::MatrixXd Network::Outputs(const Eigen::Ref<const Eigen::MatrixXd>& x) const {
  FDI_DEMAND(x.rows() == input_size(), "one row per network input");
  Eigen::MatrixXd a = x;
  for (const DenseLayer& layer : layers_) {
    Eigen::MatrixXd z = layer.weights * a;
    z.colwise() += layer.bias;
    Apply(layer.activation, z);
    a = std::move(z);
  }
  return a;
}

double Network::SampleStep(const double* x, const double* y, double eta) {
  // Plain loops over the column-major weights, the activation chosen once per layer: for the
  // small layers of these models the general matrix kernels and a call per neuron cost more
  // than the arithmetic.
  const std::size_t count = layers_.size();
  for (std::size_t l = 0; l < count; ++l) {
    const DenseLayer& layer = layers_[l];
    const Eigen::Index rows = layer.weights.rows(), cols = layer.weights.cols();
    const double* w = layer.weights.data();
    const double* in = l == 0 ? x : sample_[l - 1].data();
    double* a = sample_[l].data();
    for (Eigen::Index j = 0; j < rows; ++j) a[j] = layer.bias[j];
    for (Eigen::Index i = 0; i < cols; ++i) {
      const double v = in[i];
      for (Eigen::Index j = 0; j < rows; ++j) a[j] += w[i * rows + j] * v;
    }
    switch (layer.activation) {
      case Activation::kIdentity: break;
      case Activation::kTanh:
        for (Eigen::Index j = 0; j < rows; ++j) a[j] = std::tanh(a[j]);
        break;
      default:
        for (Eigen::Index j = 0; j < rows; ++j) a[j] = Activate(layer.activation, a[j]);
        break;
    }
  }
  // Back-propagation: delta_L = (a_L - y) .* f', delta_{l-1} = (W_l' delta_l) .* f'.
  double squared = 0.0;
  {
    const std::size_t l = count - 1;
    const double* a = sample_[l].data();
    double* d = sample_delta_[l].data();
    for (Eigen::Index j = 0; j < layers_[l].bias.size(); ++j) {
      const double e = a[j] - y[j];
      squared += e * e;
      d[j] = e * ActivationSlope(layers_[l].activation, a[j]);
    }
  }
  for (std::size_t l = count - 1; l > 0; --l) {
    const DenseLayer& layer = layers_[l];
    const Eigen::Index rows = layer.weights.rows(), cols = layer.weights.cols();
    const double* w = layer.weights.data();
    const double* d = sample_delta_[l].data();
    const double* a = sample_[l - 1].data();
    double* below = sample_delta_[l - 1].data();
    for (Eigen::Index i = 0; i < cols; ++i) {
      double sum = 0.0;
      for (Eigen::Index j = 0; j < rows; ++j) sum += w[i * rows + j] * d[j];
      below[i] = sum * ActivationSlope(layers_[l - 1].activation, a[i]);
    }
  }
  // The updates, with the deltas of the weights before the step (all computed above).
  for (std::size_t l = 0; l < count; ++l) {
    DenseLayer& layer = layers_[l];
    const Eigen::Index rows = layer.weights.rows(), cols = layer.weights.cols();
    double* w = layer.weights.data();
    const double* d = sample_delta_[l].data();
    const double* in = l == 0 ? x : sample_[l - 1].data();
    for (Eigen::Index i = 0; i < cols; ++i) {
      const double v = in[i];
      for (Eigen::Index j = 0; j < rows; ++j) w[i * rows + j] -= eta * (d[j] * v);
    }
    for (Eigen::Index j = 0; j < rows; ++j) layer.bias[j] -= eta * d[j];
  }
  return squared;
}

void Network::Predict(const double* x, double* y) const {
  // Plain loops: at the sizes of eq. (7) (a few inputs, tens of neurons) a general
  // matrix-vector product costs more in dispatch than in arithmetic.
  const double* z = x;
  Eigen::Index width = input_size();
  for (std::size_t l = 0; l < layers_.size(); ++l) {
    const DenseLayer& layer = layers_[l];
    Eigen::VectorXd& a = sample_[l];
    const Eigen::Index rows = layer.weights.rows();
    for (Eigen::Index j = 0; j < rows; ++j) a[j] = layer.bias[j];
    for (Eigen::Index i = 0; i < width; ++i) {
      const double zi = z[i];
      const double* column = layer.weights.data() + i * rows;
      for (Eigen::Index j = 0; j < rows; ++j) a[j] += column[j] * zi;
    }
    ActivateAll(layer.activation, a.data(), rows);
    z = a.data();
    width = rows;
  }
  std::copy(z, z + output_size(), y);
}

}  // namespace fdi::mlp
