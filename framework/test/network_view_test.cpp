#include "fdi/network_view.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "fdi/channel.hpp"
#include "fdi/error.hpp"
#include "hand_network.hpp"

namespace fdi {
namespace {

using ::fdi::test::HandActivate;
using ::fdi::test::HandEvaluate;
using ::testing::HasSubstr;

constexpr Activation kActivations[] = {Activation::kIdentity, Activation::kTanh,
                                       Activation::kLogistic, Activation::kRelu};

class NetFactory {
 public:
  explicit NetFactory(unsigned seed) : rng_(seed) {}

  int Int(int low, int high) { return std::uniform_int_distribution<int>(low, high)(rng_); }
  double Real(double low, double high) {
    return std::uniform_real_distribution<double>(low, high)(rng_);
  }
  Activation AnyActivation() { return kActivations[Int(0, 3)]; }
  // A scale of either sign, never near 0.
  double Scale() { return (Int(0, 1) == 0 ? -1.0 : 1.0) * Real(0.2, 3.0); }

  Eigen::VectorXd Vector(Eigen::Index size, double low, double high) {
    Eigen::VectorXd v(size);
    for (Eigen::Index i = 0; i < size; ++i) v[i] = Real(low, high);
    return v;
  }

  // A network with `layer_count` layers of random widths; the last layer has `last`.
  NetworkView Make(int layer_count, Activation last) {
    NetworkView net;
    const int inputs = Int(1, 4);
    for (int i = 0; i < inputs; ++i) net.inputs.push_back("in" + std::to_string(i));
    net.input_offset = Vector(inputs, -2.0, 2.0);
    net.input_scale.resize(inputs);
    for (Eigen::Index i = 0; i < inputs; ++i) net.input_scale[i] = Scale();
    Eigen::Index width = inputs;
    for (int l = 0; l < layer_count; ++l) {
      const int rows = Int(1, 5);
      DenseLayer layer;
      layer.weights.resize(rows, width);
      for (Eigen::Index r = 0; r < rows; ++r) {
        for (Eigen::Index c = 0; c < width; ++c) layer.weights(r, c) = Real(-1.5, 1.5);
      }
      layer.bias = Vector(rows, -1.0, 1.0);
      layer.activation = l + 1 == layer_count ? last : AnyActivation();
      net.layers.push_back(layer);
      width = rows;
    }
    for (Eigen::Index i = 0; i < width; ++i) net.outputs.push_back("out" + std::to_string(i));
    net.output_offset = Vector(width, -5.0, 5.0);
    net.output_scale.resize(width);
    for (Eigen::Index i = 0; i < width; ++i) net.output_scale[i] = Scale();
    return net;
  }

  std::vector<double> Input(int size) {
    std::vector<double> x(static_cast<std::size_t>(size));
    for (double& v : x) v = Real(-4.0, 4.0);
    return x;
  }

 private:
  std::mt19937 rng_;
};

Eigen::VectorXd ToEigen(const std::vector<double>& x) {
  return Eigen::Map<const Eigen::VectorXd>(x.data(), static_cast<Eigen::Index>(x.size()));
}

// |a - b| within 1e-12 relative (absolute below magnitude 1).
void ExpectClose(const Eigen::VectorXd& actual, const std::vector<double>& expected) {
  ASSERT_EQ(actual.size(), static_cast<Eigen::Index>(expected.size()));
  for (std::size_t i = 0; i < expected.size(); ++i) {
    const double e = expected[i];
    EXPECT_NEAR(actual[static_cast<Eigen::Index>(i)], e, 1e-12 * std::max(1.0, std::abs(e)))
        << "output " << i;
  }
}

std::string ErrorOf(const NetworkView& net) {
  try {
    net.Check();
  } catch (const Error& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected an fdi::Error";
  return "";
}

// A valid 3 -> 4 (tanh) -> 2 (identity) network.
NetworkView SmallNet() {
  NetworkView net;
  net.inputs = {"a", "b", "c"};
  net.outputs = {"y", "z"};
  net.input_offset = Eigen::VectorXd::Zero(3);
  net.input_scale = Eigen::VectorXd::Ones(3);
  net.output_offset = Eigen::VectorXd::Zero(2);
  net.output_scale = Eigen::VectorXd::Ones(2);
  DenseLayer hidden{Eigen::MatrixXd::Constant(4, 3, 0.5), Eigen::VectorXd::Zero(4),
                    Activation::kTanh};
  DenseLayer out{Eigen::MatrixXd::Constant(2, 4, 0.25), Eigen::VectorXd::Zero(2),
                 Activation::kIdentity};
  net.layers = {hidden, out};
  return net;
}

// ---- Activations -----------------------------------------------------------------------------

TEST(NetworkView, ActivationsAndNames) {
  EXPECT_EQ(Activate(Activation::kIdentity, -1.25), -1.25);
  EXPECT_DOUBLE_EQ(Activate(Activation::kTanh, 0.5), HandActivate(Activation::kTanh, 0.5));
  EXPECT_EQ(Activate(Activation::kLogistic, 0.0), 0.5);
  EXPECT_DOUBLE_EQ(Activate(Activation::kLogistic, 2.0), 1.0 / (1.0 + std::exp(-2.0)));
  EXPECT_EQ(Activate(Activation::kRelu, -3.0), 0.0);
  EXPECT_EQ(Activate(Activation::kRelu, 3.0), 3.0);
  EXPECT_STREQ(ActivationName(Activation::kIdentity), "identity");
  EXPECT_STREQ(ActivationName(Activation::kTanh), "tanh");
  EXPECT_STREQ(ActivationName(Activation::kLogistic), "logistic");
  EXPECT_STREQ(ActivationName(Activation::kRelu), "relu");
}

// Tanh against the long-double tanhl, a separate implementation with 11 more bits: within 5e-16
// relative (absolute below 1e-300, where both are x) over a dense sweep of every range the
// branch-free form treats alike, from subnormals to beyond the clamp at |x| = 20.
TEST(NetworkView, TanhIsWithin5e16OfLongDouble) {
  std::vector<double> xs = {
      0.0,  1e-310, 1e-300, 1e-20, 1e-9, 0.34657359027997264, 0.34657359027997270, 19.9,
      20.0, 20.1,   25.0,   1e6,   1e300};
  for (int k = 0; k <= 400000; ++k) xs.push_back(-25.0 + 50.0 * k / 400000.0);
  for (int e = -40; e <= 5; ++e) {
    for (int m = 1; m < 100; ++m) xs.push_back(std::ldexp(1.0 + m / 100.0, e));
  }
  double worst = 0.0;
  for (const double x0 : xs) {
    for (const double x : {x0, -x0}) {
      const long double want = tanhl(static_cast<long double>(x));
      const long double err = std::fabs(static_cast<long double>(Tanh(x)) - want);
      const double rel =
          static_cast<double>(std::fabs(want) > 1e-300L ? err / std::fabs(want) : err);
      worst = std::max(worst, rel);
      ASSERT_LE(rel, 5e-16) << "x = " << x;
    }
  }
  char worst_text[32];
  std::snprintf(worst_text, sizeof worst_text, "%.3g", worst);
  RecordProperty("worst_relative_error", worst_text);
  EXPECT_EQ(Tanh(std::numeric_limits<double>::infinity()), 1.0);
  EXPECT_EQ(Tanh(-std::numeric_limits<double>::infinity()), -1.0);
  EXPECT_TRUE(std::isnan(Tanh(std::numeric_limits<double>::quiet_NaN())));
  EXPECT_TRUE(std::signbit(Tanh(-0.0)));
}

// ActivateAll runs tanh in vectors of 8, 4 and 2 and then one at a time (the widths the CPU
// offers); every length from 0 to 40, so every tail is taken, gives Activate's bits exactly.
TEST(NetworkView, ActivateAllGivesActivatesBitsForEveryLength) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-6.0, 6.0);
  for (const Activation activation : kActivations) {
    for (int n = 0; n <= 40; ++n) {
      std::vector<double> x(static_cast<std::size_t>(n) + 1);
      for (double& v : x) v = u(rng);
      std::vector<double> a = x;
      const double sentinel = a.back();
      ActivateAll(activation, a.data(), n);  // not the last element
      for (int i = 0; i < n; ++i) {
        const auto k = static_cast<std::size_t>(i);
        ASSERT_EQ(a[k], Activate(activation, x[k]))
            << ActivationName(activation) << " n = " << n << " i = " << i;
      }
      EXPECT_EQ(a.back(), sentinel) << "ActivateAll wrote past n = " << n;
    }
  }
}

// ---- Evaluate --------------------------------------------------------------------------------

TEST(NetworkView, EvaluateMatchesHandWrittenLoop) {
  NetFactory factory(20240611);
  for (int n = 0; n < 200; ++n) {
    const NetworkView net = factory.Make(factory.Int(2, 3), factory.AnyActivation());
    ASSERT_NO_THROW(net.Check());
    for (int k = 0; k < 5; ++k) {
      const std::vector<double> x = factory.Input(net.input_size());
      SCOPED_TRACE("net " + std::to_string(n) + " input " + std::to_string(k));
      ExpectClose(net.Evaluate(ToEigen(x)), HandEvaluate(net, x));
    }
  }
}

TEST(NetworkView, EvaluateOfHandComputedNet) {
  // y = 2 * (1 * tanh(0.5 * ((x - 1) * 4)) + 0.25) + 3 for a 1 -> 1 -> 1 net.
  NetworkView net;
  net.inputs = {"x"};
  net.outputs = {"y"};
  net.input_offset = Eigen::VectorXd::Constant(1, 1.0);
  net.input_scale = Eigen::VectorXd::Constant(1, 4.0);
  net.layers = {
      DenseLayer{Eigen::MatrixXd::Constant(1, 1, 0.5), Eigen::VectorXd::Zero(1), Activation::kTanh},
      DenseLayer{Eigen::MatrixXd::Constant(1, 1, 1.0), Eigen::VectorXd::Constant(1, 0.25),
                 Activation::kIdentity}};
  net.output_offset = Eigen::VectorXd::Constant(1, 3.0);
  net.output_scale = Eigen::VectorXd::Constant(1, 2.0);
  const Eigen::VectorXd y = net.Evaluate(Eigen::VectorXd::Constant(1, 1.5));
  ASSERT_EQ(y.size(), 1);
  EXPECT_DOUBLE_EQ(y[0], 2.0 * (std::tanh(1.0) + 0.25) + 3.0);
}

// ---- Folded ----------------------------------------------------------------------------------

TEST(NetworkView, FoldedMatchesOneLayerNet) {
  NetFactory factory(31);
  for (int n = 0; n < 100; ++n) {
    const NetworkView net = factory.Make(1, Activation::kIdentity);
    const NetworkView folded = net.Folded();
    ASSERT_EQ(folded.layers.size(), 1u);
    for (int k = 0; k < 5; ++k) {
      const std::vector<double> x = factory.Input(net.input_size());
      SCOPED_TRACE("net " + std::to_string(n));
      ExpectClose(folded.Evaluate(ToEigen(x)), HandEvaluate(net, x));
    }
  }
}

TEST(NetworkView, FoldedMatchesMultiLayerNet) {
  NetFactory factory(32);
  for (int n = 0; n < 200; ++n) {
    const NetworkView net = factory.Make(factory.Int(2, 3), Activation::kIdentity);
    const NetworkView folded = net.Folded();
    for (int k = 0; k < 5; ++k) {
      const std::vector<double> x = factory.Input(net.input_size());
      SCOPED_TRACE("net " + std::to_string(n));
      ExpectClose(folded.Evaluate(ToEigen(x)), HandEvaluate(net, x));
    }
  }
}

TEST(NetworkView, FoldedHasIdentityScaling) {
  NetFactory factory(33);
  for (int layers = 1; layers <= 3; ++layers) {
    const NetworkView net = factory.Make(layers, Activation::kIdentity);
    const NetworkView folded = net.Folded();
    EXPECT_NO_THROW(folded.Check());
    EXPECT_EQ(folded.inputs, net.inputs);
    EXPECT_EQ(folded.outputs, net.outputs);
    EXPECT_EQ(folded.input_offset, Eigen::VectorXd::Zero(net.input_size()));
    EXPECT_EQ(folded.input_scale, Eigen::VectorXd::Ones(net.input_size()));
    EXPECT_EQ(folded.output_offset, Eigen::VectorXd::Zero(net.output_size()));
    EXPECT_EQ(folded.output_scale, Eigen::VectorXd::Ones(net.output_size()));
    ASSERT_EQ(folded.layers.size(), net.layers.size());
    for (std::size_t l = 0; l < net.layers.size(); ++l) {
      EXPECT_EQ(folded.layers[l].weights.rows(), net.layers[l].weights.rows());
      EXPECT_EQ(folded.layers[l].weights.cols(), net.layers[l].weights.cols());
      EXPECT_EQ(folded.layers[l].activation, net.layers[l].activation);
    }
    // Middle layers are untouched.
    for (std::size_t l = 1; l + 1 < net.layers.size(); ++l) {
      EXPECT_EQ(folded.layers[l].weights, net.layers[l].weights);
      EXPECT_EQ(folded.layers[l].bias, net.layers[l].bias);
    }
  }
}

TEST(NetworkView, FoldedRefusesNonLinearLastLayer) {
  NetFactory factory(34);
  for (const Activation last : {Activation::kTanh, Activation::kLogistic, Activation::kRelu}) {
    SCOPED_TRACE(ActivationName(last));
    const NetworkView net = factory.Make(2, last);
    try {
      (void)net.Folded();
      ADD_FAILURE() << "expected an fdi::Error";
    } catch (const Error& e) {
      EXPECT_THAT(e.what(), HasSubstr("linear output layer"));
    }
  }
}

TEST(NetworkView, FoldedChecksTheNetFirst) {
  NetworkView net = SmallNet();
  net.layers[1].weights(0, 0) = std::numeric_limits<double>::infinity();
  EXPECT_THROW((void)net.Folded(), Error);
}

// ---- Check -----------------------------------------------------------------------------------

TEST(NetworkView, CheckAcceptsValidNet) {
  EXPECT_NO_THROW(SmallNet().Check());
}

TEST(NetworkView, CheckRejectsNoLayers) {
  NetworkView net = SmallNet();
  net.layers.clear();
  EXPECT_THAT(ErrorOf(net), HasSubstr("no layers"));
}

TEST(NetworkView, CheckRejectsLayerWidthNotMatchingPreviousStage) {
  NetworkView net = SmallNet();
  net.layers[1].weights = Eigen::MatrixXd::Ones(2, 3);
  const std::string m = ErrorOf(net);
  EXPECT_THAT(m, HasSubstr("layer 2"));
  EXPECT_THAT(m, HasSubstr("takes 3 inputs"));
  EXPECT_THAT(m, HasSubstr("gives 4"));
}

TEST(NetworkView, CheckRejectsFirstLayerWidthNotMatchingInputs) {
  NetworkView net = SmallNet();
  net.layers[0].weights = Eigen::MatrixXd::Ones(4, 2);
  const std::string m = ErrorOf(net);
  EXPECT_THAT(m, HasSubstr("layer 1"));
  EXPECT_THAT(m, HasSubstr("takes 2 inputs"));
  EXPECT_THAT(m, HasSubstr("gives 3"));
}

TEST(NetworkView, CheckRejectsLastWidthNotMatchingOutputs) {
  NetworkView net = SmallNet();
  net.outputs = {"y", "z", "w"};
  net.output_offset = Eigen::VectorXd::Zero(3);
  net.output_scale = Eigen::VectorXd::Ones(3);
  EXPECT_THAT(ErrorOf(net), HasSubstr("output count"));
}

TEST(NetworkView, CheckRejectsBiasOfWrongSize) {
  NetworkView net = SmallNet();
  net.layers[0].bias = Eigen::VectorXd::Zero(3);
  EXPECT_THAT(ErrorOf(net), HasSubstr("layer 1 has a bias of the wrong size"));
}

TEST(NetworkView, CheckRejectsNonFiniteWeight) {
  NetworkView net = SmallNet();
  net.layers[1].weights(1, 2) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THAT(ErrorOf(net), HasSubstr("layer 2 has a non-finite value"));
}

TEST(NetworkView, CheckRejectsNonFiniteBias) {
  NetworkView net = SmallNet();
  net.layers[0].bias[3] = -std::numeric_limits<double>::infinity();
  EXPECT_THAT(ErrorOf(net), HasSubstr("layer 1 has a non-finite value"));
}

TEST(NetworkView, CheckRejectsNonFiniteScaling) {
  NetworkView net = SmallNet();
  net.input_scale[1] = std::numeric_limits<double>::infinity();
  EXPECT_THAT(ErrorOf(net), HasSubstr("scaling has a non-finite value"));
  net = SmallNet();
  net.output_offset[0] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THAT(ErrorOf(net), HasSubstr("scaling has a non-finite value"));
}

TEST(NetworkView, CheckRejectsInputNameCountMismatch) {
  NetworkView net = SmallNet();
  net.inputs = {"a", "b"};
  EXPECT_THAT(ErrorOf(net), HasSubstr("names 2 inputs but scales 3"));
}

TEST(NetworkView, CheckRejectsOutputNameCountMismatch) {
  NetworkView net = SmallNet();
  net.outputs = {"y"};
  EXPECT_THAT(ErrorOf(net), HasSubstr("names 1 outputs but scales 2"));
}

TEST(NetworkView, CheckRejectsOffsetAndScaleOfDifferentSizes) {
  NetworkView net = SmallNet();
  net.input_scale = Eigen::VectorXd::Ones(2);
  EXPECT_THAT(ErrorOf(net), HasSubstr("input offset and scale differ in size"));
  net = SmallNet();
  net.output_scale = Eigen::VectorXd::Ones(3);
  EXPECT_THAT(ErrorOf(net), HasSubstr("output offset and scale differ in size"));
}

// ---- ChannelRef ------------------------------------------------------------------------------

std::string ChannelErrorOf(const std::string& text, const std::string& context) {
  try {
    ChannelRef::Parse(text, context);
  } catch (const ConfigError& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected a ConfigError for '" << text << "'";
  return "";
}

TEST(ChannelRef, ParsePlainNameHasDelayZero) {
  EXPECT_EQ(ChannelRef::Parse("U_m", "ctx"), (ChannelRef{"U_m", 0}));
  EXPECT_EQ(ChannelRef::Parse("  theta.m-2 ", "ctx"), (ChannelRef{"theta.m-2", 0}));
}

TEST(ChannelRef, ParseDelayedTap) {
  EXPECT_EQ(ChannelRef::Parse("U_m[-25]", "ctx"), (ChannelRef{"U_m", 25}));
  EXPECT_EQ(ChannelRef::Parse("Y[-1]", "ctx"), (ChannelRef{"Y", 1}));
  EXPECT_EQ(ChannelRef::Parse("Y[-1000000]", "ctx"), (ChannelRef{"Y", 1000000}));
}

TEST(ChannelRef, ParseZeroDelayIsCurrentValue) {
  EXPECT_EQ(ChannelRef::Parse("U_m[0]", "ctx"), (ChannelRef{"U_m", 0}));
  EXPECT_EQ(ChannelRef::Parse("U_m[-0]", "ctx"), (ChannelRef{"U_m", 0}));
}

TEST(ChannelRef, ParseFutureDelayIsError) {
  const std::string m = ChannelErrorOf("U_m[5]", "[model.speed] inputs");
  EXPECT_THAT(m, HasSubstr("[model.speed] inputs"));
  EXPECT_THAT(m, HasSubstr("'U_m[5]'"));
  EXPECT_THAT(m, HasSubstr("future"));
}

TEST(ChannelRef, ParseNonIntegerDelayIsError) {
  const std::string m = ChannelErrorOf("U_m[-x]", "chain.ini:4");
  EXPECT_THAT(m, HasSubstr("chain.ini:4"));
  EXPECT_THAT(m, HasSubstr("'U_m[-x]'"));
  EXPECT_THAT(m, HasSubstr("not an integer"));
  EXPECT_THAT(ChannelErrorOf("U_m[]", "c"), HasSubstr("not an integer"));
  EXPECT_THAT(ChannelErrorOf("U_m[-2.5]", "c"), HasSubstr("not an integer"));
}

TEST(ChannelRef, ParseMissingClosingBracketIsError) {
  const std::string m = ChannelErrorOf("U_m[-3", "[test.a] residual");
  EXPECT_THAT(m, HasSubstr("[test.a] residual"));
  EXPECT_THAT(m, HasSubstr("'U_m[-3'"));
  EXPECT_THAT(m, HasSubstr("closing ']'"));
}

TEST(ChannelRef, ParseBadNameIsError) {
  const std::string m = ChannelErrorOf("bad name!", "[model.a] outputs");
  EXPECT_THAT(m, HasSubstr("[model.a] outputs"));
  EXPECT_THAT(m, HasSubstr("'bad name!'"));
  EXPECT_THAT(m, HasSubstr("not a valid channel name"));
  EXPECT_THAT(ChannelErrorOf("", "c"), HasSubstr("not a valid channel name"));
  EXPECT_THAT(ChannelErrorOf("[-3]", "c"), HasSubstr("not a valid channel name"));
  EXPECT_THAT(ChannelErrorOf("a b[-3]", "c"), HasSubstr("not a valid channel name"));
}

TEST(ChannelRef, ParseDelayOverOneMillionIsError) {
  EXPECT_THAT(ChannelErrorOf("U_m[-1000001]", "c"), HasSubstr("over one million"));
  EXPECT_THAT(ChannelErrorOf("U_m[-99999999999999999999]", "c"), HasSubstr("not an integer"));
}

TEST(ChannelRef, ParseRejectsPlusMinusDelay) {
  ChannelRef parsed;
  try {
    parsed = ChannelRef::Parse("U_m[+-4]", "c");
  } catch (const ConfigError&) {
    SUCCEED();
    return;
  }
  ADD_FAILURE() << "'U_m[+-4]' parsed as delay " << parsed.delay;
}

TEST(ChannelRef, ToStringWritesNameAndDelay) {
  EXPECT_EQ((ChannelRef{"U_m", 0}).ToString(), "U_m");
  EXPECT_EQ((ChannelRef{"U_m", 25}).ToString(), "U_m[-25]");
}

TEST(ChannelRef, ToStringRoundTripsThroughParse) {
  std::mt19937 rng(4242);
  const std::string alphabet = "abcXYZ019_.-";
  std::uniform_int_distribution<std::size_t> letter(0, alphabet.size() - 1);
  std::uniform_int_distribution<int> length(1, 8);
  std::uniform_int_distribution<int> delay(0, 1000000);
  for (int i = 0; i < 1000; ++i) {
    ChannelRef ref;
    const int n = length(rng);
    for (int k = 0; k < n; ++k) ref.name += alphabet[letter(rng)];
    ref.delay = (i % 4 == 0) ? 0 : delay(rng);
    SCOPED_TRACE(ref.ToString());
    EXPECT_EQ(ChannelRef::Parse(ref.ToString(), "round trip"), ref);
  }
}

TEST(ChannelRef, KindNames) {
  EXPECT_STREQ(ChannelKindName(ChannelKind::kMeasured), "measured");
  EXPECT_STREQ(ChannelKindName(ChannelKind::kReference), "reference");
  EXPECT_STREQ(ChannelKindName(ChannelKind::kTruth), "truth");
  EXPECT_STREQ(ChannelKindName(ChannelKind::kFaultFlag), "fault flag");
  EXPECT_STREQ(ChannelKindName(ChannelKind::kDerived), "derived");
}

}  // namespace
}  // namespace fdi
