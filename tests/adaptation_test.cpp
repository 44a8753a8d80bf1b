// Online adaptation ([adapt.NAME]) on a linear model and synthetic recordings: each update
// against the damped least-squares fit computed here from the samples themselves (a stacked QR,
// not the sums the chain keeps), the bound and the rejection, the guards against a fault, runs
// that start from the trained weights, saved models, and config errors.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/QR>
#include <cmath>
#include <sstream>

#include "fdi/chain.hpp"
#include "fdi/config.hpp"
#include "fdi/error.hpp"
#include "fdi/events.hpp"
#include "fdi/json.hpp"
#include "fdi_test_support.hpp"

namespace fdi {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

// u cycles 0..9; a small deterministic wiggle w_k = 0.05 sin(k) stands in for noise.
double U(int k) {
  return k % 10;
}
double Wiggle(int k) {
  return 0.05 * std::sin(static_cast<double>(k));
}

// train.csv: 400 rows of y = 2 u + 1 + w. test.csv: `rows` rows of y(k) = `truth`(k) + w, with
// the flag fault_bias from `fault`.
template <class Truth, class Fault>
void WriteRecordings(const test::TempDir& dir, int rows, Truth truth, Fault fault) {
  std::ostringstream train, test;
  train << "t,u,y\n";
  for (int k = 0; k < 400; ++k)
    train << k << "," << U(k) << "," << 2 * U(k) + 1 + Wiggle(k) << "\n";
  test.precision(17);
  test << "t,u,y,fault_bias\n";
  for (int k = 0; k < rows; ++k) {
    test << k << "," << U(k) << "," << truth(k) + Wiggle(k) << "," << (fault(k) ? 1 : 0) << "\n";
  }
  test::WriteText(dir / "train.csv", train.str());
  test::WriteText(dir / "test.csv", test.str());
}

const char* const kChain = R"(
[plant]
plugin = csv_replay
file = test.csv

[data.train]
plugin = csv_replay
file = train.csv

[train]
data = data.train
validation_fraction = 0

[model.y]
plugin = linear
inputs = u
target = y
output = y_hat
file = y.json
)";

std::unique_ptr<Chain> Build(const test::TempDir& dir, const std::string& extra) {
  static const PluginLoader loader = PluginLoader::BuiltIn();
  auto chain =
      Chain::Build(Config::FromText(std::string(kChain) + extra, "chain.ini", dir.path()), loader);
  std::ostringstream log;
  chain->Train(log);
  return chain;
}

// The last layer [w b] of the linear model as its network view holds it.
Eigen::Vector2d Weights(const Chain& chain) {
  for (Stage* stage : chain.stages()) {
    if (stage->section() != "model.y") continue;
    const NetworkView& view = *static_cast<const Model&>(*stage).network_view();
    return {view.layers.back().weights(0, 0), view.layers.back().bias[0]};
  }
  ADD_FAILURE() << "no model.y";
  return {};
}

// The events of a run, one line each, without the header.
std::vector<std::string> EventsOf(Chain& chain, const test::TempDir& dir, RunResult* result) {
  {
    EventWriter events(dir / "events.csv");
    *result = chain.Run(1, RunOutputs{nullptr, &events});
    events.Close();
  }
  std::istringstream text(test::ReadText(dir / "events.csv"));
  std::vector<std::string> lines;
  std::string line;
  std::getline(text, line);
  while (std::getline(text, line)) lines.push_back(line);
  return lines;
}

double Steeper(int k) {
  return 2.2 * U(k) + 1.0;  // the gain has drifted from 2 to 2.2
}

// The rows [u 1] and targets y of test samples [from, to), each times sqrt(weight).
void Stack(int from, int to, double weight, double (*truth)(int),
           std::vector<Eigen::RowVector2d>& x, std::vector<double>& y) {
  for (int k = from; k < to; ++k) {
    x.emplace_back(std::sqrt(weight) * U(k), std::sqrt(weight));
    y.push_back(std::sqrt(weight) * (truth(k) + Wiggle(k)));
  }
}

// The envelope: the mean of [u 1]' [u 1] over the 400 training rows, plus 1e-6 of its mean
// diagonal on the diagonal.
Eigen::Matrix2d Envelope() {
  Eigen::Matrix2d e = Eigen::Matrix2d::Zero();
  for (int k = 0; k < 400; ++k) {
    const Eigen::Vector2d phi(U(k), 1.0);
    e += phi * phi.transpose() / 400.0;
  }
  e.diagonal().array() += 1e-6 * e.diagonal().mean();
  return e;
}

// The least-squares solution of the rows x and targets y, by QR.
Eigen::Vector2d Solve(const std::vector<Eigen::RowVector2d>& x, const std::vector<double>& y) {
  Eigen::MatrixXd a(static_cast<Eigen::Index>(x.size()), 2);
  Eigen::VectorXd b(static_cast<Eigen::Index>(y.size()));
  for (std::size_t r = 0; r < x.size(); ++r) {
    a.row(static_cast<Eigen::Index>(r)) = x[r];
    b[static_cast<Eigen::Index>(r)] = y[r];
  }
  return a.colPivHouseholderQr().solve(b);
}

// argmin sum weight_k (w . [u_k 1] - y_k)^2 + mu n |L' (w - w0)|^2, with L L' the envelope, by QR
// of the stacked system.
Eigen::Vector2d DampedFit(std::vector<Eigen::RowVector2d> x, std::vector<double> y, double mu_n,
                          const Eigen::Vector2d& w0) {
  const Eigen::Matrix2d lt = Envelope().llt().matrixL().transpose();
  for (int i = 0; i < 2; ++i) {
    x.push_back(std::sqrt(mu_n) * lt.row(i));
    y.push_back(std::sqrt(mu_n) * lt.row(i).dot(w0));
  }
  return Solve(x, y);
}

// The first layer update of the tests below: samples 0-99 make the reference; at 199 the update
// fits 100-199 and, at weight 0.5, 0-99, damped by 0.01 per sample (n = 150).
Eigen::Vector2d LayerFitAt199(const Eigen::Vector2d& trained, std::vector<Eigen::RowVector2d>& x) {
  std::vector<double> y;
  Stack(100, 200, 1.0, Steeper, x, y);
  Stack(0, 100, 0.5, Steeper, x, y);
  return DampedFit(x, y, 0.01 * 150, trained);
}

// The keys of an update that is one exact damped fit: every interval updates, nothing bounds or
// rejects it, no lead.
const char* const kOneExactStep =
    "rehearse = 0.5\ndamping = 0.01\nmax_change = 100\ntolerance = 100\ndead_zone = 0\ntrend = 0\n";

TEST(Adaptation, AnUpdateIsTheDampedLeastSquaresFitOfTheIntervalAndTheReference) {
  test::TempDir dir;
  WriteRecordings(dir, 200, Steeper, [](int) { return false; });
  // Every weight of the layer; and a gain update with every mode: the linear model's phi = [u 1]
  // has one mode, u, and with it the gain, the offset and the mode span every weight.
  for (const std::string update : {"update = layer", "update = gain\nmodes = 3"}) {
    SCOPED_TRACE(update);
    auto chain = Build(dir, "\n[adapt.y]\nmodels = model.y\n" + update +
                                "\ninterval = 100\nquarantine = 0\n" + kOneExactStep);
    chain->Ready();
    const Eigen::Vector2d trained = Weights(*chain);
    RunResult result;
    const auto events = EventsOf(*chain, dir, &result);
    std::vector<Eigen::RowVector2d> x;
    const Eigen::Vector2d expected = LayerFitAt199(trained, x);
    const Eigen::Vector2d adapted = Weights(*chain);
    EXPECT_NEAR(adapted[0], expected[0], 1e-9);
    EXPECT_NEAR(adapted[1], expected[1], 1e-9);
    EXPECT_GT(adapted[0], trained[0] + 0.1);  // toward the drifted gain
    ASSERT_EQ(events.size(), 1u);
    EXPECT_THAT(events[0], HasSubstr("199,199,adapt,model.y,change="));
    EXPECT_EQ(result.adaptation["model.y"]["updates"], 1);
    EXPECT_EQ(result.adaptation["model.y"]["intervals_without_update"], 1);
  }
}

TEST(Adaptation, AGainUpdateScalesTheOutputAndShiftsItByTheBestGainAndOffset) {
  test::TempDir dir;
  WriteRecordings(dir, 200, Steeper, [](int) { return false; });
  auto chain = Build(dir, R"(
[adapt.y]
models = model.y
modes = 0
interval = 100
quarantine = 0
trend = 0
damping = 0.01
max_change = 100
tolerance = 100
dead_zone = 0
)");
  chain->Ready();
  const Eigen::Vector2d w0 = Weights(*chain);
  chain->Run(1);
  // The new output is (1 + g) y0 + c, y0 = w0 . [u 1]: least squares in (g, c) over samples
  // 100-199 and 0-99 (rehearsed at weight 1), damped by mu n times the mean square change
  // g y0 + c over the training rows.
  std::vector<Eigen::RowVector2d> x;
  std::vector<double> y;
  for (int k = 0; k < 200; ++k) {
    const double y0 = w0[0] * U(k) + w0[1];
    x.emplace_back(y0, 1.0);
    y.push_back(Steeper(k) + Wiggle(k) - y0);
  }
  Eigen::Matrix2d damping = Eigen::Matrix2d::Zero();
  for (int k = 0; k < 400; ++k) {
    const Eigen::Vector2d z(w0[0] * U(k) + w0[1], 1.0);
    damping += z * z.transpose() / 400.0;
  }
  // (the envelope's small diagonal, seen through the gain and offset directions)
  const double small = 1e-6 * Envelope().diagonal().mean() / (1.0 + 1e-6);
  damping(0, 0) += small * w0.squaredNorm();
  damping(0, 1) += small * w0[1];
  damping(1, 0) += small * w0[1];
  damping(1, 1) += small;
  const Eigen::Matrix2d lt = damping.llt().matrixL().transpose();
  for (int i = 0; i < 2; ++i) {
    x.push_back(std::sqrt(0.01 * 200) * lt.row(i));
    y.push_back(0.0);
  }
  const Eigen::Vector2d gc = Solve(x, y);
  const Eigen::Vector2d adapted = Weights(*chain);
  EXPECT_NEAR(adapted[0], (1.0 + gc[0]) * w0[0], 1e-9);
  EXPECT_NEAR(adapted[1], (1.0 + gc[0]) * w0[1] + gc[1], 1e-9);
  EXPECT_GT(gc[0], 0.05);  // the gain toward 2.2 / 2
}

// The truth has curved: y = 2 u + 1 + 0.03 (2 u + 1)^2, a change that grows with the square of
// the output, as a fouled hull's drag does with speed.
double Curved(int k) {
  const double y = 2.0 * U(k) + 1.0;
  return y + 0.03 * y * y;
}

TEST(Adaptation, ACurvedGainUpdateMovesTheOutputAlongItsSquareToo) {
  test::TempDir dir;
  WriteRecordings(dir, 200, Curved, [](int) { return false; });
  const std::string mlp = R"(
[model.c]
plugin = mlp
inputs = u
target = y
output = y_curve
hidden = 4
restarts = 1
file = c.json
)";
  // The chain, its model and the last layer [w b] before and after a run.
  struct Adapted {
    std::unique_ptr<Chain> chain;
    Model* model = nullptr;
    Eigen::VectorXd trained, adapted;
  };
  const auto run = [&](const std::string& curvature) {
    Adapted out;
    out.chain = Build(dir, mlp +
                               "\n[adapt.c]\nmodels = model.c\nmodes = 0\ninterval = 100\n"
                               "quarantine = 0\n" +
                               kOneExactStep + curvature);
    out.chain->Ready();
    for (Stage* stage : out.chain->stages())
      if (stage->section() == "model.c") out.model = static_cast<Model*>(stage);
    const auto layer = [&] {
      const auto& last = out.model->network_view()->layers.back();
      Eigen::VectorXd w(last.weights.cols() + 1);
      w << last.weights.row(0).transpose(), last.bias[0];
      return w;
    };
    out.trained = layer();
    out.chain->Run(1);
    out.adapted = layer();
    return out;
  };
  const Adapted straight_run = run("");
  const Adapted curved_run = run("curvature = model.c\n");
  const Eigen::VectorXd& w0 = curved_run.trained;
  const Eigen::VectorXd& straight = straight_run.adapted;
  const Eigen::VectorXd& curved = curved_run.adapted;
  Model* model = curved_run.model;
  ASSERT_EQ(w0, straight_run.trained);
  const Eigen::Index p = w0.size();
  const double scale = model->network_view()->output_scale[0];
  const double offset = model->network_view()->output_offset[0];
  // phi = [last hidden layer; 1] at u, from the model (its last layer's inputs on the inputs of
  // its last prediction); the targets in the layer's units.
  const auto phi = [&](int k) {
    const double u = U(k);
    Eigen::VectorXd f(p);
    double y = 0.0;
    model->Predict(std::span<const double>(&u, 1), std::span<double>(&y, 1));
    model->OutputLayerInputs(std::span<const double>(&u, 1), std::span<double>(f.data(), p - 1));
    f[p - 1] = 1.0;
    return f;
  };
  // The envelope E over the 400 training rows, and q: the ridge fit of the trained output's
  // square by phi over them (by QR of the stacked rows), the direction of the square.
  Eigen::MatrixXd rows(400 + p, p);
  Eigen::VectorXd squares = Eigen::VectorXd::Zero(400 + p);
  Eigen::MatrixXd envelope = Eigen::MatrixXd::Zero(p, p);
  for (int k = 0; k < 400; ++k) {
    const Eigen::VectorXd f = phi(k);
    rows.row(k) = f.transpose();
    squares[k] = std::pow(w0.dot(f), 2);
    envelope += f * f.transpose() / 400.0;
  }
  const double ridge = 1e-6 * envelope.diagonal().mean();
  envelope.diagonal().array() += ridge;
  rows.bottomRows(p) = std::sqrt(400.0 * ridge) * Eigen::MatrixXd::Identity(p, p);
  const Eigen::VectorXd q = rows.colPivHouseholderQr().solve(squares);
  // The step within span{w0, bias, q}: samples 100-199 at weight 1 and 0-99 at 0.5, damped by
  // 0.01 n |E^(1/2) d|^2 with n = 150, solved by QR of the stacked system in those coordinates.
  Eigen::MatrixXd basis = Eigen::MatrixXd::Zero(p, 3);
  basis.col(0) = w0;
  basis(p - 1, 1) = 1.0;
  basis.col(2) = q;
  const Eigen::MatrixXd lt = envelope.llt().matrixL().transpose();
  Eigen::MatrixXd a(200 + p, 3);
  Eigen::VectorXd b(200 + p);
  for (int k = 0; k < 200; ++k) {
    const double weight = std::sqrt(k < 100 ? 0.5 : 1.0);
    const Eigen::VectorXd f = phi(k);
    a.row(k) = weight * f.transpose() * basis;
    b[k] = weight * ((Curved(k) + Wiggle(k) - offset) / scale - f.dot(w0));
  }
  a.bottomRows(p) = std::sqrt(0.01 * 150) * lt * basis;
  b.tail(p).setZero();
  const Eigen::VectorXd expected = w0 + basis * a.colPivHouseholderQr().solve(b);
  for (Eigen::Index i = 0; i < p; ++i) EXPECT_NEAR(curved[i], expected[i], 1e-7 * expected.norm());
  // Against the truth over the test samples: the square takes most of what a gain leaves.
  const auto error = [&](const Eigen::VectorXd& w) {
    double sum = 0.0;
    for (int k = 0; k < 200; ++k) sum += std::pow(scale * w.dot(phi(k)) + offset - Curved(k), 2);
    return sum / 200.0;
  };
  EXPECT_LT(error(curved), 0.25 * error(straight));
  EXPECT_LT(error(straight), 0.5 * error(w0));
}

TEST(Adaptation, AnUpdateBeyondTheBoundIsScaledDownToIt) {
  test::TempDir dir;
  WriteRecordings(dir, 200, Steeper, [](int) { return false; });
  const std::string keys =
      "\n[adapt.y]\nmodels = model.y\nupdate = layer\ninterval = 100\nquarantine = 0\ntrend = "
      "0\nrehearse = 0.5\n"
      "damping = 0.01\ntolerance = 100\ndead_zone = 0\n";
  auto chain = Build(dir, keys + "max_change = 0.1\n");
  chain->Ready();
  const Eigen::Vector2d trained = Weights(*chain);
  RunResult result;
  const auto events = EventsOf(*chain, dir, &result);
  std::vector<Eigen::RowVector2d> x;
  const Eigen::Vector2d step = LayerFitAt199(trained, x) - trained;
  // The RMS change of the output over the training rows, in RMS errors of the trained weights
  // on the reference (samples 0-99).
  double change = 0.0, reference = 0.0;
  for (int k = 0; k < 400; ++k) change += std::pow(step[0] * U(k) + step[1], 2) / 400.0;
  change =
      std::sqrt(change + 1e-6 * Envelope().diagonal().mean() / (1.0 + 1e-6) * step.squaredNorm());
  for (int k = 0; k < 100; ++k) {
    reference += std::pow(trained[0] * U(k) + trained[1] - Steeper(k) - Wiggle(k), 2);
  }
  reference = std::sqrt(reference / 100.0);
  ASSERT_GT(change / reference, 0.1);
  const Eigen::Vector2d expected = trained + step * (0.1 / (change / reference));
  EXPECT_NEAR(Weights(*chain)[0], expected[0], 1e-9);
  EXPECT_NEAR(Weights(*chain)[1], expected[1], 1e-9);
  ASSERT_EQ(events.size(), 1u);
  EXPECT_THAT(events[0], HasSubstr("adapt_bounded,model.y,change=0.1 "));
  EXPECT_EQ(result.adaptation["model.y"]["bounded"], 1);
}

double Jump(int k) {
  return 2.0 * U(k) + 1.0 + (k >= 100 ? 1.0 : 0.0);  // an offset from sample 100 on
}

TEST(Adaptation, AnUpdateThatWorsensTheReferenceIsRejected) {
  test::TempDir dir;
  WriteRecordings(dir, 200, Jump, [](int) { return false; });
  auto chain = Build(dir,
                     "\n[adapt.y]\nmodels = model.y\ninterval = 100\nquarantine = 0\ntrend = "
                     "0\nmax_change = 100\n");
  chain->Ready();
  const Eigen::Vector2d trained = Weights(*chain);
  RunResult result;
  const auto events = EventsOf(*chain, dir, &result);
  ASSERT_EQ(events.size(), 1u);
  EXPECT_THAT(events[0], HasSubstr("199,199,adapt_rejected,model.y,"));
  EXPECT_EQ(Weights(*chain), trained);
  EXPECT_EQ(result.adaptation["model.y"]["rejected"], 1);
  // Without the guards, the same interval is learned.
  auto unguarded = Build(
      dir,
      "\n[adapt.y]\nmodels = model.y\ninterval = 100\nquarantine = 0\ntrend = 0\nguards = false\n");
  unguarded->Run(1);
  EXPECT_GT(Weights(*unguarded)[1], trained[1] + 0.1);
}

// A bias of +1 for k in [300, 500), judged on the 5-sample mean of the residual within +-0.5.
double Biased(int k) {
  return 2.0 * U(k) + 1.0 + (k >= 300 && k < 500 ? 1.0 : 0.0);
}
// The residual r = y - y_hat (its mean over `window` samples) tested against the limits +-0.5.
std::string LimitsTest(int window) {
  return "\n[residual.y]\nplugin = difference\nmeasured = y\nestimate = y_hat\noutput = r\n"
         "window = " +
         std::to_string(window) +
         "\n\n[threshold.y]\nplugin = fixed_threshold\nlo = -0.5\nhi = 0.5\n\n"
         "[test.limits]\nresidual = r\nthreshold = threshold.y\nfaults = bias\n";
}
const std::string kBiasTest = LimitsTest(5) + R"(
[adapt.y]
models = model.y
interval = 50
hold_off = 20
dead_zone = 0
damping = 0.001
rehearse = 0.2
)";

TEST(Adaptation, TheGuardsKeepAFaultFromBeingLearnedAway) {
  test::TempDir dir;
  WriteRecordings(dir, 700, Biased, [](int k) { return k >= 300 && k < 500; });
  auto guarded = Build(dir, kBiasTest);
  RunResult result;
  const auto events = EventsOf(*guarded, dir, &result);
  ASSERT_EQ(result.metrics.episodes.size(), 1u);
  const EpisodeResult& held = result.metrics.episodes[0];
  EXPECT_TRUE(held.detected);
  EXPECT_GT(held.held_share(), 0.99);
  // No interval that holds a faulty sample ends in an update: nothing is gathered from the
  // alarm to the hold-off after it.
  for (const auto& line : events) {
    if (line.find(",adapt") == std::string::npos) continue;
    const int k = std::stoi(line);
    EXPECT_TRUE(k < 300 || k >= 500 + 20 + 50) << line;
  }

  auto unguarded = Build(dir, kBiasTest + "guards = false\n");
  const MetricsSummary learned = unguarded->Run(1).metrics;
  ASSERT_EQ(learned.episodes.size(), 1u);
  EXPECT_TRUE(learned.episodes[0].detected);
  EXPECT_LT(learned.episodes[0].held_share(), 0.9);  // the alarm drops as the bias is learned
}

TEST(Adaptation, EachRunStartsFromTheTrainedWeights) {
  test::TempDir dir;
  WriteRecordings(dir, 300, Steeper, [](int) { return false; });
  const std::string keys =
      "\n[adapt.y]\nmodels = model.y\ninterval = 100\nquarantine = 0\ntrend = 0\ndead_zone = 0\n";
  auto chain = Build(dir, keys);
  chain->Ready();
  const Eigen::Vector2d trained = Weights(*chain);
  const RunResult first = chain->Run(1);
  const Eigen::Vector2d after_first = Weights(*chain);
  const RunResult second = chain->Run(1);
  EXPECT_NE(after_first, trained);
  EXPECT_EQ(Weights(*chain), after_first);
  EXPECT_EQ(first.adaptation, second.adaptation);
  EXPECT_EQ(first.metrics.ToJson(), second.metrics.ToJson());

  // The adapted model, saved, is a model file the plugin reads back.
  const auto files = chain->SaveAdaptedModels(dir.path());
  ASSERT_EQ(files.size(), 1u);
  EXPECT_EQ(files[0], dir / "model.y.json");
  static const PluginLoader loader = PluginLoader::BuiltIn();
  Config config = Config::FromText(kChain, "chain.ini", dir.path());
  config.Override("model.y.file=" + (dir / "model.y.json").string());
  auto from_file = Chain::Build(config, loader);
  from_file->Ready();
  EXPECT_EQ(Weights(*from_file), after_first);

  // Training again, on data of the drifted gain, makes the new weights the ones runs start from.
  std::ostringstream train;
  train << "t,u,y\n";
  for (int k = 0; k < 400; ++k) train << k << "," << U(k) << "," << Steeper(k) << "\n";
  test::WriteText(dir / "train.csv", train.str());
  std::ostringstream log;
  chain->Train(log);
  chain->Run(1);
  EXPECT_NEAR(Weights(*chain)[0], 2.2, 1e-3);
  EXPECT_NEAR(Weights(*chain)[1], 1.0, 1e-2);
}

// y = 2 u + 1.3: an offset to learn, inside the limits of +-0.5; and a spike at sample 200.
double Shifted(int k) {
  return 2.0 * U(k) + 1.3 + (k == 200 ? 100.0 : 0.0);
}

TEST(Adaptation, SamplesWaitOutTheQuarantineAndAnAlarmDropsTheWaitingOnes) {
  test::TempDir dir;
  WriteRecordings(dir, 300, Shifted, [](int) { return false; });
  auto chain = Build(dir, LimitsTest(1) + R"(
[adapt.y]
models = model.y
update = layer
interval = 100
quarantine = 30
hold_off = 20
)" + std::string(kOneExactStep));
  chain->Ready();
  const Eigen::Vector2d trained = Weights(*chain);
  RunResult result;
  const auto events = EventsOf(*chain, dir, &result);
  // Samples 0-99 are gathered by 129 and make the reference. The spike alarms at 200: 170-199,
  // still waiting, are dropped, the interval keeps 100-169, and from 221 (the hold-off's end)
  // samples wait again; 221-250 complete the interval at 280.
  std::vector<Eigen::RowVector2d> x;
  std::vector<double> y;
  Stack(100, 170, 1.0, Shifted, x, y);
  Stack(221, 251, 1.0, Shifted, x, y);
  Stack(0, 100, 0.5, Shifted, x, y);
  const Eigen::Vector2d expected = DampedFit(x, y, 0.01 * 150, trained);
  EXPECT_NEAR(Weights(*chain)[0], expected[0], 1e-9);
  EXPECT_NEAR(Weights(*chain)[1], expected[1], 1e-9);
  EXPECT_GT(Weights(*chain)[1], trained[1] + 0.1);  // toward the offset
  std::vector<std::string> updates;
  for (const auto& line : events) {
    if (line.find(",adapt") != std::string::npos) updates.push_back(line);
  }
  ASSERT_EQ(updates.size(), 1u);
  EXPECT_THAT(updates[0], HasSubstr("280,280,adapt,model.y,"));
}

double Ramping(int k) {
  return (2.0 + 0.001 * k) * U(k) + 1.0;  // the gain drifts by 0.1 every 100 samples
}

TEST(Adaptation, TheTrendLeadsTheFitByItsRateOverTheFitsLag) {
  test::TempDir dir;
  const std::string keys =
      "\n[adapt.y]\nmodels = model.y\nupdate = layer\ninterval = 100\nquarantine = 0\n"
      "dead_zone = 0\nmax_change = 100\ntolerance = 100\n";
  const auto never = [](int) { return false; };
  // The levels after the updates at 199 and 299, from chains without a trend: the fits do not
  // depend on it.
  WriteRecordings(dir, 200, Ramping, never);
  auto first = Build(dir, keys + "trend = 0\n");
  first->Run(1);
  const Eigen::Vector2d level1 = Weights(*first);
  WriteRecordings(dir, 300, Ramping, never);
  auto second = Build(dir, keys + "trend = 0\n");
  second->Run(1);
  const Eigen::Vector2d level2 = Weights(*second);
  ASSERT_GT(level2[0], level1[0] + 0.01);
  // trend = interval: the rate is the last change of the level. At 299 the fit holds 200-299
  // and the reference 0-199, whose centre is 1.5 intervals back; the model serves half an
  // interval more.
  auto led = Build(dir, keys + "trend = 100\n");
  RunResult result;
  const auto events = EventsOf(*led, dir, &result);
  const Eigen::Vector2d expected = level2 + 2.0 * (level2 - level1);
  EXPECT_NEAR(Weights(*led)[0], expected[0], 1e-9);
  EXPECT_NEAR(Weights(*led)[1], expected[1], 1e-9);
  EXPECT_EQ(result.adaptation["model.y"]["updates"], 2);
  EXPECT_EQ(result.adaptation["model.y"]["trend_moves"], 0);

  // Over a long ramp, the led model is nearer the gain of the samples it meets next than the fit.
  WriteRecordings(dir, 2000, Ramping, never);
  const std::string gain =
      "\n[adapt.y]\nmodels = model.y\nmodes = 0\ninterval = 100\nquarantine = 0\ndead_zone = 0\n";
  auto lagging = Build(dir, gain + "trend = 0\n");
  lagging->Run(1);
  auto leading = Build(dir, gain + "trend = 400\n");
  leading->Run(1);
  const double next = 2.0 + 0.001 * 2050;  // the gain mid-way through the next interval
  const double lag_error = std::abs(Weights(*lagging)[0] - next);
  EXPECT_GT(lag_error, 0.2);  // about four intervals behind
  EXPECT_LT(std::abs(Weights(*leading)[0] - next), lag_error / 4);
}

TEST(Adaptation, ATrendLeftAloneFadesAndMovesTheModelWithAnEvent) {
  test::TempDir dir;
  // The gain ramps up to sample 600 and holds after.
  WriteRecordings(
      dir, 3000, [](int k) { return (2.0 + 0.001 * std::min(k, 600)) * U(k) + 1.0; },
      [](int) { return false; });
  // (a dead zone of 50 healthy spreads: the level stops once its mean error is below ~0.025)
  auto chain = Build(
      dir,
      "\n[adapt.y]\nmodels = model.y\ninterval = 100\nquarantine = 0\ntrend = 300\ndead_zone = 50\n"
      "max_change = 100\ntolerance = 100\n");
  RunResult result;
  const auto events = EventsOf(*chain, dir, &result);
  EXPECT_GT(result.adaptation["model.y"]["trend_moves"].get<int>(), 0);
  bool logged = false;
  for (const auto& line : events)
    logged |= line.find(",adapt_trend,model.y,change=") != std::string::npos;
  EXPECT_TRUE(logged);
  // The lead fades once the level stops: the model ends near the held gain.
  EXPECT_NEAR(Weights(*chain)[0], 2.6, 0.01);
}

TEST(Adaptation, BadSectionsAreConfigErrorsNamingThem) {
  test::TempDir dir;
  WriteRecordings(dir, 100, Steeper, [](int) { return false; });
  static const PluginLoader loader = PluginLoader::BuiltIn();
  const auto error = [&](const std::string& extra) {
    return test::ConfigErrorOf([&] {
      Chain::Build(Config::FromText(std::string(kChain) + extra, "chain.ini", dir.path()), loader);
    });
  };
  EXPECT_THAT(error("\n[adapt.y]\nmodels = model.z\n"),
              HasSubstr("[adapt.y] models names 'model.z', which is not a [model.NAME] section"));
  EXPECT_THAT(error("\n[adapt.y]\nmodels = model.y\n[adapt.z]\nmodels = model.y\n"),
              HasSubstr("which [adapt.y] adapts already"));
  EXPECT_THAT(
      error("\n[adapt.y]\nmodels = model.y\ninterval = 5\n"),
      HasSubstr("[adapt.y] interval = 5 s is 5 samples of 1 s; an update needs at least 10"));
  EXPECT_THAT(error("\n[adapt.y]\nmodels = model.y\nintervall = 50\n"), HasSubstr("intervall"));
  EXPECT_THAT(error("\n[adapt.y]\nmodels = model.y\ncurvature = model.z\n"),
              HasSubstr("[adapt.y] curvature names 'model.z', which is not one of its models"));
  EXPECT_THAT(error("\n[adapt.y]\n"), HasSubstr("models"));

  // The envelope and the healthy spread come from the training data: without them, no adaptation.
  Build(dir, "");  // trains y.json
  std::string untrained = kChain;
  untrained = untrained.substr(0, untrained.find("[data.train]")) +
              untrained.substr(untrained.find("[model.y]"));
  auto chain = Chain::Build(
      Config::FromText(untrained + "\n[adapt.y]\nmodels = model.y\n", "chain.ini", dir.path()),
      loader);
  EXPECT_THAT(test::ConfigErrorOf([&] { chain->Ready(); }),
              HasSubstr("the chain needs its [train] section and data"));
}

}  // namespace
}  // namespace fdi
