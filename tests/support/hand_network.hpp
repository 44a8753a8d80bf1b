#pragma once

// A NetworkView computed element by element from its raw weights and scaling, independently of
// fdi::Activate, NetworkView::Evaluate and the Lemma-1 Bounder: what the tests of the view, the
// bounds and the threshold check them against.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "fdi/network_view.hpp"

namespace fdi::test {

inline double HandActivate(Activation activation, double v) {
  switch (activation) {
    case Activation::kIdentity: return v;
    case Activation::kTanh: return std::tanh(v);
    case Activation::kLogistic:
      return v >= 0.0 ? 1.0 / (1.0 + std::exp(-v)) : std::exp(v) / (std::exp(v) + 1.0);
    case Activation::kRelu: return v > 0.0 ? v : 0.0;
  }
  return std::numeric_limits<double>::quiet_NaN();
}

/// Every raw output at raw input x, as the NetworkView comment writes it:
/// z0 = (x - offset) .* scale, z_{l+1} = f_l(W_l z_l + b_l), y = z_L .* out_scale + out_offset.
inline std::vector<double> HandEvaluate(const NetworkView& net, const std::vector<double>& x) {
  std::vector<double> z(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) {
    const auto k = static_cast<Eigen::Index>(i);
    z[i] = (x[i] - net.input_offset[k]) * net.input_scale[k];
  }
  for (const DenseLayer& layer : net.layers) {
    std::vector<double> a(static_cast<std::size_t>(layer.weights.rows()));
    for (Eigen::Index r = 0; r < layer.weights.rows(); ++r) {
      double sum = layer.bias[r];
      for (Eigen::Index c = 0; c < layer.weights.cols(); ++c) {
        sum += layer.weights(r, c) * z[static_cast<std::size_t>(c)];
      }
      a[static_cast<std::size_t>(r)] = HandActivate(layer.activation, sum);
    }
    z = std::move(a);
  }
  std::vector<double> y(z.size());
  for (std::size_t i = 0; i < z.size(); ++i) {
    const auto k = static_cast<Eigen::Index>(i);
    y[i] = z[i] * net.output_scale[k] + net.output_offset[k];
  }
  return y;
}

/// Raw output `output` at raw input x.
inline double HandForward(const NetworkView& net, int output, const std::vector<double>& x) {
  return HandEvaluate(net, x)[static_cast<std::size_t>(output)];
}

struct HandRange {
  double lo;
  double hi;
};

/// Lemma 1 by brute force on one hidden layer: each neuron at sigma(a_j -+ sum_c |w1_jc|
/// delta_c), every vertex xi^kappa of the hidden-layer box (eq. 11), kappa = 1..2^q, through the
/// output layer and scaling.
inline HandRange HandLemma1Vertices(const NetworkView& net, int output,
                                    const std::vector<double>& x, const std::vector<int>& channels,
                                    const std::vector<double>& delta) {
  const DenseLayer& hidden = net.layers.front();
  const DenseLayer& last = net.layers.back();
  const auto q = static_cast<int>(hidden.weights.rows());
  std::vector<double> lo(static_cast<std::size_t>(q)), hi(static_cast<std::size_t>(q));
  for (int j = 0; j < q; ++j) {
    double a = hidden.bias[j];
    for (std::size_t i = 0; i < x.size(); ++i) {
      const auto k = static_cast<Eigen::Index>(i);
      a += hidden.weights(j, k) * (x[i] - net.input_offset[k]) * net.input_scale[k];
    }
    double spread = 0.0;
    for (std::size_t c = 0; c < channels.size(); ++c) {
      const auto k = static_cast<Eigen::Index>(channels[c]);
      spread += std::abs(hidden.weights(j, k) * net.input_scale[k]) * delta[c];
    }
    lo[static_cast<std::size_t>(j)] = HandActivate(hidden.activation, a - spread);
    hi[static_cast<std::size_t>(j)] = HandActivate(hidden.activation, a + spread);
  }
  const auto o = static_cast<Eigen::Index>(output);
  HandRange r{std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()};
  for (std::uint32_t kappa = 0; kappa < (std::uint32_t{1} << q); ++kappa) {
    double v = last.bias[o];
    for (int j = 0; j < q; ++j) {
      const auto k = static_cast<std::size_t>(j);
      v += last.weights(o, j) * (((kappa >> j) & 1U) != 0 ? hi[k] : lo[k]);
    }
    const double y = v * net.output_scale[o] + net.output_offset[o];
    r.lo = std::min(r.lo, y);
    r.hi = std::max(r.hi, y);
  }
  return r;
}

/// Output `output` sampled at n >= 2 evenly spaced points of x + d e_channel, d in [-delta,
/// delta], both ends included: the smallest and largest values, and whether either lies away
/// from both ends.
struct HandSamples {
  double min = std::numeric_limits<double>::infinity();
  double max = -std::numeric_limits<double>::infinity();
  bool interior = false;
};
inline HandSamples HandSampleAlong(const NetworkView& net, int output, const std::vector<double>& x,
                                   int channel, double delta, int n) {
  HandSamples s;
  int arg_min = 0, arg_max = 0;
  std::vector<double> p = x;
  const auto c = static_cast<std::size_t>(channel);
  for (int k = 0; k < n; ++k) {
    const double d = k == n - 1 ? delta : -delta + 2.0 * delta * k / (n - 1);
    p[c] = x[c] + d;
    const double y = HandForward(net, output, p);
    if (y < s.min) {
      s.min = y;
      arg_min = k;
    }
    if (y > s.max) {
      s.max = y;
      arg_max = k;
    }
  }
  s.interior = (arg_min != 0 && arg_min != n - 1) || (arg_max != 0 && arg_max != n - 1);
  return s;
}

}  // namespace fdi::test
