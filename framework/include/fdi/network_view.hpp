#pragma once

#include <cmath>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "fdi/export.hpp"

namespace fdi {

enum class Activation { kIdentity, kTanh, kLogistic, kRelu };

FDI_EXPORT const char* ActivationName(Activation activation);

/// tanh to within 5e-16 relative, about twice as fast as glibc's: expm1 near 0, where
/// 1 - exp(-2|x|) would cancel, exp elsewhere. Prediction runs it once per neuron and sample.
inline double Tanh(double x) {
  const double a = std::abs(x);
  if (a < 0.25) {
    const double t = std::expm1(-2.0 * a);
    return std::copysign(-t / (2.0 + t), x);
  }
  const double e = std::exp(-2.0 * a);
  return std::copysign((1.0 - e) / (1.0 + e), x);
}

inline double Activate(Activation activation, double x) {
  switch (activation) {
    case Activation::kIdentity: return x;
    case Activation::kTanh: return Tanh(x);
    case Activation::kLogistic: return 1.0 / (1.0 + std::exp(-x));
    case Activation::kRelu: return x > 0.0 ? x : 0.0;
  }
  return x;
}

/// One dense layer: a = f(W z + b), W is outputs x inputs.
struct DenseLayer {
  Eigen::MatrixXd weights;
  Eigen::VectorXd bias;
  Activation activation = Activation::kIdentity;
};

/// The framework's view of a feed-forward network, which models may expose and thresholds may
/// consume without linking each other (PAPER.md eq. 7 is one hidden tanh layer and a linear
/// output). With raw input x, the network computes
///   z0 = (x - input_offset) .* input_scale,   z_{l+1} = f_l(W_l z_l + b_l),
///   y  = z_L .* output_scale + output_offset,
/// so a bound on raw inputs maps to a bound on raw outputs through the same arithmetic.
struct FDI_EXPORT NetworkView {
  /// The model's input channels in order (with delays, e.g. "U_m[-25]"), and its outputs.
  std::vector<std::string> inputs;
  std::vector<std::string> outputs;
  Eigen::VectorXd input_offset;
  Eigen::VectorXd input_scale;
  std::vector<DenseLayer> layers;
  Eigen::VectorXd output_offset;
  Eigen::VectorXd output_scale;

  int input_size() const { return static_cast<int>(input_offset.size()); }
  int output_size() const { return static_cast<int>(output_offset.size()); }

  /// Throws fdi::Error when the shapes do not chain or a value is not finite.
  void Check() const;
  /// The raw output for raw input x (allocates; for checks and tests, not hot paths).
  Eigen::VectorXd Evaluate(const Eigen::Ref<const Eigen::VectorXd>& x) const;
  /// An equivalent view whose scaling is folded into the first and last layers (offsets 0,
  /// scales 1). Requires the last layer to be linear.
  NetworkView Folded() const;
};

}  // namespace fdi
