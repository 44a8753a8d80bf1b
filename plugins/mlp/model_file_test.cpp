// Tests of the mlp model file: the JSON round trip keeps every bit, FromJson reads a hand-written
// file and names the key of each fault it finds, and the NNSYSID import reproduces a forward pass
// written here from the W1/W2 text matrices, with and without scale files.

#include "model_file.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <bit>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "fdi/error.hpp"
#include "fdi_test_support.hpp"

namespace fdi::mlp {
namespace {

using ::fdi::test::ErrorOf;
using ::fdi::test::TempDir;
using ::fdi::test::WriteText;
using ::testing::HasSubstr;
using ::testing::StartsWith;

const std::string kWhere = "model file 'm.json' of [model.y]";

std::uint64_t Bits(double x) {
  return std::bit_cast<std::uint64_t>(x);
}

// Every entry of a and b has the same bits.
void ExpectSameBits(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, const std::string& what) {
  ASSERT_EQ(a.rows(), b.rows()) << what;
  ASSERT_EQ(a.cols(), b.cols()) << what;
  for (Eigen::Index r = 0; r < a.rows(); ++r) {
    for (Eigen::Index c = 0; c < a.cols(); ++c) {
      EXPECT_EQ(Bits(a(r, c)), Bits(b(r, c)))
          << what << "(" << r << ", " << c << ") is " << a(r, c) << " and " << b(r, c);
    }
  }
}

// A value of any magnitude, with all 52 bits of the mantissa in use.
double Awkward(std::mt19937_64& rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_int_distribution<int> exponent(-300, 300);
  return std::ldexp(normal(rng), exponent(rng));
}

Eigen::VectorXd AwkwardVector(Eigen::Index size, std::mt19937_64& rng) {
  Eigen::VectorXd v(size);
  for (Eigen::Index i = 0; i < size; ++i) v[i] = Awkward(rng);
  return v;
}

// A valid model file: inputs a, b[-2], c; a tanh layer of 2 neurons and a linear output y.
nlohmann::json ValidJson() {
  return {{"format", "fdi.mlp"},
          {"version", 1},
          {"inputs", {"a", "b[-2]", "c"}},
          {"delays", {0, 2, 0}},
          {"targets", {"y"}},
          {"outputs", {"y_hat"}},
          {"input_offset", {1.0, 2.0, 3.0}},
          {"input_scale", {0.5, 0.25, 2.0}},
          {"layers",
           {{{"activation", "tanh"},
             {"weights", {{0.1, 0.2, 0.3}, {-0.4, 0.5, -0.6}}},
             {"bias", {0.7, -0.8}}},
            {{"activation", "identity"}, {"weights", {{1.5, -2.5}}}, {"bias", {0.25}}}}},
          {"output_offset", {10.0}},
          {"output_scale", {3.0}},
          {"training", {{"epochs", 7}}}};
}

// The message FromJson throws for ValidJson() with `edit` applied.
std::string FromJsonError(const std::function<void(nlohmann::json&)>& edit) {
  nlohmann::json j = ValidJson();
  edit(j);
  const std::string text = j.dump();
  return ErrorOf([&] { FromJson(text, kWhere); });
}

// The raw output of model file f for raw input x, applying its fields as model_file.hpp states:
// z0 = (x - input_offset) .* input_scale, y = network(z0) .* output_scale + output_offset.
Eigen::VectorXd Apply(const ModelFile& f, const Eigen::VectorXd& x) {
  const Eigen::VectorXd z0 = (x - f.input_offset).cwiseProduct(f.input_scale);
  Eigen::VectorXd out(f.network.output_size());
  f.network.Predict(z0.data(), out.data());
  return out.cwiseProduct(f.output_scale) + f.output_offset;
}

// --- JSON ------------------------------------------------------------------------------------

TEST(ModelFile, RoundTripKeepsEveryWeightBitIdentical) {
  std::mt19937_64 rng(11);
  ModelFile f;
  f.inputs = {{"theta_m", 0}, {"Y_m", 0}, {"U_m", 25}};
  f.targets = {"U_m", "n_m"};
  f.outputs = {"U_hat", "n_hat"};
  f.network = Network(3, {4, 3}, 2, Activation::kTanh);
  Eigen::VectorXd theta = AwkwardVector(f.network.parameter_count(), rng);
  // The extremes of the double format too: the smallest subnormal, the largest finite, -0, 1/3.
  theta[0] = std::numeric_limits<double>::denorm_min();
  theta[1] = std::numeric_limits<double>::max();
  theta[2] = -0.0;
  theta[3] = 1.0 / 3.0;
  theta[4] = -std::numeric_limits<double>::min();
  f.network.SetParameters(theta);
  f.input_offset = AwkwardVector(3, rng);
  f.input_scale = AwkwardVector(3, rng);
  f.output_offset = AwkwardVector(2, rng);
  f.output_scale = AwkwardVector(2, rng);
  f.training = {{"stop_reason", "reached the maximum of epochs"}, {"epochs", 12}};

  const ModelFile g = FromJson(ToJson(f).dump(1), kWhere);

  EXPECT_EQ(g.inputs, f.inputs);
  EXPECT_EQ(g.targets, f.targets);
  EXPECT_EQ(g.outputs, f.outputs);
  ASSERT_EQ(g.network.layers().size(), 3u);
  for (std::size_t l = 0; l < 3; ++l) {
    const std::string layer = "layer " + std::to_string(l) + " ";
    ExpectSameBits(g.network.layers()[l].weights, f.network.layers()[l].weights, layer + "W");
    ExpectSameBits(g.network.layers()[l].bias, f.network.layers()[l].bias, layer + "b");
    EXPECT_EQ(g.network.layers()[l].activation, f.network.layers()[l].activation);
  }
  ExpectSameBits(g.input_offset, f.input_offset, "input_offset");
  ExpectSameBits(g.input_scale, f.input_scale, "input_scale");
  ExpectSameBits(g.output_offset, f.output_offset, "output_offset");
  ExpectSameBits(g.output_scale, f.output_scale, "output_scale");
  EXPECT_EQ(g.training, f.training);
}

TEST(ModelFile, ToJsonWritesFormatVersionAndDelays) {
  ModelFile f;
  f.inputs = {{"a", 0}, {"b", 2}, {"a", 25}};
  f.targets = {"y"};
  f.outputs = {"y_hat"};
  f.network = Network(3, {2}, 1, Activation::kLogistic);
  f.input_offset = Eigen::VectorXd::Zero(3);
  f.input_scale = Eigen::VectorXd::Ones(3);
  f.output_offset = Eigen::VectorXd::Zero(1);
  f.output_scale = Eigen::VectorXd::Ones(1);
  const nlohmann::json j = ToJson(f);
  EXPECT_EQ(j.at("format"), "fdi.mlp");
  EXPECT_EQ(j.at("version"), 1);
  EXPECT_EQ(j.at("inputs"), (nlohmann::json{"a", "b[-2]", "a[-25]"}));
  EXPECT_EQ(j.at("delays"), (nlohmann::json{0, 2, 25}));
  ASSERT_EQ(j.at("layers").size(), 2u);
  EXPECT_EQ(j.at("layers")[0].at("activation"), "logistic");
  EXPECT_EQ(j.at("layers")[1].at("activation"), "identity");
  EXPECT_EQ(j.at("layers")[0].at("weights").size(), 2u);     // one row per neuron
  EXPECT_EQ(j.at("layers")[0].at("weights")[0].size(), 3u);  // one weight per input
}

TEST(ModelFile, ReadsAHandWrittenFile) {
  const ModelFile f = FromJson(ValidJson().dump(), kWhere);
  ASSERT_EQ(f.inputs.size(), 3u);
  EXPECT_EQ(f.inputs[0], (ChannelRef{"a", 0}));
  EXPECT_EQ(f.inputs[1], (ChannelRef{"b", 2}));
  EXPECT_EQ(f.inputs[2], (ChannelRef{"c", 0}));
  EXPECT_EQ(f.targets, (std::vector<std::string>{"y"}));
  EXPECT_EQ(f.outputs, (std::vector<std::string>{"y_hat"}));
  EXPECT_EQ(f.training, (nlohmann::json{{"epochs", 7}}));
  // x = (2, -1, 4): z0 = (0.5, -0.75, 2); the hidden sums are 1.2 and -2.575.
  const double out = 1.5 * std::tanh(1.2) - 2.5 * std::tanh(-2.575) + 0.25;
  const Eigen::VectorXd y = Apply(f, Eigen::Vector3d(2.0, -1.0, 4.0));
  ASSERT_EQ(y.size(), 1);
  EXPECT_NEAR(y[0], 3.0 * out + 10.0, 1e-12);
}

TEST(ModelFile, TrainingIsOptional) {
  nlohmann::json j = ValidJson();
  j.erase("training");
  const ModelFile f = FromJson(j.dump(), kWhere);
  EXPECT_EQ(f.training, nlohmann::json::object());
}

TEST(ModelFile, NotJsonIsAnError) {
  const std::string message = ErrorOf([] { FromJson("{\"format\": \"fdi.mlp\",", kWhere); });
  EXPECT_THAT(message, StartsWith(kWhere + " is not valid JSON: "));
}

TEST(ModelFile, JsonNestedTooDeepIsAnError) {
  // nlohmann::json copies and writes values recursively: this deep, the stack would overflow.
  const std::string deep = std::string(100000, '[') + std::string(100000, ']');
  nlohmann::json valid = ValidJson();
  valid.erase("training");
  std::string text = valid.dump();
  text.insert(text.size() - 1, ", \"training\": " + deep);
  EXPECT_EQ(ErrorOf([&] { FromJson(text, kWhere); }),
            kWhere + " is not valid JSON: it nests deeper than 64 levels.");
  EXPECT_THAT(ErrorOf([&] { FromJson("{\"format\": " + deep + "}", kWhere); }),
              HasSubstr("nests deeper than 64 levels"));
  // The training record may nest as deep as that.
  std::string nested = valid.dump();
  nested.insert(nested.size() - 1,
                ", \"training\": " + std::string(60, '[') + std::string(60, ']'));
  EXPECT_NO_THROW(FromJson(nested, kWhere));
}

TEST(ModelFile, NotAnObjectIsAnError) {
  const std::string message = ErrorOf([] { FromJson("[1, 2, 3]", kWhere); });
  EXPECT_EQ(message, kWhere + " is not a JSON object.");
}

TEST(ModelFile, WrongFormatNameIsAnError) {
  const std::string message = FromJsonError([](auto& j) { j["format"] = "fdi.linear"; });
  EXPECT_THAT(message, HasSubstr(kWhere + " has format \"fdi.linear\", expected \"fdi.mlp\""));
}

TEST(ModelFile, WrongVersionIsAnError) {
  const std::string message = FromJsonError([](auto& j) { j["version"] = 2; });
  EXPECT_THAT(message, HasSubstr(kWhere + " has format version 2, this plugin reads version 1."));
}

TEST(ModelFile, MissingLayersIsAnError) {
  const std::string message = FromJsonError([](auto& j) { j.erase("layers"); });
  EXPECT_EQ(message, kWhere + " has no 'layers'.");
}

TEST(ModelFile, MissingBiasOfALayerIsAnError) {
  const std::string message = FromJsonError([](auto& j) { j["layers"][1].erase("bias"); });
  EXPECT_EQ(message, kWhere + " layers[1] has no 'bias'.");
}

TEST(ModelFile, InputsThatAreNotStringsAreAnError) {
  const std::string message = FromJsonError([](auto& j) { j["inputs"][0] = 1; });
  EXPECT_EQ(message, kWhere + ": 'inputs' holds 1, not a name.");
}

TEST(ModelFile, InputThatIsNotAChannelIsADataError) {
  nlohmann::json j = ValidJson();
  j["inputs"][1] = "b[2]";
  const std::string text = j.dump();
  try {
    FromJson(text, kWhere);
    ADD_FAILURE() << "expected a DataError";
  } catch (const DataError& e) {
    EXPECT_THAT(e.what(), HasSubstr(kWhere + " inputs: channel 'b[2]' looks into the future"));
  }
}

TEST(ModelFile, DelayDifferentFromTheInputsDelayIsAnError) {
  const std::string message = FromJsonError([](auto& j) { j["delays"][1] = 3; });
  EXPECT_EQ(message, kWhere + ": 'delays[1]' is 3 but input b[-2] has delay 2.");
}

TEST(ModelFile, DelaysOfTheWrongCountAreAnError) {
  const std::string message = FromJsonError([](auto& j) { j["delays"] = {0, 2}; });
  EXPECT_EQ(message, kWhere + ": 'delays' must list one delay per input.");
}

TEST(ModelFile, WeightThatIsAStringIsAnError) {
  const std::string message =
      FromJsonError([](auto& j) { j["layers"][0]["weights"][1][2] = "0.3"; });
  EXPECT_EQ(message, kWhere + ": 'layers[0].weights[1][2]' holds \"0.3\", not a number.");
}

TEST(ModelFile, NullWeightIsNotANumber) {
  // JSON has no NaN: nlohmann::json writes a NaN weight as null.
  const std::string message = FromJsonError(
      [](auto& j) { j["layers"][0]["weights"][0][1] = std::numeric_limits<double>::quiet_NaN(); });
  EXPECT_EQ(message, kWhere + ": 'layers[0].weights[0][1]' holds null, not a number.");
}

TEST(ModelFile, RaggedWeightRowIsAnError) {
  const std::string message = FromJsonError([](auto& j) {
    j["layers"][0]["weights"][1] = {-0.4, 0.5};
  });
  EXPECT_EQ(message, kWhere + ": 'layers[0].weights[1]' has 2 weights; the layer takes 3 inputs.");
}

TEST(ModelFile, BiasOfTheWrongSizeIsAnError) {
  const std::string message = FromJsonError([](auto& j) {
    j["layers"][0]["bias"] = {0.7, -0.8, 0.9};
  });
  EXPECT_EQ(message, kWhere + ": 'layers[0].bias' has 3 values for 2 neurons.");
}

TEST(ModelFile, InputScaleOfTheWrongSizeIsAnError) {
  const std::string message = FromJsonError([](auto& j) { j["input_scale"] = {0.5, 0.25}; });
  EXPECT_EQ(message, kWhere + ": 'input_scale' has 2 values for 3 inputs.");
}

TEST(ModelFile, OutputOffsetOfTheWrongSizeIsAnError) {
  const std::string message = FromJsonError([](auto& j) { j["output_offset"] = {1.0, 2.0}; });
  EXPECT_EQ(message, kWhere + ": 'output_offset' has 2 values for 1 targets.");
}

TEST(ModelFile, LayersThatDoNotChainAreAnError) {
  // The output layer takes 3 inputs, but the hidden layer before it has 2 neurons.
  const std::string message = FromJsonError([](auto& j) {
    j["layers"][1]["weights"] = {{1.5, -2.5, 1.0}};
  });
  EXPECT_EQ(message, kWhere + ": 'layers[1].weights[0]' has 3 weights; the layer takes 2 inputs.");
}

TEST(ModelFile, UnknownActivationIsAnError) {
  const std::string message =
      FromJsonError([](auto& j) { j["layers"][0]["activation"] = "sigmoid"; });
  EXPECT_EQ(message, kWhere +
                         ": 'layers[0].activation' is \"sigmoid\"; known: identity, tanh, "
                         "logistic, relu.");
}

TEST(ModelFile, LastLayerThatIsNotLinearIsAnError) {
  const std::string message = FromJsonError([](auto& j) { j["layers"][1]["activation"] = "tanh"; });
  EXPECT_EQ(message, kWhere + ": 'layers' must end in a linear (identity) output layer.");
}

TEST(ModelFile, NetworkOutputsNotMatchingTheTargetsAreAnError) {
  const std::string message = FromJsonError([](auto& j) {
    j["layers"][1]["weights"] = {{1.5, -2.5}, {1.0, 1.0}};
    j["layers"][1]["bias"] = {0.25, 0.5};
  });
  EXPECT_EQ(message, kWhere + ": 'layers' end in 2 outputs for 1 targets.");
}

TEST(ModelFile, OutputNamesNotMatchingTheTargetsAreAnError) {
  const std::string message = FromJsonError([](auto& j) { j["outputs"] = {"y_hat", "z_hat"}; });
  EXPECT_EQ(message, kWhere + ": 'outputs' must name one output per target.");
}

TEST(ModelFile, WhatAStrictReaderRefusesIsAnErrorNamingTheKey) {
  struct Case {
    std::function<void(nlohmann::json&)> change;
    std::string message;  // after kWhere
  };
  const Case cases[] = {
      {[](auto& j) { j["scale"] = 1; },
       ": the model file has no key 'scale'; its keys are format, version, inputs, delays, "
       "targets, outputs, input_offset, input_scale, layers, output_offset, output_scale, "
       "training."},
      {[](auto& j) { j["layers"][1]["dropout"] = 0.5; },
       ": layers[1] has no key 'dropout'; its keys are activation, weights, bias."},
      {[](auto& j) { j["format"] = std::string(1000, 'f'); },
       " has format \"" + std::string(63, 'f') +
           "..., expected \"fdi.mlp\" (a model file of "
           "the mlp plugin)."},
      {[](auto& j) { j["inputs"][0] = "a\x01"; },
       " inputs: channel 'a\\x01' is not a valid channel name (write a name such as U_m, or a "
       "delayed tap such as U_m[-25])."},
  };
  for (const Case& c : cases) {
    EXPECT_EQ(FromJsonError(c.change), kWhere + c.message);
  }
  std::string twice = ValidJson().dump();
  twice.insert(1, "\"version\": 1, ");
  EXPECT_EQ(ErrorOf([&] { FromJson(twice, kWhere); }),
            kWhere + " is not valid JSON: the key 'version' is given twice in one object.");
}

TEST(ModelFile, LayersBeyondTheNetworkLimitsAreRefusedBeforeTheyAreRead) {
  // A layer of more neurons than a layer may have.
  EXPECT_EQ(FromJsonError([](auto& j) {
              j["layers"][0]["weights"] = nlohmann::json::array_t(kMaxNeurons + 1, {1, 2, 3});
            }),
            kWhere +
                ": 'layers[0].weights' has 100001 rows (neurons), more than the 100000 a "
                "layer may have.");
  // A wide layer, then one whose rows would be allocated at that width: refused on the count.
  EXPECT_EQ(FromJsonError([](auto& j) {
              j["layers"][0]["weights"] = nlohmann::json::array_t(kMaxNeurons, {1, 2, 3});
              j["layers"][0]["bias"] = nlohmann::json::array_t(kMaxNeurons, 0);
              j["layers"][1]["weights"] =
                  nlohmann::json::array_t(kMaxNeurons, nlohmann::json::array());
            }),
            kWhere +
                ": 'layers' make a network of more than 10000000 parameters, the most the "
                "mlp plugin reads (layers[1] brings it to 10000500000).");
}

TEST(ModelFile, EmptyLayersAreAnError) {
  const std::string message = FromJsonError([](auto& j) { j["layers"] = nlohmann::json::array(); });
  EXPECT_EQ(message, kWhere + ": 'layers' must be a non-empty list.");
}

// --- NNSYSID import ----------------------------------------------------------------------------

// The NNSYSID network of these tests: 2 inputs, 3 tanh neurons, 2 linear outputs, each matrix
// with the bias in its last column.
const double kW1[3][3] = {{0.5, -1.2, 0.3}, {0.8, 0.4, -0.1}, {-0.7, 0.25, 0.6}};
const double kW2[2][4] = {{1.1, -0.6, 0.9, 0.2}, {-0.3, 0.7, 0.5, -1.0}};

// The same matrices as NNSYSID's users write them: a % comment line, commas, blanks, tabs, an
// empty line and a # comment at a line's end.
const char* const kW1Text =
    "% W1: hidden x (inputs + 1), bias last\n"
    "0.5, -1.2, 0.3\n"
    "  0.8 0.4\t-0.1\n"
    "\n"
    "-0.7,0.25 , 0.6  # the last neuron\n";
const char* const kW2Text =
    "% W2: outputs x (hidden + 1)\n"
    "1.1 -0.6 0.9 0.2\n"
    "-0.3, 0.7, 0.5, -1.0\n";

// y = W2[:, :3] tanh(W1[:, :2] z + W1[:, 2]) + W2[:, 3], written out.
std::vector<double> HandForward(double z0, double z1) {
  double hidden[3];
  for (int j = 0; j < 3; ++j) hidden[j] = std::tanh(kW1[j][0] * z0 + kW1[j][1] * z1 + kW1[j][2]);
  std::vector<double> y(2);
  for (int o = 0; o < 2; ++o) {
    y[o] = kW2[o][0] * hidden[0] + kW2[o][1] * hidden[1] + kW2[o][2] * hidden[2] + kW2[o][3];
  }
  return y;
}

struct NnsysidFiles {
  TempDir dir;
  std::filesystem::path w1 = dir / "w1.txt", w2 = dir / "w2.txt";
  std::filesystem::path in_scale = dir / "in_scale.txt", out_scale = dir / "out_scale.txt";
  NnsysidFiles(const std::string& w1_text = kW1Text, const std::string& w2_text = kW2Text) {
    WriteText(w1, w1_text);
    WriteText(w2, w2_text);
  }
  ModelFile Read(bool scaled = false) const {
    return ReadNnsysid(w1, w2, scaled ? in_scale : std::filesystem::path(),
                       scaled ? out_scale : std::filesystem::path(), 2, 2);
  }
  std::string Message(bool scaled = false) const {
    return ErrorOf([&] { Read(scaled); });
  }
};

TEST(ModelFileNnsysid, NetworkIsTheHandForwardPass) {
  const NnsysidFiles files;
  const ModelFile f = files.Read();
  ASSERT_EQ(f.network.layers().size(), 2u);
  EXPECT_EQ(f.network.layers()[0].activation, Activation::kTanh);
  EXPECT_EQ(f.network.layers()[1].activation, Activation::kIdentity);
  std::mt19937_64 rng(12);
  std::normal_distribution<double> normal(0.0, 2.0);
  for (int k = 0; k < 200; ++k) {
    const double x[2] = {normal(rng), normal(rng)};
    double y[2];
    f.network.Predict(x, y);
    const std::vector<double> expected = HandForward(x[0], x[1]);
    EXPECT_NEAR(y[0], expected[0], 1e-14);
    EXPECT_NEAR(y[1], expected[1], 1e-14);
  }
}

TEST(ModelFileNnsysid, WithoutScaleFilesTheNetworkWorksOnRawValues) {
  const NnsysidFiles files;
  const ModelFile f = files.Read();
  EXPECT_EQ(f.input_offset, Eigen::VectorXd::Zero(2));
  EXPECT_EQ(f.input_scale, Eigen::VectorXd::Ones(2));
  EXPECT_EQ(f.output_offset, Eigen::VectorXd::Zero(2));
  EXPECT_EQ(f.output_scale, Eigen::VectorXd::Ones(2));
}

TEST(ModelFileNnsysid, ScaleFilesMapRawValues) {
  // Rows: mean, standard deviation. z = (x - mean) / std, y = out * std + mean.
  const NnsysidFiles files;
  WriteText(files.in_scale, "% input means and standard deviations\n3.0 2.0\n-1.0, 0.5\n");
  WriteText(files.out_scale, "10.0 4.0\n-2.0 0.25\n");
  const ModelFile f = files.Read(true);
  std::mt19937_64 rng(13);
  std::normal_distribution<double> normal(0.0, 3.0);
  for (int k = 0; k < 200; ++k) {
    const Eigen::Vector2d x(normal(rng), normal(rng));
    const std::vector<double> out = HandForward((x[0] - 3.0) / 2.0, (x[1] + 1.0) / 0.5);
    const Eigen::VectorXd y = Apply(f, x);
    ASSERT_EQ(y.size(), 2);
    EXPECT_NEAR(y[0], out[0] * 4.0 + 10.0, 1e-13);
    EXPECT_NEAR(y[1], out[1] * 0.25 - 2.0, 1e-13);
  }
}

TEST(ModelFileNnsysid, NonNumberNamesTheFileAndLine) {
  const NnsysidFiles files("0.5 -1.2 0.3\n% a comment\n0.8 abc -0.1\n");
  EXPECT_EQ(files.Message(),
            "nnsysid_w1 '" + files.w1.string() + "' line 3: 'abc' is not a finite number.");
}

TEST(ModelFileNnsysid, NonFiniteNumberIsAnError) {
  const NnsysidFiles files(kW1Text, "1.1 -0.6 0.9 0.2\n-0.3 inf 0.5 -1.0\n");
  EXPECT_EQ(files.Message(),
            "nnsysid_w2 '" + files.w2.string() + "' line 2: 'inf' is not a finite number.");
}

TEST(ModelFileNnsysid, RaggedRowsAreAnError) {
  const NnsysidFiles files("% W1\n0.5 -1.2 0.3\n\n0.8 0.4\n-0.7 0.25 0.6\n");
  EXPECT_EQ(files.Message(),
            "nnsysid_w1 '" + files.w1.string() + "' line 4: 2 values, but line 2 has 3.");
}

TEST(ModelFileNnsysid, EmptyMatrixIsAnError) {
  const NnsysidFiles files("% nothing but a comment\n\n");
  EXPECT_EQ(files.Message(), "nnsysid_w1 '" + files.w1.string() + "' holds no numbers.");
}

TEST(ModelFileNnsysid, MissingFileIsAnError) {
  const NnsysidFiles files;
  std::filesystem::remove(files.w2);
  EXPECT_THAT(files.Message(), HasSubstr("Cannot open '" + files.w2.string() + "'"));
}

TEST(ModelFileNnsysid, WrongW1ColumnCountIsAnError) {
  const NnsysidFiles files("0.5 -1.2 0.3 1\n0.8 0.4 -0.1 1\n-0.7 0.25 0.6 1\n");
  EXPECT_EQ(files.Message(),
            "nnsysid_w1 '" + files.w1.string() + "' has 4 columns; 2 inputs and the bias make 3.");
}

TEST(ModelFileNnsysid, WrongW2ColumnCountIsAnError) {
  const NnsysidFiles files(kW1Text, "1.1 -0.6 0.9\n-0.3 0.7 0.5\n");
  EXPECT_EQ(files.Message(), "nnsysid_w2 '" + files.w2.string() +
                                 "' is 2 x 3; 2 outputs of 3 hidden neurons and the bias make "
                                 "2 x 4.");
}

TEST(ModelFileNnsysid, WrongW2RowCountIsAnError) {
  const NnsysidFiles files(kW1Text, "1.1 -0.6 0.9 0.2\n");
  EXPECT_EQ(files.Message(), "nnsysid_w2 '" + files.w2.string() +
                                 "' is 1 x 4; 2 outputs of 3 hidden neurons and the bias make "
                                 "2 x 4.");
}

TEST(ModelFileNnsysid, MoreHiddenNeuronsThanALayerMayHaveAreAnError) {
  TempDir dir;
  std::string w1;
  for (int i = 0; i <= kMaxNeurons; ++i) w1 += "0 0\n";
  std::string w2;
  for (int i = 0; i <= kMaxNeurons + 1; ++i) w2 += "0 ";
  WriteText(dir / "w1.txt", w1);
  WriteText(dir / "w2.txt", w2 + "\n");
  EXPECT_EQ(ErrorOf([&] { ReadNnsysid(dir / "w1.txt", dir / "w2.txt", "", "", 1, 1); }),
            "nnsysid_w1 '" + (dir / "w1.txt").string() +
                "' has 100001 hidden neurons; a layer has at most 100000 and a network at most "
                "10000000 parameters.");
}

TEST(ModelFileNnsysid, ScaleFileWithZeroStandardDeviationIsAnError) {
  const NnsysidFiles files;
  WriteText(files.in_scale, "3.0 2.0\n-1.0 0\n");
  WriteText(files.out_scale, "10.0 4.0\n-2.0 0.25\n");
  EXPECT_EQ(files.Message(true), "nnsysid_input_scale '" + files.in_scale.string() +
                                     "' row 2: the standard deviation 0 is not positive.");
}

TEST(ModelFileNnsysid, ScaleFileWithNegativeStandardDeviationIsAnError) {
  const NnsysidFiles files;
  WriteText(files.in_scale, "3.0 2.0\n-1.0 0.5\n");
  WriteText(files.out_scale, "10.0 -4.5\n-2.0 0.25\n");
  EXPECT_EQ(files.Message(true), "nnsysid_output_scale '" + files.out_scale.string() +
                                     "' row 1: the standard deviation -4.5 is not positive.");
}

TEST(ModelFileNnsysid, ScaleFileOfTheWrongShapeIsAnError) {
  const NnsysidFiles files;
  WriteText(files.in_scale, "3.0 2.0\n-1.0 0.5\n7.0 1.0\n");
  WriteText(files.out_scale, "10.0 4.0\n-2.0 0.25\n");
  EXPECT_EQ(files.Message(true), "nnsysid_input_scale '" + files.in_scale.string() +
                                     "' is 3 x 2; expected 2 x 2 (one row per signal: mean, "
                                     "standard deviation).");
}

}  // namespace
}  // namespace fdi::mlp
