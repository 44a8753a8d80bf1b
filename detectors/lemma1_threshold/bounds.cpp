#include "bounds.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "fdi/error.hpp"

namespace fdi::lemma1 {

namespace {

// Bisection stops below this share of the perturbation's width: doubles cannot split further
// in any useful way, and the node's enclosure is accepted as it is.
constexpr double kSmallestShare = 1e-13;
constexpr int kMaxDepth = 64;

}  // namespace

Bounder::Bounder(const NetworkView& view, int output, std::vector<int> channels)
    : channels_(std::move(channels)) {
  const NetworkView folded = view.Folded();
  inputs_ = folded.input_size();
  if (output < 0 || output >= folded.output_size()) {
    throw Error("Lemma 1: output " + std::to_string(output) + " is not one of the network's " +
                std::to_string(folded.output_size()) + ".");
  }
  if (channels_.empty()) throw Error("Lemma 1: no input channel is perturbed.");
  for (std::size_t i = 0; i < channels_.size(); ++i) {
    if (channels_[i] < 0 || channels_[i] >= inputs_) {
      throw Error("Lemma 1: input " + std::to_string(channels_[i]) + " is not one of the " +
                  std::to_string(inputs_) + " inputs.");
    }
    for (std::size_t j = 0; j < i; ++j) {
      if (channels_[i] == channels_[j]) {
        throw Error("Lemma 1: input " + std::to_string(channels_[i]) + " is perturbed twice.");
      }
    }
  }
  if (folded.layers.size() < 2) {
    throw Error("Lemma 1 bounds a network with a hidden layer; this one has none.");
  }
  for (std::size_t l = 0; l < folded.layers.size(); ++l) {
    const DenseLayer& d = folded.layers[l];
    Layer layer{d.weights, d.bias, d.activation};
    if (l + 1 == folded.layers.size()) {
      layer.weights = d.weights.row(output);
      layer.bias = d.bias.segment(output, 1);
    }
    layers_.push_back(std::move(layer));
  }
  if (one_hidden_layer()) {
    const Layer& hidden = layers_.front();
    const auto q = hidden.bias.size();
    w1c_.resize(static_cast<std::size_t>(q));
    w2_.resize(static_cast<std::size_t>(q));
    for (Eigen::Index j = 0; j < q; ++j) {
      w1c_[static_cast<std::size_t>(j)] = hidden.weights(j, channels_.front());
      w2_[static_cast<std::size_t>(j)] = layers_.back().weights(0, j);
    }
    b2_ = layers_.back().bias[0];
  }
  Eigen::Index widest = inputs_;
  for (const Layer& l : layers_) widest = std::max(widest, l.bias.size());
  const auto n = static_cast<std::size_t>(widest);
  a0_.resize(n);
  ends_.resize(2 * n);
  z_.resize(n);
  zr_.resize(n);
  next_.resize(n);
  next_r_.resize(n);
  point_.resize(static_cast<std::size_t>(inputs_));
  pool_.resize(static_cast<std::size_t>(kMaxDepth + 2) * 2 *
               static_cast<std::size_t>(hidden_size()));
}

double Bounder::Evaluate(const double* x) {
  return EvaluateAt(x, nullptr);
}

double Bounder::EvaluateAt(const double* x, const double* offset) {
  std::copy(x, x + inputs_, z_.begin());
  if (offset != nullptr) {
    for (std::size_t i = 0; i < channels_.size(); ++i) {
      z_[static_cast<std::size_t>(channels_[i])] += offset[i];
    }
  }
  Eigen::Index width = inputs_;
  for (const Layer& layer : layers_) {
    const Eigen::Index rows = layer.bias.size();
    for (Eigen::Index j = 0; j < rows; ++j) {
      double a = layer.bias[j];
      for (Eigen::Index i = 0; i < width; ++i)
        a += layer.weights(j, i) * z_[static_cast<std::size_t>(i)];
      next_[static_cast<std::size_t>(j)] = Activate(layer.activation, a);
    }
    std::copy(next_.begin(), next_.begin() + rows, z_.begin());
    width = rows;
  }
  return z_[0];
}

Range Bounder::Propagate(const double* x, const double* centre, const double* radius) {
  std::copy(x, x + inputs_, z_.begin());
  std::fill(zr_.begin(), zr_.begin() + inputs_, 0.0);
  for (std::size_t i = 0; i < channels_.size(); ++i) {
    const auto c = static_cast<std::size_t>(channels_[i]);
    if (centre != nullptr) z_[c] += centre[i];
    zr_[c] = radius[i];
  }
  Eigen::Index width = inputs_;
  for (std::size_t l = 0; l < layers_.size(); ++l) {
    const Layer& layer = layers_[l];
    const Eigen::Index rows = layer.bias.size();
    for (Eigen::Index j = 0; j < rows; ++j) {
      double c = layer.bias[j];
      double r = 0.0;
      for (Eigen::Index i = 0; i < width; ++i) {
        const auto k = static_cast<std::size_t>(i);
        c += layer.weights(j, i) * z_[k];
        // Only the first layer's perturbed columns and every later column carry a radius.
        if (zr_[k] != 0.0) r += std::abs(layer.weights(j, i)) * zr_[k];
      }
      const auto k = static_cast<std::size_t>(j);
      if (layer.activation == Activation::kIdentity) {
        next_[k] = c;
        next_r_[k] = r;
      } else {
        // Monotone activations map the interval's ends to the image's ends.
        const double lo = Activate(layer.activation, c - r);
        const double hi = Activate(layer.activation, c + r);
        next_[k] = 0.5 * (lo + hi);
        next_r_[k] = 0.5 * (hi - lo);
        // Rounding of the midpoint form: widen by the ulps it may have lost.
        next_r_[k] +=
            4.0 * std::numeric_limits<double>::epsilon() * std::max(std::abs(lo), std::abs(hi));
      }
    }
    std::copy(next_.begin(), next_.begin() + rows, z_.begin());
    std::copy(next_r_.begin(), next_r_.begin() + rows, zr_.begin());
    width = rows;
  }
  return {z_[0] - zr_[0], z_[0] + zr_[0]};
}

Range Bounder::Box(const double* x, const double* radius) {
  if (!one_hidden_layer() || channels_.size() != 1) return Propagate(x, nullptr, radius);
  // Lemma 1 as printed, O(q): each neuron's lower or upper activation, by the sign of its
  // output weight.
  const Layer& hidden = layers_.front();
  const Eigen::Index q = hidden.bias.size();
  const double* lo = ends_.data();
  const double* hi = lo + q;
  HiddenBox(x, radius);
  Range y{b2_, b2_};
  for (Eigen::Index j = 0; j < q; ++j) {
    const double w = w2_[static_cast<std::size_t>(j)];
    y.lo += w * (w >= 0.0 ? lo[j] : hi[j]);
    y.hi += w * (w >= 0.0 ? hi[j] : lo[j]);
  }
  return y;
}

void Bounder::HiddenBox(const double* x, const double* radius) {
  // Each neuron at the most negative and most positive pre-activation the perturbation allows
  // (paper: xi_l = sigma_l(W1 zeta -+ |w1_l^i| delta)); activations monotone. Both ends in one
  // array, activated in one pass.
  const Layer& hidden = layers_.front();
  const Eigen::Index q = hidden.bias.size();
  double* lo = ends_.data();
  double* hi = lo + q;
  // Column by column (the weights are column-major), each sum in the order of the inputs.
  const double* w = hidden.weights.data();
  for (Eigen::Index j = 0; j < q; ++j) {
    lo[j] = hidden.bias[j];
    hi[j] = 0.0;
  }
  for (Eigen::Index i = 0; i < inputs_; ++i) {
    const double xi = x[i];
    const double* column = w + i * q;
    for (Eigen::Index j = 0; j < q; ++j) lo[j] += column[j] * xi;
  }
  for (std::size_t c = 0; c < channels_.size(); ++c) {
    const double r = radius[c];
    const double* column = w + static_cast<Eigen::Index>(channels_[c]) * q;
    for (Eigen::Index j = 0; j < q; ++j) hi[j] += std::abs(column[j]) * r;
  }
  for (Eigen::Index j = 0; j < q; ++j) {
    const double a = lo[j], spread = hi[j];
    lo[j] = a - spread;
    hi[j] = a + spread;
  }
  ActivateAll(hidden.activation, lo, 2 * q);
}

Range Bounder::Vertices(const double* x, const double* radius) {
  if (!one_hidden_layer()) {
    throw Error("Lemma 1 vertices: the enumeration is for one hidden layer; this network has " +
                std::to_string(layers_.size() - 1) + ". Use box or exact.");
  }
  const Eigen::Index q = layers_.front().bias.size();
  if (q > kMaxVertexNeurons) {
    throw Error("Lemma 1 vertices: 2^" + std::to_string(q) +
                " vertices are too many to enumerate (at most 2^" +
                std::to_string(kMaxVertexNeurons) + "). Use box, which gives the same numbers.");
  }
  HiddenBox(x, radius);
  const double* ends = ends_.data();  // neuron l: lower end at l, upper at l + q
  const double* w2 = w2_.data();
  const double b2 = b2_;
  Range y{std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()};
  const std::uint32_t count = std::uint32_t{1} << q;
  for (std::uint32_t kappa = 0; kappa < count; ++kappa) {
    // The vertex xi^kappa and its output C W2 xi^kappa; bit l of kappa picks neuron l's end by
    // an index, not a branch, so the time does not hang on branch prediction.
    double v = b2;
    for (Eigen::Index l = 0; l < q; ++l) {
      v += w2[l] * ends[l + static_cast<Eigen::Index>((kappa >> l) & 1U) * q];
    }
    y.lo = std::min(y.lo, v);
    y.hi = std::max(y.hi, v);
  }
  return y;
}

Range Bounder::Exact(const double* x, const double* radius, double tolerance, ExactStats* stats,
                     std::int64_t max_evaluations) {
  FDI_DEMAND(tolerance > 0.0, "the tolerance is positive");
  ExactStats local;
  ExactStats& s = stats != nullptr ? *stats : local;
  s = ExactStats{};
  if (one_hidden_layer() && channels_.size() == 1) {
    return Exact1d(x, radius[0], tolerance, s, max_evaluations);
  }
  return ExactBoxes(x, radius, tolerance, s, max_evaluations);
}

// The output along one channel is f(d) = b2 + sum_j w2_j tanh(a_j + w1c_j d) on [-delta, delta].
// Each node [d1, d2] keeps f and the hidden activations h at both ends. Two enclosures of f on it,
// both O(q) from what the node holds:
//   box:   each h_j lies between its end values (a_j is linear in d, tanh monotone);
//   slope: f' = sum_j w2_j w1c_j (1 - h_j^2) lies in [g_lo, g_hi], and 1 - h^2 is largest
//          where |a| is least; so f stays below both lines f(d1) + g_hi (d - d1) and
//          f(d2) - g_lo (d2 - d), and above the two mirrored ones. Where [g_lo, g_hi] excludes
//          0 the function is monotone on the node and its ends are its range.
// Nodes whose bound could beat the best value found by more than the tolerance are bisected.
Range Bounder::Exact1d(const double* x, double delta, double tolerance, ExactStats& s,
                       std::int64_t max_evaluations) {
  const Layer& hidden = layers_.front();
  const auto q = static_cast<std::size_t>(hidden.bias.size());
  const Activation act = hidden.activation;
  // The slope bound needs f' = w2 w1c act'(a) with act' largest at a = 0 and falling off
  // symmetrically: tanh and logistic. Other activations use the box enclosure alone.
  const bool sloped = act == Activation::kTanh || act == Activation::kLogistic;
  double* a = a0_.data();
  for (std::size_t j = 0; j < q; ++j) {
    double v = hidden.bias[static_cast<Eigen::Index>(j)];
    for (Eigen::Index i = 0; i < inputs_; ++i)
      v += hidden.weights(static_cast<Eigen::Index>(j), i) * x[i];
    a[j] = v;
  }
  const auto eval = [&](double d, double* h) {
    double f = b2_;
    for (std::size_t j = 0; j < q; ++j) {
      h[j] = Activate(act, a[j] + w1c_[j] * d);
      f += w2_[j] * h[j];
    }
    ++s.evaluations;
    return f;
  };
  // act'(a) from act(a): tanh' = 1 - h^2, logistic' = h (1 - h).
  const auto derivative = [&](double h) {
    return act == Activation::kTanh ? 1.0 - h * h : h * (1.0 - h);
  };
  const double peak = act == Activation::kTanh ? 1.0 : 0.25;
  const double centre_h = act == Activation::kTanh ? 0.0 : 0.5;

  struct Node {
    double d1, d2, f1, f2;
    int depth;
  };
  Node stack[kMaxDepth + 2];
  int top = 0;
  // Node at stack position p keeps its end activations at pool_[2qp, 2qp + q) and [.. + q, 2q).
  const auto h1_of = [&](int p) { return pool_.data() + 2 * q * static_cast<std::size_t>(p); };
  const auto h2_of = [&](int p) { return h1_of(p) + q; };
  stack[0] = {-delta, delta, eval(-delta, h1_of(0)), eval(delta, h2_of(0)), 0};
  top = 1;
  double best_lo = std::min(stack[0].f1, stack[0].f2);
  double best_hi = std::max(stack[0].f1, stack[0].f2);
  double bound_lo = best_lo;
  double bound_hi = best_hi;
  const double smallest = kSmallestShare * 2.0 * delta;
  std::vector<double>& mid = next_r_;
  while (top > 0) {
    const int p = top - 1;
    const Node node = stack[p];
    const double* h1 = h1_of(p);
    const double* h2 = h2_of(p);
    double u_box = b2_, l_box = b2_, g_lo = 0.0, g_hi = 0.0;
    for (std::size_t j = 0; j < q; ++j) {
      const double e1 = w2_[j] * h1[j];
      const double e2 = w2_[j] * h2[j];
      u_box += std::max(e1, e2);
      l_box += std::min(e1, e2);
      if (sloped) {
        const double s1 = derivative(h1[j]);
        const double s2 = derivative(h2[j]);
        const bool spans_peak = (h1[j] - centre_h) * (h2[j] - centre_h) <= 0.0;
        const double s_max = spans_peak ? peak : std::max(s1, s2);
        const double s_min = std::min(s1, s2);
        const double c = w2_[j] * w1c_[j];
        g_lo += c * (c >= 0.0 ? s_min : s_max);
        g_hi += c * (c >= 0.0 ? s_max : s_min);
      }
    }
    // Rounding slack of the sums above.
    const double slack = 1e-14 * (std::abs(u_box) + std::abs(l_box) + 1.0);
    u_box += slack;
    l_box -= slack;
    double u = u_box, l = l_box;
    if (sloped) {
      const double w = node.d2 - node.d1;
      const double g_slack = 1e-12 * (std::abs(g_lo) + std::abs(g_hi));
      g_lo -= g_slack;
      g_hi += g_slack;
      if (g_lo >= 0.0 || g_hi <= 0.0) {
        u = std::min(u, std::max(node.f1, node.f2) + slack);
        l = std::max(l, std::min(node.f1, node.f2) - slack);
      } else {
        // Where the rising line from d1 meets the falling line into d2, and the mirror image.
        const double t_hi = (node.f2 - node.f1 - g_lo * w) / (g_hi - g_lo);
        const double t_lo = (node.f2 - node.f1 - g_hi * w) / (g_lo - g_hi);
        u = std::min(u, node.f1 + g_hi * std::clamp(t_hi, 0.0, w) + slack);
        l = std::max(l, node.f1 + g_lo * std::clamp(t_lo, 0.0, w) - slack);
      }
    }
    const bool refine = (u > best_hi + tolerance || l < best_lo - tolerance) &&
                        node.d2 - node.d1 > smallest && node.depth < kMaxDepth &&
                        s.evaluations < max_evaluations;
    if (!refine) {
      if (u > best_hi + tolerance || l < best_lo - tolerance) s.converged = false;
      bound_hi = std::max(bound_hi, u);
      bound_lo = std::min(bound_lo, l);
      --top;
      continue;
    }
    // Bisect: the right half goes to p + 1 (ends mid, d2), the left stays at p (ends d1, mid).
    const double dm = 0.5 * (node.d1 + node.d2);
    const double fm = eval(dm, mid.data());
    best_hi = std::max(best_hi, fm);
    best_lo = std::min(best_lo, fm);
    std::copy(h2, h2 + q, h2_of(p + 1));
    std::copy(mid.begin(), mid.begin() + static_cast<std::ptrdiff_t>(q), h1_of(p + 1));
    std::copy(mid.begin(), mid.begin() + static_cast<std::ptrdiff_t>(q), h2_of(p));
    stack[p + 1] = {dm, node.d2, fm, node.f2, node.depth + 1};
    stack[p] = {node.d1, dm, node.f1, fm, node.depth + 1};
    top = p + 2;
  }
  return {std::min(bound_lo, best_lo), std::max(bound_hi, best_hi)};
}

// Several channels or deeper networks: sub-boxes of the perturbation, each enclosed by interval
// propagation and evaluated at its centre; the widest side (relative to its radius) is halved.
Range Bounder::ExactBoxes(const double* x, const double* radius, double tolerance, ExactStats& s,
                          std::int64_t max_evaluations) {
  const std::size_t p = channels_.size();
  // A node: centre offsets then half-widths, p values each, and its depth.
  std::vector<double> nodes(2 * p);
  std::vector<int> depths{0};
  for (std::size_t c = 0; c < p; ++c) {
    nodes[c] = 0.0;
    nodes[p + c] = radius[c];
  }
  double best_lo = std::numeric_limits<double>::infinity();
  double best_hi = -best_lo;
  double bound_lo = best_lo, bound_hi = best_hi;
  std::vector<double> centre(p), half(p);
  while (!depths.empty()) {
    const std::size_t at = nodes.size() - 2 * p;
    std::copy(nodes.begin() + static_cast<std::ptrdiff_t>(at),
              nodes.begin() + static_cast<std::ptrdiff_t>(at + p), centre.begin());
    std::copy(nodes.begin() + static_cast<std::ptrdiff_t>(at + p), nodes.end(), half.begin());
    const int depth = depths.back();
    nodes.resize(at);
    depths.pop_back();
    const double f = EvaluateAt(x, centre.data());
    ++s.evaluations;
    best_lo = std::min(best_lo, f);
    best_hi = std::max(best_hi, f);
    const Range enclosure = Propagate(x, centre.data(), half.data());
    std::size_t widest = 0;
    double share = 0.0;
    for (std::size_t c = 0; c < p; ++c) {
      const double r = radius[c] > 0.0 ? half[c] / radius[c] : 0.0;
      if (r > share) {
        share = r;
        widest = c;
      }
    }
    const bool loose = enclosure.hi > best_hi + tolerance || enclosure.lo < best_lo - tolerance;
    if (!loose || share <= kSmallestShare || depth >= 40 * static_cast<int>(p) ||
        s.evaluations >= max_evaluations) {
      if (loose) s.converged = false;
      bound_lo = std::min(bound_lo, enclosure.lo);
      bound_hi = std::max(bound_hi, enclosure.hi);
      continue;
    }
    for (const double side : {-0.5, 0.5}) {
      for (std::size_t c = 0; c < p; ++c) {
        nodes.push_back(c == widest ? centre[c] + side * half[c] : centre[c]);
      }
      for (std::size_t c = 0; c < p; ++c) nodes.push_back(c == widest ? 0.5 * half[c] : half[c]);
      depths.push_back(depth + 1);
    }
  }
  return {std::min(bound_lo, best_lo), std::max(bound_hi, best_hi)};
}

}  // namespace fdi::lemma1
