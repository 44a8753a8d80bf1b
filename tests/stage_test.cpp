// What the role bases of stage.hpp own for their plugins: the label of a stage's messages, the
// slots of the channels it declares, its calibration state, the limits a threshold holds and the
// names of a model's network view. And the example code in the headers' comments: excerpts of
// files the build compiles, line for line (examples/out_of_tree_plugin/level_alarm.cpp is
// compiled into this test).

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <deque>
#include <filesystem>
#include <limits>
#include <optional>
#include <regex>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "fdi/error.hpp"
#include "fdi/params.hpp"
#include "fdi/stage.hpp"
#include "fdi_test_support.hpp"

namespace fdi {
namespace {

using ::testing::HasSubstr;

const double kNaN = std::numeric_limits<double>::quiet_NaN();

Params MakeParams(const std::string& section, const std::string& plugin) {
  static const ParamSchema schema;
  return Params(section, plugin, &schema, {});
}

// ---- who() and SectionLabel --------------------------------------------------------------------

// A detector reading a and b[-2], writing a and b - a; active while a > 0.
class Probe final : public ChangeDetector {
 public:
  explicit Probe(const Params& p)
      : ChangeDetector(p),
        a(DeclareInput("a")),
        b(DeclareInput("b[-2]")),
        x(DeclareOutput(section() + ".x")),
        y(DeclareOutput(section() + ".y")) {}

  const InputSlot a, b;
  const OutputSlot x, y;

 private:
  bool DoUpdate(std::span<const double> in, std::span<double> out) override {
    out[x] = in[a];
    out[y.index()] = in[b.index()] - in[a];
    return in[a] > 0.0;
  }
};

TEST(SectionLabel, NamesTheSectionAndThePlugin) {
  EXPECT_EQ(SectionLabel("threshold.speed", "lemma1_threshold"),
            "[threshold.speed] (plugin lemma1_threshold)");
  EXPECT_EQ(SectionLabel("train", ""), "[train]");
}

TEST(Stage, WhoNamesTheSectionAndThePlugin) {
  const Probe probe(MakeParams("detector.p", "probe"));
  EXPECT_EQ(probe.who(), "[detector.p] (plugin probe)");
}

// ---- Slots -------------------------------------------------------------------------------------

TEST(Stage, SlotsAreThePlacesOfTheDeclarations) {
  Probe probe(MakeParams("detector.p", "probe"));
  EXPECT_EQ(probe.a.index(), 0u);
  EXPECT_EQ(probe.b.index(), 1u);
  // Output 0 is the base's `active`.
  EXPECT_EQ(probe.x.index(), 1u);
  EXPECT_EQ(probe.y.index(), 2u);
  ASSERT_EQ(probe.outputs().size(), 3u);
  EXPECT_EQ(probe.outputs()[0].name, "detector.p.active");
  EXPECT_EQ(probe.outputs()[probe.x].name, "detector.p.x");
  EXPECT_EQ(probe.outputs()[probe.y].name, "detector.p.y");
  EXPECT_EQ(probe.inputs()[probe.b], (ChannelRef{"b", 2}));
}

TEST(Stage, SlotsIndexTheSpansTheHooksGet) {
  Probe probe(MakeParams("detector.p", "probe"));
  const std::vector<double> in{1.5, 4.0};
  std::vector<double> out(3, kNaN);
  EXPECT_TRUE(probe.Update(in, out));
  EXPECT_EQ(out, (std::vector<double>{1.0, 1.5, 2.5}));
  EXPECT_FALSE(probe.Update(std::vector<double>{-1.0, 1.0}, out));
  EXPECT_EQ(out, (std::vector<double>{0.0, -1.0, 2.0}));
}

// ---- Calibration -------------------------------------------------------------------------------

// A residual generator that passes x through and, when told to, calibrates: the count and sum of
// the values observed (at least one).
class Summing final : public ResidualGenerator {
 public:
  Summing(const Params& p, bool calibrates, bool held_out) : ResidualGenerator(p) {
    x_ = DeclareInput("x");
    out_ = DeclareOutput(section() + ".out");
    if (calibrates) {
      CalibrateOnFaultFreeData(held_out ? CalibrationRows::kHeldOut : CalibrationRows::kAll);
    }
  }

 private:
  void DoCompute(std::span<const double> in, std::span<double> out) override { out[out_] = in[x_]; }
  void DoObserveCalibration(std::span<const double> in) override {
    sum_ += in[x_];
    ++count_;
  }
  nlohmann::json DoFinishCalibration() override {
    if (count_ == 0) throw Error(who() + ": nothing observed.");
    return {{"count", count_}, {"sum", sum_}};
  }

  InputSlot x_;
  OutputSlot out_;
  double sum_ = 0.0;
  int count_ = 0;
};

void Observe(Stage& stage, const std::vector<double>& values) {
  for (const double v : values) stage.ObserveCalibration(std::span<const double>(&v, 1));
}

TEST(Stage, CalibrationIsEmptyUntilCalibrated) {
  Summing s(MakeParams("residual.s", "summing"), /*calibrates=*/true, /*held_out=*/false);
  EXPECT_TRUE(s.needs_calibration());
  EXPECT_TRUE(s.calibration().is_null());
  Observe(s, {1.0, 2.0, 3.5});
  EXPECT_TRUE(s.needs_calibration());
  EXPECT_TRUE(s.calibration().is_null());
  s.FinishCalibration();
  EXPECT_FALSE(s.needs_calibration());
  EXPECT_EQ(s.calibration(), (nlohmann::json{{"count", 3}, {"sum", 6.5}}));
  s.Reset();
  EXPECT_FALSE(s.needs_calibration());
  EXPECT_EQ(s.calibration(), (nlohmann::json{{"count", 3}, {"sum", 6.5}}));
}

TEST(Stage, FailedCalibrationLeavesTheStageUncalibrated) {
  Summing s(MakeParams("residual.s", "summing"), true, false);
  EXPECT_THAT(test::ErrorOf([&] { s.FinishCalibration(); }),
              HasSubstr("[residual.s] (plugin summing): nothing observed."));
  EXPECT_TRUE(s.needs_calibration());
  EXPECT_TRUE(s.calibration().is_null());
  Observe(s, {2.0});
  s.FinishCalibration();
  EXPECT_EQ(s.calibration(), (nlohmann::json{{"count", 1}, {"sum", 2.0}}));
}

TEST(Stage, AStageThatDoesNotCalibrateNeedsNoCalibration) {
  const Summing s(MakeParams("residual.s", "summing"), false, false);
  EXPECT_FALSE(s.needs_calibration());
  EXPECT_FALSE(s.calibrates_on_held_out());
  EXPECT_TRUE(s.calibration().is_null());
}

TEST(Stage, CalibratesOnHeldOutRowsWhenItSaysSo) {
  EXPECT_TRUE(Summing(MakeParams("residual.s", "summing"), true, true).calibrates_on_held_out());
  EXPECT_FALSE(Summing(MakeParams("residual.s", "summing"), true, false).calibrates_on_held_out());
}

// ---- Threshold limits --------------------------------------------------------------------------

// A threshold that returns, at each sample, the next of a script of optional limits, and writes
// the sample count into an output of its own.
class Scripted final : public Threshold {
 public:
  explicit Scripted(const Params& p) : Threshold(p), count(DeclareOutput(section() + ".count")) {}
  std::deque<std::optional<Limits>> script;
  const OutputSlot count;

 private:
  std::optional<Limits> DoEvaluate(std::span<const double> /*in*/, std::span<double> out) override {
    out[count] = ++samples_;
    const std::optional<Limits> next = script.front();
    script.pop_front();
    return next;
  }
  void DoReset() override { samples_ = 0; }
  int samples_ = 0;
};

struct Evaluated {
  bool fresh;
  double lo, hi, count;
  bool operator==(const Evaluated&) const = default;
};

Evaluated EvaluateOnce(Threshold& t) {
  std::vector<double> out(t.outputs().size(), kNaN);
  const bool fresh = t.Evaluate({}, out);
  return {fresh, out[0], out[1], out[2]};
}

TEST(Threshold, HoldsTheLastLimitsBetweenEvaluations) {
  Scripted t(MakeParams("threshold.s", "scripted"));
  EXPECT_EQ(t.outputs()[t.count].name, "threshold.s.count");
  EXPECT_EQ(t.count.index(), 2u);
  t.script = {std::nullopt, Limits{-1.0, 2.0}, std::nullopt,
              std::nullopt, Limits{-3.0, 4.0}, std::nullopt};
  const std::vector<Evaluated> expected{{false, 0.0, 0.0, 1},  {true, -1.0, 2.0, 2},
                                        {false, -1.0, 2.0, 3}, {false, -1.0, 2.0, 4},
                                        {true, -3.0, 4.0, 5},  {false, -3.0, 4.0, 6}};
  for (std::size_t k = 0; k < expected.size(); ++k) {
    EXPECT_EQ(EvaluateOnce(t), expected[k]) << "sample " << k;
  }
  EXPECT_EQ(t.limits().lo, -3.0);
  EXPECT_EQ(t.limits().hi, 4.0);
}

TEST(Threshold, ResetReturnsTheLimitsToZero) {
  Scripted t(MakeParams("threshold.s", "scripted"));
  t.script = {Limits{-1.0, 2.0}, std::nullopt};
  EvaluateOnce(t);
  t.Reset();
  EXPECT_EQ(EvaluateOnce(t), (Evaluated{false, 0.0, 0.0, 1}));
}

TEST(Threshold, EqualLimitsAreOrdered) {
  Scripted t(MakeParams("threshold.s", "scripted"));
  t.script = {Limits{1.5, 1.5}};
  EXPECT_EQ(EvaluateOnce(t), (Evaluated{true, 1.5, 1.5, 1}));
}

TEST(Threshold, RefusesLimitsWithLoAboveHiNamingTheStage) {
  Scripted t(MakeParams("threshold.s", "scripted"));
  t.script = {Limits{1.0, 2.0}, Limits{3.0, 1.0}, Limits{kNaN, 1.0}};
  EvaluateOnce(t);
  EXPECT_THAT(test::ErrorOf([&] { EvaluateOnce(t); }),
              HasSubstr("[threshold.s] (plugin scripted): limits lo = 3 and hi = 1 are not "
                        "ordered (lo must not exceed hi)."));
  EXPECT_EQ(t.limits().lo, 1.0);
  EXPECT_EQ(t.limits().hi, 2.0);
  const std::string nan = test::ErrorOf([&] { EvaluateOnce(t); });
  EXPECT_THAT(nan, HasSubstr("[threshold.s] (plugin scripted): limits lo = "));
  EXPECT_THAT(nan, HasSubstr(" and hi = 1 are not ordered"));
}

// ---- Network view ------------------------------------------------------------------------------

// y_hat = 2 x - u[-2] + 0.5, as a one-layer network once `trained`.
class Affine final : public Model {
 public:
  explicit Affine(const Params& p) : Model(p) {
    x_ = DeclareInput("x");
    u_ = DeclareInput("u[-2]");
    DeclareTarget("y");
    y_ = DeclareOutput("y_hat");
  }
  bool trained = false;

 private:
  void DoPredict(std::span<const double> in, std::span<double> out) override {
    out[y_] = 2.0 * in[x_] - in[u_] + 0.5;
  }
  bool DoNetworkView(NetworkView& view) const override {
    if (!trained) return false;
    view.input_offset = Eigen::VectorXd::Zero(2);
    view.input_scale = Eigen::VectorXd::Ones(2);
    view.output_offset = Eigen::VectorXd::Zero(1);
    view.output_scale = Eigen::VectorXd::Ones(1);
    Eigen::MatrixXd w(1, 2);
    w << 2.0, -1.0;
    view.layers = {DenseLayer{w, Eigen::VectorXd::Constant(1, 0.5), Activation::kIdentity}};
    return true;
  }
  InputSlot x_, u_;
  OutputSlot y_;
};

TEST(Model, TheNetworkViewIsNamedAfterTheModelsChannels) {
  Affine model(MakeParams("model.a", "affine"));
  EXPECT_EQ(model.network_view(), nullptr);
  model.trained = true;
  const NetworkView* view = model.network_view();
  ASSERT_NE(view, nullptr);
  EXPECT_EQ(view->inputs, (std::vector<std::string>{"x", "u[-2]"}));
  EXPECT_EQ(view->outputs, (std::vector<std::string>{"y_hat"}));
  Eigen::VectorXd x(2);
  x << 3.0, 1.0;
  std::vector<double> y(1);
  model.Predict(std::vector<double>{3.0, 1.0}, y);
  EXPECT_EQ(view->Evaluate(x)[0], 5.5);
  EXPECT_EQ(y[0], 5.5);
}

// ---- The example plugin, compiled in -----------------------------------------------------------

TEST(LevelAlarm, IsActiveWhileTheDistanceFromTheCenterExceedsTheLimit) {
  auto d = test::MakeStage<ChangeDetector>(
      "[detector.l]\nplugin = level_alarm\ninput = x\ncenter = 1\nlimit = 0.5\n", "detector.l");
  EXPECT_EQ(d->who(), "[detector.l] (plugin level_alarm)");
  ASSERT_EQ(d->outputs().size(), 2u);
  EXPECT_EQ(d->outputs()[1].name, "detector.l.distance");
  const auto step = [&](double x) {
    std::vector<double> out(2, kNaN);
    const bool active = d->Update(std::span<const double>(&x, 1), out);
    return std::make_pair(active, out);
  };
  EXPECT_EQ(step(1.25), std::make_pair(false, std::vector<double>{0.0, 0.25}));
  EXPECT_EQ(step(0.25), std::make_pair(true, std::vector<double>{1.0, 0.75}));
  EXPECT_EQ(step(1.5), std::make_pair(false, std::vector<double>{0.0, 0.5}));
  EXPECT_EQ(step(-2.0), std::make_pair(true, std::vector<double>{1.0, 3.0}));
}

// ---- Header examples ---------------------------------------------------------------------------

const std::filesystem::path kSource = FDI_SOURCE_DIR;

std::vector<std::string> Lines(const std::filesystem::path& file) {
  std::istringstream in(test::ReadText(file));
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

// An example in a header comment: code lines indented by three spaces after the comment marker
// (a bare marker is an empty line), with the file the prose before it names.
struct Example {
  std::string file;  // "" when the prose names none
  int line;          // of the header, from 1
  std::vector<std::string> code;
};

std::vector<Example> ExamplesIn(const std::vector<std::string>& header) {
  static const std::regex comment(R"(^\s*(///?)( .*)?$)");
  static const std::regex path(R"([\w./-]+\.(cpp|hpp))");
  std::vector<Example> examples;
  std::string prose;  // the comment text since the last example or code line
  for (std::size_t i = 0; i < header.size();) {
    std::smatch m;
    if (!std::regex_match(header[i], m, comment)) {
      prose.clear();
      ++i;
      continue;
    }
    const std::string text = m[2].str();
    if (text.rfind("    ", 0) != 0 && text.rfind("   ", 0) == 0) {
      Example e{"", static_cast<int>(i + 1), {}};
      for (auto p = std::sregex_iterator(prose.begin(), prose.end(), path);
           p != std::sregex_iterator(); ++p) {
        e.file = p->str();
      }
      for (; i < header.size() && std::regex_match(header[i], m, comment); ++i) {
        const std::string t = m[2].str();
        if (t.empty()) {
          e.code.emplace_back();
        } else if (t.rfind("   ", 0) == 0) {
          e.code.push_back(t.substr(3));
        } else {
          break;
        }
      }
      while (!e.code.empty() && e.code.back().empty()) e.code.pop_back();
      examples.push_back(std::move(e));
      prose.clear();
      continue;
    }
    prose += text;
    ++i;
  }
  return examples;
}

// Whether `code` appears in `source` line for line, every line with the same indentation added.
bool IsExcerpt(const std::vector<std::string>& code, const std::vector<std::string>& source) {
  for (std::size_t at = 0; at + code.size() <= source.size(); ++at) {
    const std::string& first = source[at];
    if (first.size() < code[0].size()) continue;
    const std::size_t indent = first.size() - code[0].size();
    if (first.find_first_not_of(' ') < indent) continue;
    bool same = true;
    for (std::size_t k = 0; k < code.size() && same; ++k) {
      const std::string& s = source[at + k];
      same = code[k].empty() ? s.empty() : s == std::string(indent, ' ') + code[k];
    }
    if (same) return true;
  }
  return false;
}

TEST(HeaderExamples, AreExcerptsOfFilesTheBuildCompiles) {
  // Every example in these headers is an excerpt; in the others, those whose prose names a file.
  const std::vector<std::string> all_excerpts{"plugin.hpp", "params.hpp", "config.hpp"};
  int checked = 0;
  for (const auto& entry : std::filesystem::directory_iterator(kSource / "framework/include/fdi")) {
    const std::string name = entry.path().filename().string();
    const bool must =
        std::find(all_excerpts.begin(), all_excerpts.end(), name) != all_excerpts.end();
    for (const Example& e : ExamplesIn(Lines(entry.path()))) {
      if (e.file.empty()) {
        EXPECT_FALSE(must) << name << ":" << e.line << ": an example that names no source file";
        continue;
      }
      ASSERT_TRUE(std::filesystem::exists(kSource / e.file))
          << name << ":" << e.line << ": " << e.file;
      EXPECT_TRUE(IsExcerpt(e.code, Lines(kSource / e.file)))
          << name << ":" << e.line << ": the example is not a verbatim excerpt of " << e.file;
      ++checked;
    }
  }
  EXPECT_GE(checked, 3);  // the class and registration in plugin.hpp, DeclareParams in params.hpp
}

TEST(HeaderExamples, AnExcerptMustMatchLineForLine) {
  const std::vector<std::string> source{"namespace {", "  int f() {", "    return 1;", "  }", "}"};
  EXPECT_TRUE(IsExcerpt({"int f() {", "  return 1;", "}"}, source));
  EXPECT_FALSE(IsExcerpt({"int f() {", "  return 2;", "}"}, source));
  EXPECT_FALSE(IsExcerpt({"int f() {", "return 1;", "}"}, source));
  const std::vector<Example> examples =
      ExamplesIn({"// Some prose, from a/b.cpp:", "//", "//   int f() {", "//", "//     return 1;",
                  "//   }", "//", "// More prose.", "int x;", "/// Math:", "///   y = 2 x"});
  ASSERT_EQ(examples.size(), 2u);
  EXPECT_EQ(examples[0].file, "a/b.cpp");
  EXPECT_EQ(examples[0].code, (std::vector<std::string>{"int f() {", "", "  return 1;", "}"}));
  EXPECT_EQ(examples[1].file, "");
}

}  // namespace
}  // namespace fdi
