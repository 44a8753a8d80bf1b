// What the paper's method costs (examples/ship/paper.ini): the Lemma-1 bounds on their own, and
// the whole chain against its plant. The goals: `box` at least 50 times faster than
// `vertices` at q = 10 hidden neurons, and the whole paper chain at least 1.5 million samples per
// second on one core.
//
// Bounds (detectors/lemma1_threshold/bounds.hpp, linked in from fdi_lemma1_threshold_builtin):
// BM_Box, BM_Vertices and BM_Exact time one call of lemma1::Bounder::Box, Vertices and Exact
// (tolerance 1e-6 and a budget of 100000 evaluations, the plugin's defaults) on a random network
// with 3 inputs, one hidden tanh layer of q = 5, 10 or 15 neurons and a linear output, perturbing
// one input by 10 % of its value, at 64 random inputs taken in turn. BM_ExactPaper times Exact per
// window on the trained paper network (read from the chain's model stage), at the window means of
// the test run's inputs as lemma1_threshold sees them (50-sample windows; the first, whose
// U_m[-25] tap is still filling, left out).
//
// Chain: the config of examples/ship/paper.ini and the three scenario files it names are copied
// into a temporary folder, the chain is built through a PluginLoader over the build tree's plugin
// folder (libfdi_NAME.so opened with Boost.DLL), trained once outside the timing, and BM_Chain
// runs Chain::Run over the 6900-sample test scenario per iteration, without trace or event
// output. BM_Plant is its peer: the same ship_propulsion plugin, made from the same [plant]
// section, Start and 6900 Plant::Step calls per iteration, so the share of the chain's time that
// is the plant is their ratio.
//
// All repetitions are interleaved in random order; main prints the medians, the ratios and the
// goals at the end.
//
//   paper_bench [--benchmark_repetitions=N] [--benchmark_filter=...] [other Google Benchmark flags]

#include <benchmark/benchmark.h>

#include "bench_support.hpp"
#include "bounds.hpp"
#include "temp_dir.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <iostream>
#include <iterator>
#include <memory>
#include <random>
#include <span>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "fdi/chain.hpp"
#include "fdi/channel.hpp"
#include "fdi/config.hpp"
#include "fdi/csv.hpp"
#include "fdi/loader.hpp"
#include "fdi/network_view.hpp"
#include "fdi/stage.hpp"

namespace {

namespace fs = std::filesystem;

constexpr int kRepetitions = 9;
constexpr int kInputs = 3;
constexpr int kPerturbed = 1;       // the perturbed input of the random networks
constexpr double kRelative = 0.10;  // perturbation radius, relative to the input's value
constexpr double kTolerance = 1e-6;
constexpr std::int64_t kMaxEvaluations = 100000;
constexpr int kPoints = 64;
constexpr int kWindow = 50;
constexpr int kNeurons[] = {5, 10, 15};

constexpr const char* kPlugins[] = {"ship_propulsion", "mlp", "difference", "lemma1_threshold",
                                    "adaptive_cusum"};

using fdi::test::TempDir;

template <typename... Values>
std::string Format(const char* format, Values... values) {
  char text[256];
  std::snprintf(text, sizeof text, format, values...);
  return text;
}

// Uniform numbers from std::mt19937_64 drawn by hand (not through the standard distributions,
// whose output differs between libraries), so the networks are the same everywhere.
class Draw {
 public:
  explicit Draw(std::uint64_t seed) : engine_(seed) {}
  double Uniform(double lo, double hi) {
    return lo + (hi - lo) * static_cast<double>(engine_() >> 11) * 0x1.0p-53;
  }

 private:
  std::mt19937_64 engine_;
};

// A network as the mlp plugin makes them: raw inputs in [0.5, 1.5] standardised (offset 1, scale
// 1 / 0.3), q tanh neurons with weights in [-2, 2] and biases in [-1, 1], a linear output with
// weights in [-1.5, 1.5], and an output scaling.
fdi::NetworkView RandomNetwork(int q, Draw& draw) {
  fdi::NetworkView net;
  for (int i = 0; i < kInputs; ++i) net.inputs.push_back("x" + std::to_string(i));
  net.outputs.push_back("y");
  net.input_offset = Eigen::VectorXd::Constant(kInputs, 1.0);
  net.input_scale = Eigen::VectorXd::Constant(kInputs, 1.0 / 0.3);
  fdi::DenseLayer hidden;
  hidden.weights.resize(q, kInputs);
  hidden.bias.resize(q);
  hidden.activation = fdi::Activation::kTanh;
  for (int j = 0; j < q; ++j) {
    hidden.bias[j] = draw.Uniform(-1.0, 1.0);
    for (int i = 0; i < kInputs; ++i) hidden.weights(j, i) = draw.Uniform(-2.0, 2.0);
  }
  fdi::DenseLayer out;
  out.weights.resize(1, q);
  out.bias.resize(1);
  out.activation = fdi::Activation::kIdentity;
  out.bias[0] = draw.Uniform(-1.0, 1.0);
  for (int j = 0; j < q; ++j) out.weights(0, j) = draw.Uniform(-1.5, 1.5);
  net.layers = {std::move(hidden), std::move(out)};
  net.output_offset = Eigen::VectorXd::Constant(1, draw.Uniform(-5.0, 5.0));
  net.output_scale = Eigen::VectorXd::Constant(1, draw.Uniform(0.2, 3.0));
  return net;
}

// Points at which a network is bounded: the inputs and the radius on the perturbed channel.
struct Points {
  std::vector<std::vector<double>> x;
  std::vector<double> radius;
  std::vector<std::int64_t> sample;  // window means: the window's last sample
};

Points RandomPoints(Draw& draw) {
  Points p;
  for (int k = 0; k < kPoints; ++k) {
    std::vector<double> x(kInputs);
    for (double& v : x) v = draw.Uniform(0.5, 1.5);
    p.radius.push_back(kRelative * std::abs(x[kPerturbed]));
    p.x.push_back(std::move(x));
  }
  return p;
}

enum class Method { kBox, kVertices, kExact };

// One bound per iteration, at the points in turn. For exact, the counter `evaluations` is the
// mean number of network evaluations per call.
void BM_Bound(benchmark::State& state, fdi::lemma1::Bounder* bounder, const Points* points,
              Method method) {
  const std::size_t n = points->x.size();
  std::size_t i = 0;
  std::int64_t evaluations = 0;
  fdi::lemma1::ExactStats stats;
  for (auto _ : state) {
    const double* x = points->x[i].data();
    const double* r = &points->radius[i];
    fdi::lemma1::Range range;
    switch (method) {
      case Method::kBox: range = bounder->Box(x, r); break;
      case Method::kVertices: range = bounder->Vertices(x, r); break;
      case Method::kExact:
        range = bounder->Exact(x, r, kTolerance, &stats, kMaxEvaluations);
        evaluations += stats.evaluations;
        break;
    }
    benchmark::DoNotOptimize(range);
    if (++i == n) i = 0;
  }
  if (method == Method::kExact) {
    state.counters["evaluations"] =
        benchmark::Counter(static_cast<double>(evaluations), benchmark::Counter::kAvgIterations);
  }
}

// What Exact does on average over the points (deterministic: the same every run).
struct ExactFigures {
  double mean_evaluations = 0.0;
  std::int64_t max_evaluations = 0;
  int not_converged = 0;
  double width_exact_over_box = 0.0;  // mean over the points of the widths' ratio
};

ExactFigures MeasureExact(fdi::lemma1::Bounder& bounder, const Points& points) {
  ExactFigures f;
  double width_ratio = 0.0;
  for (std::size_t i = 0; i < points.x.size(); ++i) {
    fdi::lemma1::ExactStats stats;
    const fdi::lemma1::Range e =
        bounder.Exact(points.x[i].data(), &points.radius[i], kTolerance, &stats, kMaxEvaluations);
    const fdi::lemma1::Range b = bounder.Box(points.x[i].data(), &points.radius[i]);
    f.mean_evaluations += static_cast<double>(stats.evaluations);
    f.max_evaluations = std::max(f.max_evaluations, stats.evaluations);
    if (!stats.converged) ++f.not_converged;
    width_ratio += b.hi > b.lo ? (e.hi - e.lo) / (b.hi - b.lo) : 1.0;
  }
  const auto n = static_cast<double>(points.x.size());
  f.mean_evaluations /= n;
  f.width_exact_over_box = width_ratio / n;
  return f;
}

// The window means of the network's inputs over a run of `plant` with `seed`, as lemma1_threshold
// takes them with window = hop = kWindow: one per window of samples [w kWindow, (w + 1) kWindow),
// the delayed taps (e.g. U_m[-25]) read `delay` samples back. Windows reaching before sample 0
// are left out. Also returns, per window, the radius kRelative * |mean| of `channel`.
Points WindowMeans(fdi::Plant& plant, std::uint64_t seed, const fdi::NetworkView& view,
                   int channel) {
  std::vector<std::string> names;
  for (const auto& decl : plant.outputs()) names.push_back(decl.name);
  std::vector<std::pair<int, int>> taps;  // plant output index, delay
  int longest = 0;
  for (const std::string& input : view.inputs) {
    const fdi::ChannelRef ref = fdi::ChannelRef::Parse(input, "the paper network's inputs");
    int index = -1;
    for (std::size_t i = 0; i < names.size(); ++i) {
      if (names[i] == ref.name) index = static_cast<int>(i);
    }
    if (index < 0) throw std::runtime_error("the plant has no channel " + ref.name);
    taps.emplace_back(index, ref.delay);
    longest = std::max(longest, ref.delay);
  }
  std::vector<std::vector<double>> samples;
  std::vector<double> out(names.size());
  plant.Start(seed);
  while (plant.Step(out)) samples.push_back(out);
  Points p;
  const auto n = static_cast<int>(samples.size());
  for (int begin = 0; begin + kWindow <= n; begin += kWindow) {
    if (begin < longest) continue;
    std::vector<double> mean(taps.size(), 0.0);
    for (int k = begin; k < begin + kWindow; ++k) {
      for (std::size_t i = 0; i < taps.size(); ++i) {
        const auto& [index, delay] = taps[i];
        mean[i] += samples[static_cast<std::size_t>(k - delay)][static_cast<std::size_t>(index)];
      }
    }
    for (double& v : mean) v /= kWindow;
    p.radius.push_back(kRelative * std::abs(mean[static_cast<std::size_t>(channel)]));
    p.x.push_back(std::move(mean));
    p.sample.push_back(begin + kWindow - 1);
  }
  return p;
}

// Checks that the window means are the ones the chain's threshold bounds: a run with traces,
// whose limits at the end of each window must be the exact range at those means, less the output
// there, widened by the calibrated margin. Returns the largest difference found.
double CheckWindowMeans(fdi::Chain& chain, std::uint64_t seed, fdi::lemma1::Bounder& bounder,
                        const Points& windows, const fs::path& dir) {
  const fdi::Stage* threshold = nullptr;
  for (const fdi::Stage* s : chain.stages()) {
    if (s->role() == fdi::Role::kThreshold) threshold = s;
  }
  if (threshold == nullptr) throw std::runtime_error("the paper chain has no threshold");
  const std::string section = threshold->section();
  const double margin = chain.calibration().at(section).at("margin").get<double>();
  const fs::path file = dir / "traces.csv";
  {
    fdi::CsvWriter traces(file, chain.channel_names());
    chain.Run(seed, fdi::RunOutputs{&traces, nullptr});
    traces.Close();
  }
  fdi::CsvReader reader(file);
  const int lo = reader.RequireColumn(section + ".lo", "paper_bench");
  const int hi = reader.RequireColumn(section + ".hi", "paper_bench");
  std::vector<double> row(reader.header().size());
  double worst = 0.0;
  std::size_t w = 0;
  for (std::int64_t k = 0; w < windows.x.size() && reader.Next(row); ++k) {
    if (k != windows.sample[w]) continue;
    const double* x = windows.x[w].data();
    const double y = bounder.Evaluate(x);
    const fdi::lemma1::Range r =
        bounder.Exact(x, &windows.radius[w], kTolerance, nullptr, kMaxEvaluations);
    const double a = r.lo - y - margin;
    const double b = r.hi - y + margin;
    const auto at = [&](int c) { return row[static_cast<std::size_t>(c)]; };
    const double d = std::max(std::abs(at(lo) - a), std::abs(at(hi) - b));
    if (!(d <= 1e-9 * (1.0 + std::abs(a) + std::abs(b)))) {
      throw std::runtime_error("at sample " + std::to_string(k) + " the chain's limits are " +
                               Format("[%.17g, %.17g]", at(lo), at(hi)) +
                               Format(", the window means here give [%.17g, %.17g]", a, b));
    }
    worst = std::max(worst, d);
    ++w;
  }
  if (w != windows.x.size()) throw std::runtime_error("the traces end before the last window");
  return worst;
}

// "1.23 us" or "456 ns" for seconds.
std::string Duration(double seconds) {
  const double ns = seconds * 1e9;
  return ns >= 1e4 ? Format("%.1f us", ns * 1e-3) : Format("%.0f ns", ns);
}

int Main(int argc, char** argv) {
  if (!fdi::bench::InitializeInterleaved(argc, argv, kRepetitions)) return 1;

  // The bound benchmarks' networks, one per q, and their points.
  Draw draw(20240611);
  std::vector<std::unique_ptr<fdi::lemma1::Bounder>> bounders;
  std::vector<Points> points;
  std::vector<ExactFigures> random_exact;
  for (const int q : kNeurons) {
    bounders.push_back(
        std::make_unique<fdi::lemma1::Bounder>(RandomNetwork(q, draw), 0, std::vector{kPerturbed}));
    points.push_back(RandomPoints(draw));
    random_exact.push_back(MeasureExact(*bounders.back(), points.back()));
  }

  // The paper chain, trained once.
  TempDir dir;
  const fs::path ini =
      fdi::bench::CopyConfig(fs::path(FDI_SHIP_EXAMPLES_FOR_BENCH) / "paper.ini", dir.path());
  fs::create_directories(dir.path() / "models");
  const fdi::Config config = fdi::Config::FromFile(ini);
  const fdi::PluginLoader loader({FDI_BUILD_PLUGIN_DIR_FOR_BENCH}, /*use_environment=*/false);
  std::unique_ptr<fdi::Chain> chain = fdi::Chain::Build(config, loader);
  std::ostringstream log;
  const std::vector<fdi::TrainReport> trained = chain->Train(log);
  chain->Ready();
  for (const char* name : kPlugins) {
    std::cout << name << ": " << loader.Open(name)->file().string() << "\n";
  }
  for (const auto& report : trained) {
    std::cout << "trained [" << report.section << "] on " << report.training_rows << " rows in "
              << Format("%.2f s", report.summary.seconds) << ", validation MSE "
              << Format("%.5g", report.summary.validation_mse) << " (" << report.summary.stop_reason
              << ")\n";
  }
  const std::uint64_t seed = chain->default_seed();
  const fdi::RunResult first = chain->Run(seed);
  const std::int64_t samples = first.metrics.samples;
  std::cout << "test run (seed " << seed << "): " << samples << " samples;";
  for (const auto& e : first.metrics.episodes) {
    std::cout << " " << e.fault << (e.detected ? " detected" : " not detected");
  }
  std::cout << "; " << first.metrics.false_alarms << " false alarms\n";

  // The trained network and the window means of the test run's inputs. The perturbed channel
  // (Y_m), the radius (10 %) and the window (50) are paper.ini's; CheckWindowMeans fails if the
  // chain's threshold bounds anything else.
  const fdi::NetworkView* view = nullptr;
  for (fdi::Stage* s : chain->stages()) {
    if (s->role() == fdi::Role::kModel) view = static_cast<fdi::Model*>(s)->network_view();
  }
  if (view == nullptr) throw std::runtime_error("the paper chain's model has no network view");
  int y_m = -1;
  for (int i = 0; i < view->input_size(); ++i) {
    if (view->inputs[static_cast<std::size_t>(i)] == "Y_m") y_m = i;
  }
  if (y_m < 0) throw std::runtime_error("the paper network does not read Y_m");
  fdi::Instance<fdi::Plant> plant = fdi::bench::MakePlant(loader, config);
  const Points windows = WindowMeans(*plant, seed, *view, y_m);
  fdi::lemma1::Bounder paper(*view, 0, {y_m});
  const ExactFigures paper_exact = MeasureExact(paper, windows);
  const double agreement = CheckWindowMeans(*chain, seed, paper, windows, dir.path());
  std::cout << "paper network: " << view->layers.front().bias.size() << " hidden neurons; "
            << windows.x.size() << " windows of " << kWindow << " samples; exact "
            << Format("%.1f", paper_exact.mean_evaluations) << " evaluations per window (max "
            << paper_exact.max_evaluations << ", " << paper_exact.not_converged
            << " not converged), width exact / box "
            << Format("%.3f", paper_exact.width_exact_over_box)
            << " (mean); the chain's limits agree to " << Format("%.1e", agreement) << "\n";
  for (std::size_t k = 0; k < std::size(kNeurons); ++k) {
    std::cout << "random network q = " << kNeurons[k] << ": exact "
              << Format("%.1f", random_exact[k].mean_evaluations)
              << " evaluations per call (mean over " << kPoints << " points, max "
              << random_exact[k].max_evaluations << ", " << random_exact[k].not_converged
              << " not converged), width exact / box "
              << Format("%.3f", random_exact[k].width_exact_over_box) << "\n";
  }
  std::cout << std::flush;

  const auto add = [](const std::string& name, auto function, auto... args) {
    return benchmark::RegisterBenchmark(name.c_str(), function, args...)
        ->UseRealTime()
        ->ReportAggregatesOnly(true)
        ->ComputeStatistics("min", &fdi::bench::Fastest);
  };
  for (std::size_t k = 0; k < std::size(kNeurons); ++k) {
    const std::string q = "/q:" + std::to_string(kNeurons[k]);
    add("BM_Box" + q, BM_Bound, bounders[k].get(), &points[k], Method::kBox)
        ->Unit(benchmark::kNanosecond);
    add("BM_Vertices" + q, BM_Bound, bounders[k].get(), &points[k], Method::kVertices)
        ->Unit(benchmark::kMicrosecond);
    add("BM_Exact" + q, BM_Bound, bounders[k].get(), &points[k], Method::kExact)
        ->Unit(benchmark::kNanosecond);
  }
  add("BM_ExactPaper", BM_Bound, &paper, &windows, Method::kExact)->Unit(benchmark::kNanosecond);
  add("BM_Chain", fdi::bench::BM_ChainRun, chain.get(), seed, samples)
      ->Unit(benchmark::kMillisecond);
  add("BM_Plant", fdi::bench::BM_Plant, plant.get(), seed, samples)->Unit(benchmark::kMillisecond);

  fdi::bench::MedianReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();

  // The summary, from the medians of the repetitions.
  std::cout << "\nsummary (medians of the repetitions):\n";
  for (const int q : kNeurons) {
    const std::string tail = "/q:" + std::to_string(q);
    const double box = reporter.Median("BM_Box" + tail);
    const double vertices = reporter.Median("BM_Vertices" + tail);
    const double exact = reporter.Median("BM_Exact" + tail);
    if (std::isnan(box) || std::isnan(vertices) || std::isnan(exact)) continue;
    std::cout << "q = " << q << ": box " << Duration(box) << ", vertices " << Duration(vertices)
              << ", exact " << Duration(exact) << " per call; vertices/box "
              << Format("%.1f", vertices / box) << ", exact/box " << Format("%.1f", exact / box)
              << "\n";
  }
  const double exact_paper = reporter.Median("BM_ExactPaper");
  if (!std::isnan(exact_paper)) {
    std::cout << "exact on the paper network: " << Duration(exact_paper) << " per window, "
              << Format("%.1f", paper_exact.mean_evaluations) << " evaluations per window (mean)"
              << "\n";
  }
  const double chain_s = reporter.Median("BM_Chain");
  const double plant_s = reporter.Median("BM_Plant");
  const auto per_second = [&](double s) { return static_cast<double>(samples) / s; };
  if (!std::isnan(chain_s)) {
    std::cout << Format("chain: %.3f M samples/s (%.1f ns/sample)\n", per_second(chain_s) * 1e-6,
                        chain_s * 1e9 / static_cast<double>(samples));
  }
  if (!std::isnan(plant_s)) {
    std::cout << Format("plant alone: %.3f M samples/s (%.1f ns/sample)\n",
                        per_second(plant_s) * 1e-6, plant_s * 1e9 / static_cast<double>(samples));
  }
  if (!std::isnan(chain_s) && !std::isnan(plant_s)) {
    std::cout << Format("chain/plant time = %.2f; the plant is %.0f %% of the chain's time\n",
                        chain_s / plant_s, 100.0 * plant_s / chain_s);
  }
  const double box10 = reporter.Median("BM_Box/q:10");
  const double vertices10 = reporter.Median("BM_Vertices/q:10");
  if (!std::isnan(box10) && !std::isnan(vertices10)) {
    const double ratio = vertices10 / box10;
    std::cout << "goal box at least 50 times faster than vertices at q = 10: "
              << (ratio >= 50.0 ? "met" : "NOT met") << Format(" (%.1f times)\n", ratio);
  }
  if (!std::isnan(chain_s)) {
    const double rate = per_second(chain_s);
    std::cout << "goal whole chain at least 1.5 M samples/s: "
              << (rate >= 1.5e6 ? "met" : "NOT met") << Format(" (%.3f M)\n", rate * 1e-6);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  return fdi::bench::Guarded("paper_bench", [&] { return Main(argc, argv); });
}
