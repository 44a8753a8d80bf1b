// Tests of the linear model: the least-squares fit against closed forms, its channels, the model
// file round trip and every error Load reports.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <limits>
#include <random>
#include <span>
#include <string>
#include <vector>

#include "fdi/error.hpp"
#include "fdi/network_view.hpp"
#include "fdi/stage.hpp"
#include "fdi_test_support.hpp"

namespace fdi {
namespace {

using ::fdi::test::ErrorOf;
using ::fdi::test::MakeStage;
using ::fdi::test::ReadText;
using ::fdi::test::TempDir;
using ::fdi::test::WriteText;
using ::testing::HasSubstr;

constexpr Eigen::Index kInputs = 3;
constexpr Eigen::Index kOutputs = 2;

const char* const kIni = "[model.y]\nplugin = linear\ninputs = x0 x1 x2\ntarget = y0 y1\n";

Instance<Model> MakeModel(const std::string& ini = kIni) {
  return MakeStage<Model>(ini, "model.y");
}

Eigen::MatrixXd Gaussian(Eigen::Index rows, Eigen::Index cols, std::mt19937_64& rng,
                         double sigma = 1.0) {
  std::normal_distribution<double> normal(0.0, sigma);
  Eigen::MatrixXd m(rows, cols);
  for (Eigen::Index r = 0; r < rows; ++r) {
    for (Eigen::Index c = 0; c < cols; ++c) m(r, c) = normal(rng);
  }
  return m;
}

// y = A x + b row by row, for inputs X (one sample per row).
Eigen::MatrixXd Affine(const Eigen::MatrixXd& x, const Eigen::MatrixXd& a,
                       const Eigen::VectorXd& b) {
  return (x * a.transpose()).rowwise() + b.transpose();
}

TrainingSet Set(const Eigen::MatrixXd& x, const Eigen::MatrixXd& y) {
  TrainingSet data;
  data.inputs = x;
  data.targets = y;
  data.validation_inputs.resize(0, x.cols());
  data.validation_targets.resize(0, y.cols());
  return data;
}

Eigen::VectorXd Predict(Model& model, const Eigen::VectorXd& x) {
  Eigen::VectorXd y(static_cast<Eigen::Index>(model.outputs().size()));
  model.Predict(std::span<const double>(x.data(), static_cast<std::size_t>(x.size())),
                std::span<double>(y.data(), static_cast<std::size_t>(y.size())));
  return y;
}

// The weights [W b] the model uses, read back through Predict: b = f(0), W e_i = f(e_i) - b.
Eigen::MatrixXd Coefficients(Model& model) {
  const auto n_in = static_cast<Eigen::Index>(model.inputs().size());
  const auto n_out = static_cast<Eigen::Index>(model.outputs().size());
  Eigen::MatrixXd coef(n_out, n_in + 1);
  const Eigen::VectorXd b = Predict(model, Eigen::VectorXd::Zero(n_in));
  for (Eigen::Index i = 0; i < n_in; ++i) {
    coef.col(i) = Predict(model, Eigen::VectorXd::Unit(n_in, i)) - b;
  }
  coef.col(n_in) = b;
  return coef;
}

// A model trained on noisy data with a fixed seed, and the file it was saved to.
struct Trained {
  Instance<Model> model = MakeModel();
  Trained() {
    std::mt19937_64 rng(7);
    const Eigen::MatrixXd a = Gaussian(kOutputs, kInputs, rng);
    const Eigen::VectorXd b = Gaussian(kOutputs, 1, rng);
    const Eigen::MatrixXd x = Gaussian(300, kInputs, rng);
    model->Train(Set(x, Affine(x, a, b) + Gaussian(300, kOutputs, rng, 0.1)));
  }
};

TEST(Linear, RecoversAffineMapExactly) {
  std::mt19937_64 rng(42);
  const Eigen::MatrixXd a = Gaussian(kOutputs, kInputs, rng);
  const Eigen::VectorXd b = Gaussian(kOutputs, 1, rng);
  const Eigen::MatrixXd x = Gaussian(200, kInputs, rng);
  const auto model = MakeModel();
  EXPECT_FALSE(model->trained());
  model->Train(Set(x, Affine(x, a, b)));
  EXPECT_TRUE(model->trained());
  const Eigen::MatrixXd coef = Coefficients(*model);
  EXPECT_LT((coef.leftCols(kInputs) - a).cwiseAbs().maxCoeff(), 1e-10);
  EXPECT_LT((coef.col(kInputs) - b).cwiseAbs().maxCoeff(), 1e-10);
}

TEST(Linear, AdaptsItsOneLayerWhoseInputsAreTheInputs) {
  Trained t;
  ASSERT_TRUE(t.model->adaptable());
  const Eigen::Vector3d x(0.3, -1.2, 2.0);
  Predict(*t.model, x);
  std::vector<double> features(3);
  t.model->OutputLayerInputs(std::span<const double>(x.data(), 3), features);
  EXPECT_EQ(features, (std::vector<double>{0.3, -1.2, 2.0}));
  const Eigen::MatrixXd w = (Eigen::MatrixXd(2, 3) << 1, 2, 3, 4, 5, 6).finished();
  const Eigen::VectorXd b = Eigen::Vector2d(-1, 1);
  t.model->SetOutputLayer(w, b);
  const Eigen::MatrixXd coef = Coefficients(*t.model);
  EXPECT_LT((coef.leftCols(3) - w).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((coef.col(3) - b).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_FALSE(MakeModel()->adaptable());  // untrained
}

TEST(Linear, NoisyFitEqualsNormalEquationSolution) {
  std::mt19937_64 rng(43);
  const Eigen::MatrixXd a = Gaussian(kOutputs, kInputs, rng);
  const Eigen::VectorXd b = Gaussian(kOutputs, 1, rng);
  const Eigen::MatrixXd x = Gaussian(500, kInputs, rng, 2.0);
  const Eigen::MatrixXd y = Affine(x, a, b) + Gaussian(500, kOutputs, rng, 0.3);
  const auto model = MakeModel();
  model->Train(Set(x, y));

  Eigen::MatrixXd z(x.rows(), kInputs + 1);
  z << x, Eigen::VectorXd::Ones(x.rows());
  const Eigen::MatrixXd zz = z.transpose() * z;
  const Eigen::MatrixXd beta = zz.ldlt().solve(z.transpose() * y);  // (n_in + 1) x n_out
  EXPECT_LT((Coefficients(*model) - beta.transpose()).cwiseAbs().maxCoeff(), 1e-10);
}

TEST(Linear, TrainSummaryMseIsTheMeanSquaredResidual) {
  std::mt19937_64 rng(44);
  const Eigen::MatrixXd x = Gaussian(400, kInputs, rng);
  const Eigen::MatrixXd y = Gaussian(400, kOutputs, rng);
  const Eigen::MatrixXd vx = Gaussian(50, kInputs, rng);
  const Eigen::MatrixXd vy = Gaussian(50, kOutputs, rng);
  const auto model = MakeModel();
  TrainingSet data = Set(x, y);
  data.validation_inputs = vx;
  data.validation_targets = vy;
  const TrainSummary summary = model->Train(data);
  const Eigen::MatrixXd coef = Coefficients(*model);
  const auto mse = [&](const Eigen::MatrixXd& in, const Eigen::MatrixXd& out) {
    const Eigen::MatrixXd e = Affine(in, coef.leftCols(kInputs), coef.col(kInputs)) - out;
    return e.squaredNorm() / static_cast<double>(e.size());
  };
  EXPECT_NEAR(summary.train_mse, mse(x, y), 1e-12);
  EXPECT_NEAR(summary.validation_mse, mse(vx, vy), 1e-12);
}

TEST(Linear, CollinearInputsGiveTheMinimumNormSolution) {
  // x1 = x0 and y = 2 x0 + 1: every w0 + w1 = 2 fits; the minimum norm one is w0 = w1 = 1.
  std::mt19937_64 rng(45);
  const Eigen::VectorXd x0 = Gaussian(100, 1, rng);
  Eigen::MatrixXd x(100, 2);
  x << x0, x0;
  const Eigen::MatrixXd y = ((2.0 * x0).array() + 1.0).matrix();
  const auto model = MakeModel("[model.y]\nplugin = linear\ninputs = x0 x1\ntarget = y0\n");
  model->Train(Set(x, y));
  const Eigen::MatrixXd coef = Coefficients(*model);
  EXPECT_NEAR(coef(0, 0), 1.0, 1e-10);
  EXPECT_NEAR(coef(0, 1), 1.0, 1e-10);
  EXPECT_NEAR(coef(0, 2), 1.0, 1e-10);
}

TEST(Linear, ClipBoundsEveryEstimateAndLeavesTheNetworkAlone) {
  std::mt19937_64 rng(11);
  const Eigen::MatrixXd a = Gaussian(kOutputs, kInputs, rng);
  const Eigen::VectorXd b = Gaussian(kOutputs, 1, rng);
  const Eigen::MatrixXd x = Gaussian(200, kInputs, rng);
  const auto plain = MakeModel();
  const auto clipped = MakeModel(std::string(kIni) + "clip = -0.5 0.75\n");
  plain->Train(Set(x, Affine(x, a, b)));
  clipped->Train(Set(x, Affine(x, a, b)));
  int below = 0, above = 0;
  for (Eigen::Index r = 0; r < 50; ++r) {
    const Eigen::VectorXd in = 3.0 * x.row(r).transpose();
    const Eigen::VectorXd y = Affine(in.transpose(), a, b).row(0).transpose();
    const Eigen::VectorXd got = Predict(*clipped, in);
    for (Eigen::Index o = 0; o < kOutputs; ++o) {
      EXPECT_NEAR(got(o), std::clamp(y(o), -0.5, 0.75), 1e-9);
      below += y(o) < -0.5;
      above += y(o) > 0.75;
    }
  }
  EXPECT_GT(below, 0);  // both limits were exercised
  EXPECT_GT(above, 0);
  // The network a threshold reads is the affine map itself.
  const NetworkView* view = clipped->network_view();
  ASSERT_NE(view, nullptr);
  const Eigen::VectorXd in = 10.0 * Eigen::VectorXd::Ones(kInputs);
  EXPECT_LT(
      (view->Evaluate(in) - Affine(in.transpose(), a, b).row(0).transpose()).cwiseAbs().maxCoeff(),
      1e-9);
}

TEST(Linear, ClipNeedsTwoIncreasingNumbers) {
  for (const std::string clip : {"1", "1 0", "0 0", "0 x", "0 1 2"}) {
    const std::string message =
        ::fdi::test::ConfigErrorOf([&] { MakeModel(std::string(kIni) + "clip = " + clip + "\n"); });
    EXPECT_THAT(message, HasSubstr("[model.y] (plugin linear): key 'clip' = '" + clip + "'"));
    EXPECT_THAT(message, HasSubstr("LO < HI"));
  }
}

TEST(Linear, DelayedInputsAreDeclaredWithTheirDelay) {
  const auto model = MakeModel("[model.y]\nplugin = linear\ninputs = x y[-3] x[-1]\ntarget = z\n");
  ASSERT_EQ(model->inputs().size(), 3u);
  EXPECT_EQ(model->inputs()[0], (ChannelRef{"x", 0}));
  EXPECT_EQ(model->inputs()[1], (ChannelRef{"y", 3}));
  EXPECT_EQ(model->inputs()[2], (ChannelRef{"x", 1}));
}

TEST(Linear, DefaultOutputNamesAreTargetHat) {
  const auto model = MakeModel();
  EXPECT_EQ(model->targets(), (std::vector<std::string>{"y0", "y1"}));
  ASSERT_EQ(model->outputs().size(), 2u);
  EXPECT_EQ(model->outputs()[0].name, "y0_hat");
  EXPECT_EQ(model->outputs()[1].name, "y1_hat");
  EXPECT_EQ(model->outputs()[0].kind, ChannelKind::kDerived);
}

TEST(Linear, OutputNamesCanBeGiven) {
  const auto model = MakeModel(std::string(kIni) + "output = a b\n");
  ASSERT_EQ(model->outputs().size(), 2u);
  EXPECT_EQ(model->outputs()[0].name, "a");
  EXPECT_EQ(model->outputs()[1].name, "b");
}

TEST(Linear, OutputCountMismatchIsAnError) {
  const std::string message = ErrorOf([] { MakeModel(std::string(kIni) + "output = a\n"); });
  EXPECT_THAT(message, HasSubstr("[model.y]: output names 1 channels for 2 targets"));
  EXPECT_THAT(message, HasSubstr("give one per target"));
}

TEST(Linear, TrainingSetOfTheWrongShapeIsAnError) {
  std::mt19937_64 rng(46);
  const auto model = MakeModel();
  const std::string message =
      ErrorOf([&] { model->Train(Set(Gaussian(10, 2, rng), Gaussian(10, 2, rng))); });
  EXPECT_THAT(message, HasSubstr("the model needs 3 inputs and 2 targets"));
}

TEST(Linear, NetworkViewIsAbsentBeforeTraining) {
  const auto model = MakeModel();
  EXPECT_EQ(model->network_view(), nullptr);
}

TEST(Linear, NetworkViewEvaluatesLikePredict) {
  Trained t;
  const NetworkView* view = t.model->network_view();
  ASSERT_NE(view, nullptr);
  EXPECT_NO_THROW(view->Check());
  EXPECT_EQ(view->inputs, (std::vector<std::string>{"x0", "x1", "x2"}));
  EXPECT_EQ(view->outputs, (std::vector<std::string>{"y0_hat", "y1_hat"}));
  ASSERT_EQ(view->layers.size(), 1u);
  EXPECT_EQ(view->layers[0].activation, Activation::kIdentity);
  std::mt19937_64 rng(47);
  for (int i = 0; i < 100; ++i) {
    const Eigen::VectorXd x = Gaussian(kInputs, 1, rng, 5.0);
    const Eigen::VectorXd expected = Predict(*t.model, x);
    const Eigen::VectorXd got = view->Evaluate(x);
    ASSERT_EQ(got.size(), kOutputs);
    EXPECT_NEAR(got[0], expected[0], 1e-12 * (1.0 + std::abs(expected[0])));
    EXPECT_NEAR(got[1], expected[1], 1e-12 * (1.0 + std::abs(expected[1])));
  }
}

TEST(Linear, SaveLoadRoundTripIsBitIdentical) {
  TempDir dir;
  Trained t;
  t.model->Save(dir / "m.json");
  const auto loaded = MakeModel();
  loaded->Load(dir / "m.json");
  EXPECT_TRUE(loaded->trained());
  std::mt19937_64 rng(48);
  for (int i = 0; i < 1000; ++i) {
    const Eigen::VectorXd x = Gaussian(kInputs, 1, rng, 10.0);
    const Eigen::VectorXd a = Predict(*t.model, x);
    const Eigen::VectorXd b = Predict(*loaded, x);
    ASSERT_EQ(a[0], b[0]);
    ASSERT_EQ(a[1], b[1]);
  }
}

TEST(Linear, SavedFileNamesFormatInputsAndTargets) {
  TempDir dir;
  const auto model = MakeModel("[model.y]\nplugin = linear\ninputs = u y[-2]\ntarget = y\n");
  std::mt19937_64 rng(49);
  model->Train(Set(Gaussian(20, 2, rng), Gaussian(20, 1, rng)));
  model->Save(dir / "m.json");
  const auto j = nlohmann::json::parse(ReadText(dir / "m.json"));
  EXPECT_EQ(j.at("format"), "fdi.linear");
  EXPECT_EQ(j.at("version"), 1);
  EXPECT_EQ(j.at("inputs"), (nlohmann::json{"u", "y[-2]"}));
  EXPECT_EQ(j.at("targets"), (nlohmann::json{"y"}));
}

// --- Load errors -------------------------------------------------------------------------------

// A valid model file for kIni (W = [[1,2,3],[4,5,6]], b = [7,8]) with `edit` applied.
std::string ModelFile(const std::function<void(nlohmann::json&)>& edit = {}) {
  nlohmann::json j = {{"format", "fdi.linear"},
                      {"version", 1},
                      {"inputs", {"x0", "x1", "x2"}},
                      {"targets", {"y0", "y1"}},
                      {"weights", {{1, 2, 3}, {4, 5, 6}}},
                      {"bias", {7, 8}}};
  if (edit) edit(j);
  return j.dump();
}

std::string LoadError(const std::string& text) {
  TempDir dir;
  WriteText(dir / "m.json", text);
  const auto model = MakeModel();
  return ErrorOf([&] { model->Load(dir / "m.json"); });
}

TEST(Linear, LoadsAHandWrittenFile) {
  TempDir dir;
  WriteText(dir / "m.json", ModelFile());
  const auto model = MakeModel();
  model->Load(dir / "m.json");
  const Eigen::VectorXd y = Predict(*model, Eigen::Vector3d(1.0, -1.0, 2.0));
  EXPECT_EQ(y[0], 1.0 - 2.0 + 6.0 + 7.0);
  EXPECT_EQ(y[1], 4.0 - 5.0 + 12.0 + 8.0);
}

TEST(Linear, LoadMissingFileIsAnError) {
  TempDir dir;
  const auto model = MakeModel();
  const std::string message = ErrorOf([&] { model->Load(dir / "absent.json"); });
  EXPECT_THAT(message, HasSubstr("Cannot open '" + (dir / "absent.json").string() + "'"));
}

TEST(Linear, LoadInvalidJsonIsAnError) {
  const std::string message = LoadError("{\"format\": ");
  EXPECT_THAT(message, HasSubstr("model file '"));
  EXPECT_THAT(message, HasSubstr("of [model.y] is not valid JSON"));
}

TEST(Linear, LoadJsonNestedTooDeepIsAnError) {
  // nlohmann::json writes values recursively: naming this format, the stack would overflow.
  const std::string deep = std::string(100000, '[') + std::string(100000, ']');
  const std::string message = LoadError("{\"format\": " + deep + "}");
  EXPECT_THAT(message, HasSubstr("of [model.y] is not valid JSON: it nests deeper than 64 levels"));
}

TEST(Linear, LoadWrongFormatIsAnError) {
  const std::string message = LoadError(ModelFile([](auto& j) { j["format"] = "fdi.mlp"; }));
  EXPECT_THAT(message, HasSubstr("has format '\"fdi.mlp\"', expected 'fdi.linear'"));
}

TEST(Linear, LoadWrongVersionIsAnError) {
  const std::string message = LoadError(ModelFile([](auto& j) { j["version"] = 2; }));
  EXPECT_THAT(message, HasSubstr("has format version 2, this plugin reads version 1"));
}

TEST(Linear, LoadInputsDifferingFromTheConfigIsAnError) {
  const std::string message = LoadError(ModelFile([](auto& j) {
    j["inputs"] = {"x0", "x1", "x2[-1]"};
  }));
  EXPECT_THAT(message, HasSubstr("was trained for inputs [\"x0\",\"x1\",\"x2[-1]\"]"));
  EXPECT_THAT(message, HasSubstr("differ from the config's; retrain with `fdi train`"));
}

TEST(Linear, LoadTargetsDifferingFromTheConfigIsAnError) {
  const std::string message = LoadError(ModelFile([](auto& j) { j["targets"] = {"y1", "y0"}; }));
  EXPECT_THAT(message, HasSubstr("and targets [\"y1\",\"y0\"], which differ from the config's"));
}

TEST(Linear, LoadWrongNumberOfWeightRowsIsAnError) {
  const std::string message = LoadError(ModelFile([](auto& j) { j["weights"] = {{1, 2, 3}}; }));
  EXPECT_THAT(message, HasSubstr("has 1 weight rows and 2 biases; expected 2 of each"));
}

TEST(Linear, LoadWrongNumberOfBiasesIsAnError) {
  const std::string message = LoadError(ModelFile([](auto& j) { j["bias"] = {1, 2, 3}; }));
  EXPECT_THAT(message, HasSubstr("has 2 weight rows and 3 biases; expected 2 of each"));
}

TEST(Linear, LoadWrongWeightRowLengthIsAnError) {
  const std::string message = LoadError(ModelFile([](auto& j) {
    j["weights"] = {{1, 2, 3}, {4, 5}};
  }));
  EXPECT_THAT(message, HasSubstr("weight row 2 has 2 values; expected 3"));
}

TEST(Linear, LoadNonFiniteWeightIsAnError) {
  // JSON has no infinity or NaN. A number too large for a double is refused by the parser, and
  // a NaN, which nlohmann::json writes as null, is not a number.
  std::string overflow = ModelFile();
  overflow.replace(overflow.find("[4,5,6]"), 7, "[4,1e999,6]");
  const std::string message = LoadError(overflow);
  EXPECT_THAT(message, HasSubstr("of [model.y] is not valid JSON"));
  EXPECT_THAT(message, HasSubstr("number overflow parsing '1e999'"));
  const std::string nan = LoadError(ModelFile([](auto& j) {
    j["bias"] = {7.0, std::numeric_limits<double>::quiet_NaN()};
  }));
  EXPECT_THAT(nan, HasSubstr("of [model.y] is malformed"));
}

TEST(Linear, LoadMissingKeyIsAnError) {
  const std::string message = LoadError(ModelFile([](auto& j) { j.erase("bias"); }));
  EXPECT_THAT(message, HasSubstr("of [model.y] is malformed"));
}

TEST(Linear, LoadWrongValueTypeIsAnError) {
  const std::string message = LoadError(ModelFile([](auto& j) { j["weights"] = "none"; }));
  EXPECT_THAT(message, HasSubstr("of [model.y] is malformed"));
}

TEST(Linear, LoadRefusesWhatAStrictReaderRefuses) {
  struct Case {
    std::string text;
    std::string message;  // after "model file 'FILE' of [model.y]"
  };
  std::string twice = ModelFile();
  twice.insert(1, "\"bias\": [0, 0], ");
  const Case cases[] = {
      {twice, " is not valid JSON: the key 'bias' is given twice in one object."},
      {ModelFile([](auto& j) { j["scale"] = 1; }),
       " has no key 'scale'; its keys are format, version, inputs, targets, weights, bias, "
       "training."},
      {ModelFile([](auto& j) { j["weights"][0][1] = true; }),
       " is malformed: 'weights[0][1]' holds true, not a finite number."},
      {ModelFile([](auto& j) { j["bias"][0] = "7"; }),
       " is malformed: 'bias[0]' holds \"7\", not a finite number."},
      {ModelFile() + std::string(1, '\0') + "trailing",
       " is not valid JSON: it holds a NUL byte (\\x00) at byte " +
           std::to_string(ModelFile().size() + 1) + "."},
  };
  for (const Case& c : cases) {
    TempDir dir;
    WriteText(dir / "m.json", c.text);
    const auto model = MakeModel();
    EXPECT_EQ(ErrorOf([&] { model->Load(dir / "m.json"); }),
              "model file '" + (dir / "m.json").string() + "' of [model.y]" + c.message);
  }
}

TEST(Linear, LoadRefusesAFileLargerThanTheLimit) {
  TempDir dir;
  WriteText(dir / "m.json", "");
  std::filesystem::resize_file(dir / "m.json", (std::uint64_t{512} << 20) + 1);  // sparse
  const auto model = MakeModel();
  EXPECT_EQ(ErrorOf([&] { model->Load(dir / "m.json"); }),
            "'" + (dir / "m.json").string() +
                "' is larger than 512 MiB, the most fdi reads of such a file.");
}

TEST(Linear, FailedLoadLeavesTheModelUnchanged) {
  TempDir dir;
  Trained t;
  const Eigen::MatrixXd before = Coefficients(*t.model);
  WriteText(dir / "m.json", ModelFile([](auto& j) { j["weights"] = {{1, 2, 3}, {4, 5}}; }));
  EXPECT_THROW(t.model->Load(dir / "m.json"), DataError);
  EXPECT_TRUE(t.model->trained());
  EXPECT_EQ(Coefficients(*t.model), before);
}

}  // namespace
}  // namespace fdi
