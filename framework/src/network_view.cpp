// TanhAll instantiates detail::TanhOf on 32- and 64-byte vectors. TanhOf is always inlined, so no
// such vector crosses a call in a clone without AVX, whatever GCC's ABI note says.
#if defined(__clang__)
#pragma clang diagnostic ignored "-Wpsabi"
#elif defined(__GNUC__)
#pragma GCC diagnostic ignored "-Wpsabi"
#endif
#include "fdi/network_view.hpp"

#include <cmath>
#include <cstring>

#include "fdi/error.hpp"

namespace fdi {

const char* ActivationName(Activation activation) {
  switch (activation) {
    case Activation::kIdentity: return "identity";
    case Activation::kTanh: return "tanh";
    case Activation::kLogistic: return "logistic";
    case Activation::kRelu: return "relu";
  }
  return "?";
}

namespace detail {

// GCC builds AVX-512, AVX2 and baseline clones and picks one at load (ifunc). This file is built
// with -ffp-contract=off, so no clone fuses a multiply and an add (AVX-512 could), and each gives
// the bits of Tanh: the same IEEE operations, in the same order, on more lanes.
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && defined(__ELF__)
#define FDI_TANH_CLONES __attribute__((target_clones("avx512f", "avx2", "default")))
#else
#define FDI_TANH_CLONES
#endif

namespace {
using Double8 = double __attribute__((vector_size(64)));
using Bits8 = std::uint64_t __attribute__((vector_size(64)));
using Double4 = double __attribute__((vector_size(32)));
using Bits4 = std::uint64_t __attribute__((vector_size(32)));
using Double2 = double __attribute__((vector_size(16)));
using Bits2 = std::uint64_t __attribute__((vector_size(16)));

// tanh in place on the lanes of one vector D from a; inlined into each clone, so built for its
// target.
template <class D, class B>
[[gnu::always_inline]] inline void TanhLanes(double* a) {
  static_assert(sizeof(D) == sizeof(B) && sizeof(D) > sizeof(double));
  D x;
  std::memcpy(&x, a, sizeof x);
  const D y = TanhOf<D, B>(x);
  std::memcpy(a, &y, sizeof y);
}
}  // namespace

FDI_TANH_CLONES void TanhAll(double* a, std::ptrdiff_t n) {
  std::ptrdiff_t i = 0;
  for (; i + 8 <= n; i += 8) TanhLanes<Double8, Bits8>(a + i);
  if (i + 4 <= n) {
    TanhLanes<Double4, Bits4>(a + i);
    i += 4;
  }
  if (i + 2 <= n) {
    TanhLanes<Double2, Bits2>(a + i);
    i += 2;
  }
  for (; i < n; ++i) a[i] = Tanh(a[i]);
}

}  // namespace detail

void NetworkView::Check() const {
  const auto fail = [](const std::string& why) { throw Error("Network view: " + why + "."); };
  if (layers.empty()) fail("it has no layers");
  if (input_scale.size() != input_offset.size()) fail("input offset and scale differ in size");
  if (output_scale.size() != output_offset.size()) fail("output offset and scale differ in size");
  if (static_cast<int>(inputs.size()) != input_size()) {
    fail("it names " + std::to_string(inputs.size()) + " inputs but scales " +
         std::to_string(input_size()));
  }
  if (static_cast<int>(outputs.size()) != output_size()) {
    fail("it names " + std::to_string(outputs.size()) + " outputs but scales " +
         std::to_string(output_size()));
  }
  Eigen::Index width = input_offset.size();
  for (std::size_t l = 0; l < layers.size(); ++l) {
    const DenseLayer& layer = layers[l];
    const std::string name = "layer " + std::to_string(l + 1);
    if (layer.weights.cols() != width) {
      fail(name + " takes " + std::to_string(layer.weights.cols()) +
           " inputs, the previous stage gives " + std::to_string(width));
    }
    if (layer.bias.size() != layer.weights.rows()) fail(name + " has a bias of the wrong size");
    if (!layer.weights.allFinite() || !layer.bias.allFinite())
      fail(name + " has a non-finite value");
    width = layer.weights.rows();
  }
  if (width != output_offset.size()) fail("the last layer's width differs from the output count");
  if (!input_offset.allFinite() || !input_scale.allFinite() || !output_offset.allFinite() ||
      !output_scale.allFinite()) {
    fail("its scaling has a non-finite value");
  }
}

Eigen::VectorXd NetworkView::Evaluate(const Eigen::Ref<const Eigen::VectorXd>& x) const {
  FDI_DEMAND(x.size() == input_size(), "network input has the declared size");
  Eigen::VectorXd z = (x - input_offset).cwiseProduct(input_scale);
  for (const DenseLayer& layer : layers) {
    Eigen::VectorXd a = layer.weights * z + layer.bias;
    for (Eigen::Index i = 0; i < a.size(); ++i) a[i] = Activate(layer.activation, a[i]);
    z = std::move(a);
  }
  return z.cwiseProduct(output_scale) + output_offset;
}

NetworkView NetworkView::Folded() const {
  Check();
  if (layers.back().activation != Activation::kIdentity) {
    throw Error("Network view: only a network with a linear output layer can be folded.");
  }
  NetworkView folded = *this;
  // First layer: W ((x - o) .* s) + b = (W diag(s)) x + (b - W diag(s) o).
  DenseLayer& first = folded.layers.front();
  first.weights = layers.front().weights * input_scale.asDiagonal();
  first.bias = layers.front().bias - first.weights * input_offset;
  // Last layer (linear): (W z + b) .* s + o = (diag(s) W) z + (b .* s + o).
  DenseLayer& last = folded.layers.back();
  last.weights = output_scale.asDiagonal() * last.weights;
  last.bias = last.bias.cwiseProduct(output_scale) + output_offset;
  folded.input_offset.setZero();
  folded.input_scale.setOnes();
  folded.output_offset.setZero();
  folded.output_scale.setOnes();
  return folded;
}

}  // namespace fdi
