// Full chains of the five first plugins (compiled in) on synthetic recordings whose detection
// delays, false alarms and blind times are computed by hand in the comments.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <sstream>
#include <tuple>

#include "fdi/chain.hpp"
#include "fdi/config.hpp"
#include "fdi/csv.hpp"
#include "fdi/error.hpp"
#include "fdi/run.hpp"
#include "fdi/run_folder.hpp"
#include "fdi_test_support.hpp"

namespace fdi {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

// u cycles 0..9; y = 2 u + 1 exactly. In test.csv, y carries a spike of +1.95 at k = 50 (not a
// fault: a false alarm for the detectors) and a bias of +0.45 for k in [100, 150) (fault `bias`).
// The gate channel d is 10 for k in [48, 50), else 0.
void WriteRecordings(const test::TempDir& dir) {
  std::ostringstream train, test;
  train << "t,u,y,d\n";
  test << "t,u,y,d,fault_bias\n";
  for (int k = 0; k < 200; ++k) train << k << "," << k % 10 << "," << 2 * (k % 10) + 1 << ",0\n";
  for (int k = 0; k < 300; ++k) {
    const bool fault = k >= 100 && k < 150;
    const double y = 2.0 * (k % 10) + 1.0 + (k == 50 ? 1.95 : 0.0) + (fault ? 0.45 : 0.0);
    test << k << "," << k % 10 << "," << y << "," << (k >= 48 && k < 50 ? 10 : 0) << ","
         << (fault ? 1 : 0) << "\n";
  }
  test::WriteText(dir / "train.csv", train.str());
  test::WriteText(dir / "test.csv", test.str());
}

const char* const kCommon = R"(
[plant]
plugin = csv_replay
file = test.csv

[data.train]
plugin = csv_replay
file = train.csv

[train]
data = data.train
validation_fraction = 0.25

[model.y]
plugin = linear
inputs = u
target = y
output = y_hat
file = y.json

[run]
grace = 10
)";

std::unique_ptr<Chain> Build(const test::TempDir& dir, const std::string& extra) {
  static const PluginLoader loader = PluginLoader::BuiltIn();
  auto chain =
      Chain::Build(Config::FromText(std::string(kCommon) + extra, "chain.ini", dir.path()), loader);
  std::ostringstream log;
  chain->Train(log);
  return chain;
}

const char* const kLimits = R"(
[residual.y]
plugin = difference
measured = y
estimate = y_hat
output = r
window = 5

[threshold.y]
plugin = fixed_threshold
lo = -0.2
hi = 0.2

[test.limits]
residual = r
threshold = threshold.y
faults = bias
)";

TEST(Chain, LimitsOnWindowedResidualGiveHandComputedDelayAndFalseAlarms) {
  test::TempDir dir;
  WriteRecordings(dir);
  auto chain = Build(dir, kLimits);
  const MetricsSummary m = chain->Run(1).metrics;
  // Spike: the 5-sample mean is 1.95/5 = 0.39 > 0.2 for k = 50..54: one false alarm.
  // Fault: means 0.09, 0.18, 0.27 at k = 100, 101, 102: detected at 102, delay 2 s.
  // After the fault the means are 0.36, 0.27, 0.18 at k = 150..152: off at 152, in the grace.
  ASSERT_EQ(m.episodes.size(), 1u);
  EXPECT_EQ(m.episodes[0].fault, "bias");
  EXPECT_DOUBLE_EQ(m.episodes[0].start_s, 100.0);
  EXPECT_DOUBLE_EQ(m.episodes[0].end_s, 150.0);
  EXPECT_TRUE(m.episodes[0].detected);
  EXPECT_DOUBLE_EQ(m.episodes[0].delay_s, 2.0);
  EXPECT_EQ(m.episodes[0].isolated_as, "bias");
  EXPECT_EQ(m.alarms, 2);
  EXPECT_EQ(m.false_alarms, 1);
  // Fault-free: k < 100 and k >= 160 (grace 10 s after the end at 150): 100 + 140 = 240 s.
  EXPECT_DOUBLE_EQ(m.fault_free_s, 240.0);
  EXPECT_DOUBLE_EQ(m.false_alarms_per_hour, 1.0 / (240.0 / 3600.0));
  EXPECT_DOUBLE_EQ(m.alarm_time_fault_free_s, 5.0);
  EXPECT_EQ(m.samples, 300);
  EXPECT_DOUBLE_EQ(m.blind_time_s, 0.0);
}

TEST(Chain, CusumOnRawResidualGivesHandComputedDelayAndAlarmTime) {
  test::TempDir dir;
  WriteRecordings(dir);
  auto chain = Build(dir, R"(
[residual.y]
plugin = difference
measured = y
estimate = y_hat
output = r

[detector.cusum]
plugin = two_sided_cusum
input = r
target = 0
drift = 0.1
threshold = 1

[test.cusum]
residual = r
detector = detector.cusum
faults = bias
)");
  const MetricsSummary m = chain->Run(1).metrics;
  // Spike: g+ = 1.85 at k = 50, then -0.1 a sample: above 1 for k = 50..58 (9 s, one alarm).
  // Fault: g+ grows 0.35 a sample: 0.35, 0.70, 1.05 at k = 100..102: detected, delay 2 s.
  // g+ reaches 50 * 0.35 = 17.5 and falls 0.1 a sample: on to the end (k = 299); fault-free from
  // k = 160: 140 s more in alarm, no new rising edge.
  ASSERT_EQ(m.episodes.size(), 1u);
  EXPECT_TRUE(m.episodes[0].detected);
  EXPECT_DOUBLE_EQ(m.episodes[0].delay_s, 2.0);
  EXPECT_EQ(m.false_alarms, 1);
  EXPECT_EQ(m.alarms, 2);
  EXPECT_DOUBLE_EQ(m.alarm_time_fault_free_s, 9.0 + 140.0);
}

TEST(Chain, GateSuspendsTheTestAndCountsBlindTime) {
  test::TempDir dir;
  WriteRecordings(dir);
  std::string stages = kLimits;
  stages.replace(stages.find("faults = bias"), 13, "faults = bias\ngates = detector.gate");
  auto chain = Build(dir, stages + R"(
[detector.gate]
plugin = two_sided_cusum
input = d
target = 0
drift = 5
threshold = 1
)");
  test::TempDir out;
  const MetricsSummary m = RunToFolder(*chain, out / "run", false, 1).metrics;
  // Gate: g+ = 5, 10, 5, 0 at k = 48..51: closed for k = 48..50, 3 s blind. The spike's window
  // means exceed 0.2 for k = 50..54; k = 50 is blind, so the alarm is on for k = 51..54.
  EXPECT_DOUBLE_EQ(m.blind_time_s, 3.0);
  EXPECT_EQ(m.false_alarms, 1);
  EXPECT_DOUBLE_EQ(m.alarm_time_fault_free_s, 4.0);
  EXPECT_DOUBLE_EQ(m.episodes.at(0).delay_s, 2.0);
  const std::string events = test::ReadText(out / "run" / "events.csv");
  EXPECT_THAT(events, HasSubstr("48,48,gate_closed,decision,\n"));
  EXPECT_THAT(events, HasSubstr("51,51,gate_open,decision,\n"));
  // Both excursions are above hi: the alarms go up.
  EXPECT_THAT(events, HasSubstr("51,51,alarm_on,test.limits,up\n"));
  EXPECT_THAT(events, HasSubstr("55,55,alarm_off,test.limits,\n"));
  EXPECT_THAT(events,
              HasSubstr("102,102,alarm_on,test.limits,up\n102,102,isolated,decision,bias\n"));
}

TEST(Chain, DelayedTapReadsTheValueThatManySamplesAgo) {
  test::TempDir dir;
  WriteRecordings(dir);
  auto chain = Build(dir, R"(
[residual.lag]
plugin = difference
measured = u
estimate = u[-3]
output = lag
)");
  EXPECT_EQ(chain->warmup_samples(), 3);
  test::TempDir out;
  const MetricsSummary m = RunToFolder(*chain, out / "run", false, 1).metrics;
  EXPECT_DOUBLE_EQ(m.warmup_s, 3.0);
  CsvReader traces(out / "run" / "traces.csv");
  const int t = traces.RequireColumn("t", "test");
  const int lag = traces.RequireColumn("lag", "test");
  std::vector<double> row(traces.header().size());
  int k = 0;
  for (; traces.Next(row); ++k) {
    EXPECT_DOUBLE_EQ(row[static_cast<std::size_t>(t)], k);
    // u_k - u_{k-3}, with the first sample standing in before the start.
    const int before = std::max(k - 3, 0);
    EXPECT_DOUBLE_EQ(row[static_cast<std::size_t>(lag)], (k % 10) - (before % 10)) << "k = " << k;
  }
  EXPECT_EQ(k, 300);
}

// A moving mean of u_k - u_{k-3} over 4 samples, read from the traces at k = 3..6: with the restart
// at the end of the warm-up it averages real differences only; without, the samples of the
// warm-up (where the first sample stands in for the delayed one) stay in its window.
std::vector<double> MeanOfLagAfterWarmup(const std::string& run_section) {
  test::TempDir dir;
  WriteRecordings(dir);
  auto chain = Build(dir, R"(
[residual.lag]
plugin = difference
measured = u
estimate = u[-3]
output = lag
window = 4
)" + run_section);
  test::TempDir out;
  RunToFolder(*chain, out / "run", false, 1);
  CsvReader traces(out / "run" / "traces.csv");
  const int lag = traces.RequireColumn("lag", "test");
  std::vector<double> row(traces.header().size()), means;
  for (int k = 0; traces.Next(row) && k < 7; ++k) {
    if (k >= 3) means.push_back(row[static_cast<std::size_t>(lag)]);
  }
  return means;
}

TEST(Chain, StagesRestartWhenTheWarmupEnds) {
  // u = k % 10, so u_k - u_{k-3} = 3 for k = 3..9; during the warm-up it is k - 0.
  const std::vector<double> restarted = MeanOfLagAfterWarmup("");
  EXPECT_EQ(restarted, (std::vector<double>{3.0, 3.0, 3.0, 3.0}));
  const std::vector<double> carried = MeanOfLagAfterWarmup("[run]\nrestart_after_warmup = false\n");
  // k = 3: mean of 0, 1, 2, 3; k = 4: of 1, 2, 3, 3; k = 5: of 2, 3, 3, 3; k = 6: all 3.
  EXPECT_EQ(carried, (std::vector<double>{1.5, 2.25, 2.75, 3.0}));
}

TEST(Chain, StagesRunAfterTheWritersOfWhatTheyReadWhateverTheConfigOrder) {
  test::TempDir dir;
  WriteRecordings(dir);
  auto chain = Build(dir, R"(
[residual.second]
plugin = difference
measured = first
estimate = y_hat
output = second

[residual.first]
plugin = difference
measured = y
estimate = y_hat
output = first
)");
  std::vector<std::string> order;
  for (const Stage* s : chain->stages()) order.push_back(s->section());
  EXPECT_EQ(order, (std::vector<std::string>{"model.y", "residual.first", "residual.second"}));
}

std::string BuildError(const std::string& extra) {
  test::TempDir dir;
  WriteRecordings(dir);
  return test::ConfigErrorOf([&] { Build(dir, extra); });
}

TEST(Chain, CycleIsRefused) {
  EXPECT_THAT(BuildError(R"(
[residual.a]
plugin = difference
measured = b
estimate = y
output = a

[residual.b]
plugin = difference
measured = a
estimate = y
output = b
)"),
              HasSubstr("the stages [residual.a], [residual.b] read each other's channels in a "
                        "cycle"));
}

TEST(Chain, MissingChannelNamesTheStageAndListsTheChannels) {
  EXPECT_THAT(BuildError("[residual.a]\nplugin = difference\nmeasured = U_m\nestimate = y_hat\n"
                         "output = a\n"),
              HasSubstr("[residual.a] (plugin difference) reads channel 'U_m', which nothing in "
                        "the chain writes. The channels are: t, u, y, d, fault_bias, y_hat, a."));
}

TEST(Chain, AChannelHasOneWriter) {
  EXPECT_THAT(BuildError("[residual.a]\nplugin = difference\nmeasured = y\nestimate = y_hat\n"
                         "output = u\n"),
              HasSubstr("[residual.a] (plugin difference) writes channel 'u', which [plant] "
                        "(plugin csv_replay) writes already"));
}

TEST(Chain, UnknownSectionSuggestsTheNearest) {
  EXPECT_THAT(BuildError("[modle.z]\nplugin = linear\n"), HasSubstr("unknown section [modle.z]"));
  EXPECT_THAT(BuildError("[modle.z]\nplugin = linear\n"), HasSubstr("did you mean [model.z]?"));
}

TEST(Chain, ATestNeedsExactlyOneJudge) {
  EXPECT_THAT(BuildError("[test.x]\nresidual = y\n"),
              HasSubstr("[test.x] needs exactly one of 'threshold = [threshold.NAME]' and "
                        "'detector = [detector.NAME]'"));
}

TEST(Chain, ATestNamesSectionsOfTheRightRole) {
  EXPECT_THAT(BuildError("[test.x]\nresidual = y\nthreshold = model.y\n"),
              HasSubstr("names [model.y], which is a model, not a threshold"));
}

TEST(Chain, SameSeedGivesTheSameBytes) {
  test::TempDir dir;
  WriteRecordings(dir);
  auto chain = Build(dir, kLimits);
  test::TempDir out;
  RunToFolder(*chain, out / "a", false, 7);
  RunToFolder(*chain, out / "b", false, 7);
  EXPECT_EQ(test::ReadText(out / "a" / "traces.csv"), test::ReadText(out / "b" / "traces.csv"));
  EXPECT_EQ(test::ReadText(out / "a" / "events.csv"), test::ReadText(out / "b" / "events.csv"));
}

// A recording with gaps, replayed with missing = skip: y(k) = 2 u(k - 2) + 1 with u cycling 0..6,
// one value missing from train.csv at row 50 and from test.csv at row 100. A model reading u[-2]
// fits the relation exactly only if no training row reaches across the gap; after the gap in the
// run its delayed read repeats the first sample after it, and the warm-up starts again.
TEST(Chain, AfterAGapTheChainStartsItsWarmUpAndDelayedReadsAfresh) {
  test::TempDir dir;
  const auto u = [](int k) { return k % 7; };
  for (const auto& [name, rows, hole] :
       {std::tuple{"train.csv", 200, 50}, {"test.csv", 150, 100}}) {
    std::ostringstream csv;
    csv << "t,u,y\n";
    for (int k = 0; k < rows; ++k) {
      const int delayed = u(std::max(k - 2, 0));
      csv << k << "," << u(k) << ",";
      if (k != hole) csv << 2 * delayed + 1;
      csv << "\n";
    }
    test::WriteText(dir / name, csv.str());
  }
  static const PluginLoader loader = PluginLoader::BuiltIn();
  auto chain = Chain::Build(Config::FromText(R"(
[plant]
plugin = csv_replay
file = test.csv
missing = skip

[data.train]
plugin = csv_replay
file = train.csv
missing = skip

[train]
data = data.train
validation_fraction = 0

[model.y]
plugin = linear
inputs = u[-2]
target = y
output = y_hat
file = y.json
)",
                                             "chain.ini", dir.path()),
                            loader);
  std::ostringstream log;
  chain->Train(log);
  test::TempDir out;
  const MetricsSummary m = RunToFolder(*chain, out / "run", false, 1).metrics;
  // Trained on rows whose delays stay within their segment: exact.
  for (Stage* stage : chain->stages()) {
    if (stage->section() != "model.y") continue;
    const auto& layer = static_cast<const Model&>(*stage).network_view()->layers.back();
    const auto& view = *static_cast<const Model&>(*stage).network_view();
    // y = s (w (u - o_in) / s_in + b) + o: the slope and the intercept in channel units.
    const double slope = view.output_scale[0] * layer.weights(0, 0) / view.input_scale[0];
    const double intercept =
        view.output_offset[0] + view.output_scale[0] * layer.bias[0] - slope * view.input_offset[0];
    EXPECT_NEAR(slope, 2.0, 1e-9);
    EXPECT_NEAR(intercept, 1.0, 1e-9);
  }
  // Two warm-ups of two samples: at the start and after the gap.
  EXPECT_EQ(m.samples, 149);
  EXPECT_EQ(m.warmup_s, 4.0);
  EXPECT_THAT(test::ReadText(out / "run" / "events.csv"),
              HasSubstr("100,101,gap,plant,1 sample missing; warm-up restarts"));
  // In the traces: t jumps over the missing row; y_hat after the gap reads u from after it.
  std::istringstream traces(test::ReadText(out / "run" / "traces.csv"));
  std::string line;
  std::getline(traces, line);
  EXPECT_THAT(line, HasSubstr("t,u,y,y_hat"));
  std::vector<std::vector<double>> rows;
  while (std::getline(traces, line)) {
    std::vector<double> row;
    std::istringstream fields(line);
    for (std::string field; std::getline(fields, field, ',');) row.push_back(std::stod(field));
    rows.push_back(row);
  }
  ASSERT_EQ(rows.size(), 149u);
  EXPECT_EQ(rows[99][0], 99.0);
  EXPECT_EQ(rows[100][0], 101.0);
  EXPECT_NEAR(rows[100][3], 2 * u(101) + 1, 1e-9);  // u[-2] repeats the segment's first sample
  EXPECT_NEAR(rows[101][3], 2 * u(101) + 1, 1e-9);
  EXPECT_NEAR(rows[102][3], 2 * u(101) + 1, 1e-9);  // 103 reads 101
  EXPECT_NEAR(rows[103][3], 2 * u(102) + 1, 1e-9);
  // The next run starts from its first sample again, not from the last run's gap.
  const MetricsSummary again = RunToFolder(*chain, out / "again", false, 1).metrics;
  EXPECT_EQ(again.warmup_s, 4.0);
  EXPECT_EQ(test::ReadText(out / "again" / "traces.csv"),
            test::ReadText(out / "run" / "traces.csv"));
}

TEST(Chain, RunFolderIsNeverOverwrittenSilently) {
  test::TempDir dir;
  WriteRecordings(dir);
  auto chain = Build(dir, kLimits);
  test::TempDir out;
  RunToFolder(*chain, out / "run", false, 1);
  test::WriteText(out / "run" / "mine.txt", "keep");
  EXPECT_THROW(RunToFolder(*chain, out / "run", false, 1), ConfigError);
  EXPECT_EQ(test::ReadText(out / "run" / "mine.txt"), "keep");
  RunToFolder(*chain, out / "run", true, 1);
  EXPECT_FALSE(fs::exists(out / "run" / "mine.txt"));
  EXPECT_TRUE(fs::exists(out / "run" / "summary.json"));
}

TEST(Chain, SummaryHoldsMetricsConfigPluginsAndSeed) {
  test::TempDir dir;
  WriteRecordings(dir);
  auto chain = Build(dir, kLimits);
  test::TempDir out;
  RunToFolder(*chain, out / "run", false, 5);
  const auto summary = nlohmann::json::parse(test::ReadText(out / "run" / "summary.json"));
  for (const char* key : {"episodes", "false_alarms", "false_alarms_per_hour", "blind_time_s",
                          "samples", "seconds_per_sample", "config", "plugins", "seed"}) {
    EXPECT_TRUE(summary.contains(key)) << key;
  }
  EXPECT_EQ(summary["seed"], 5);
  EXPECT_EQ(summary["episodes"][0]["fault"], "bias");
  EXPECT_EQ(summary["episodes"][0]["delay_s"], 2.0);
  EXPECT_EQ(summary["config"]["residual.y"]["window"], "5");
  EXPECT_EQ(summary["config"]["run"]["grace"], "10");
  EXPECT_EQ(summary["plugins"][0]["name"], "csv_replay");
  // The resolved config reads back into a chain that gives the same result.
  const auto resolved = Config::FromFile(out / "run" / "config.ini");
  EXPECT_EQ(resolved.Value("residual.y", "window"), "5");
  EXPECT_EQ(resolved.Value("threshold.y", "hi"), "0.2");
}

TEST(Chain, AnUntrainedModelWithoutFileTellsToTrain) {
  test::TempDir dir;
  WriteRecordings(dir);
  static const PluginLoader loader = PluginLoader::BuiltIn();
  auto chain = Chain::Build(
      Config::FromText(std::string(kCommon) + kLimits, "chain.ini", dir.path()), loader);
  try {
    chain->Run(1);
    FAIL() << "no ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_THAT(e.what(), HasSubstr("model file '" + (dir / "y.json").string() +
                                    "' does not exist; run `fdi train CONFIG` first"));
  }
}

// The events of kLimits plus a second test, `wide` (band 0.3), on the same residual, listing
// `wide_faults`.
std::string EventsWithWideTest(const std::string& wide_faults, const std::string& extra = "") {
  test::TempDir dir;
  WriteRecordings(dir);
  auto chain = Build(dir, std::string(kLimits) + R"(
[threshold.wide]
plugin = fixed_threshold
lo = -0.3
hi = 0.3

[test.wide]
residual = r
threshold = threshold.wide
faults = )" + wide_faults + "\n" +
                              extra);
  test::TempDir out;
  RunToFolder(*chain, out / "run", false, 1);
  return test::ReadText(out / "run" / "events.csv");
}

TEST(Chain, IsolationPicksTheMostSpecificSignature) {
  // Fault `bias` sets off both tests, fault `spike` only `wide`.
  const std::string events = EventsWithWideTest("bias spike");
  // Spike (means 0.39 for k = 50..54): both tests alarm: only `bias` has both -> bias.
  // Fault: limits alarms at 102 (0.27 > 0.2) alone -> bias (the only class with `limits`);
  // wide joins at 103 (0.36 > 0.3) -> still bias.
  EXPECT_THAT(events, HasSubstr("50,50,isolated,decision,bias\n"));
  EXPECT_THAT(events, HasSubstr("102,102,isolated,decision,bias\n"));
  // After the fault, means 0.36, 0.27: limits and wide at 150 (bias), limits alone at 151.
  // With wide alone (never here) the answer would be `spike`, the more specific class.
  EXPECT_THAT(events, ::testing::Not(HasSubstr("unknown")));
}

TEST(Chain, AnAlarmPatternNoFaultExplainsIsIsolatedAsUnknown) {
  // test.limits lists only `bias`, test.wide only `spike`: when both alarm, no fault explains it.
  const std::string events = EventsWithWideTest("spike");
  // Spike: the 5-sample means are 0.39 for k = 50..54, above both bands at once: unknown.
  EXPECT_THAT(events, HasSubstr("50,50,isolated,decision,unknown\n"));
  // Fault: 0.27 at k = 102 sets off limits alone (bias); 0.36 at 103 adds wide: unknown.
  EXPECT_THAT(events, HasSubstr("102,102,isolated,decision,bias\n"));
  EXPECT_THAT(events, HasSubstr("103,103,isolated,decision,unknown\n"));
}

TEST(Chain, AnIsolationWindowIsolatesOnTheAlarmsOfItsWholeSpan) {
  // As above, but isolated 5 s after the first alarm: the fault's limits alarm (102) and wide's
  // (103) are judged together, so the early `bias` of 102 is not given.
  const std::string events = EventsWithWideTest("spike", "\n[decision]\nisolation_window = 5\n");
  EXPECT_THAT(events, HasSubstr("55,55,isolated,decision,unknown\n"));
  EXPECT_THAT(events, HasSubstr("107,107,isolated,decision,unknown\n"));
  EXPECT_THAT(events, ::testing::Not(HasSubstr("isolated,decision,bias")));
  test::TempDir dir;
  WriteRecordings(dir);
  static const PluginLoader loader = PluginLoader::BuiltIn();
  EXPECT_THAT(test::ConfigErrorOf([&] {
                Chain::Build(Config::FromText(std::string(kCommon) + kLimits +
                                                  "[decision]\nisolation_windw = 5\n",
                                              "chain.ini", dir.path()),
                             loader);
              }),
              HasSubstr("has no key 'isolation_windw'"));
}

TEST(Chain, EitherSignNamesOnlyFaultsTheTestsList) {
  test::TempDir dir;
  WriteRecordings(dir);
  static const PluginLoader loader = PluginLoader::BuiltIn();
  const auto build = [&](const std::string& decision) {
    Chain::Build(
        Config::FromText(std::string(kCommon) + kLimits + decision, "chain.ini", dir.path()),
        loader);
  };
  EXPECT_NO_THROW(build("[decision]\neither_sign = bias\n"));
  EXPECT_THAT(test::ConfigErrorOf([&] { build("[decision]\neither_sign = bias drift\n"); }),
              HasSubstr("chain.ini:"));
  EXPECT_THAT(test::ConfigErrorOf([&] { build("[decision]\neither_sign = bias drift\n"); }),
              HasSubstr("[decision] either_sign names 'drift', which no [test.NAME] lists in its "
                        "faults."));
}

// The chain of kCommon + kLimits written in code, key by key.
Config LimitsChainInCode(const fs::path& dir) {
  Config c("in-code", dir);
  c.Add("plant", "plugin", "csv_replay").Add("plant", "file", "test.csv");
  c.Add("data.train", "plugin", "csv_replay").Add("data.train", "file", "train.csv");
  c.Add("train", "data", "data.train").Add("train", "validation_fraction", "0.25");
  c.Add("model.y", "plugin", "linear").Add("model.y", "inputs", "u");
  c.Add("model.y", "target", "y").Add("model.y", "output", "y_hat");
  c.Add("model.y", "file", "y.json");
  c.Add("run", "grace", "10");
  c.Add("residual.y", "plugin", "difference").Add("residual.y", "measured", "y");
  c.Add("residual.y", "estimate", "y_hat").Add("residual.y", "output", "r");
  c.Add("residual.y", "window", "5");
  c.Add("threshold.y", "plugin", "fixed_threshold").Add("threshold.y", "lo", "-0.2");
  c.Add("threshold.y", "hi", "0.2");
  c.Add("test.limits", "residual", "r").Add("test.limits", "threshold", "threshold.y");
  c.Add("test.limits", "faults", "bias");
  return c;
}

TEST(Chain, AConfigWrittenInCodeRunsAsItsIniDoes) {
  test::TempDir dir;
  WriteRecordings(dir);
  static const PluginLoader loader = PluginLoader::BuiltIn();
  test::TempDir out;
  const auto run = [&](const Config& config, const std::string& name) {
    auto chain = Chain::Build(config, loader);
    std::ostringstream log;
    chain->Train(log);
    RunToFolder(*chain, out / name, false, 1);
  };
  run(Config::FromText(std::string(kCommon) + kLimits, "chain.ini", dir.path()), "ini");
  run(LimitsChainInCode(dir.path()), "code");
  for (const char* file : {"traces.csv", "events.csv", "config.ini"}) {
    SCOPED_TRACE(file);
    const std::string ini = test::ReadText(out / "ini" / file);
    EXPECT_FALSE(ini.empty());
    EXPECT_EQ(test::ReadText(out / "code" / file), ini);
  }
}

// The message of building `config`, from the first ": " on (after its origin).
std::string MessageAfterOrigin(const Config& config) {
  static const PluginLoader loader = PluginLoader::BuiltIn();
  try {
    Chain::Build(config, loader);
  } catch (const ConfigError& e) {
    const std::string what = e.what();
    return what.substr(what.find(": ") + 2);
  }
  return "no error";
}

TEST(Chain, AConfigWrittenInCodeGetsTheMessagesOfItsIni) {
  test::TempDir dir;
  WriteRecordings(dir);
  const std::string ini = std::string(kCommon) + kLimits;
  struct Mistake {
    const char* section;
    const char* key;
    const char* value;
    const char* says;
  };
  for (const Mistake& m : {Mistake{"threshold.y", "hj", "0.3", "has no key 'hj'"},
                           Mistake{"run", "seed", "five", "'five'"},
                           Mistake{"modle.z", "plugin", "linear", "unknown section [modle.z]"}}) {
    SCOPED_TRACE(m.says);
    Config code = LimitsChainInCode(dir.path());
    code.Add(m.section, m.key, m.value);
    const std::string from_ini = MessageAfterOrigin(Config::FromText(
        ini + "\n[" + m.section + "]\n" + m.key + " = " + m.value + "\n", "chain.ini", dir.path()));
    EXPECT_THAT(from_ini, HasSubstr(m.says));
    EXPECT_EQ(MessageAfterOrigin(code), from_ini);
  }
  // What an INI line could not hold is refused as the INI reader refuses it.
  Config code("in-code", dir.path());
  EXPECT_THROW(code.Add("run", "seed", "1 # one"), ConfigError);
  EXPECT_THROW(code.Add("run x", "seed", "1"), ConfigError);
  EXPECT_THROW(code.Add("run", "se ed", "1"), ConfigError);
}

TEST(Chain, WhatAStageWritesIsCheckedAndAFaultNamesStageSampleAndTime) {
  test::TempDir dir;
  WriteRecordings(dir);
  struct Case {
    const char* keys;
    const char* where;
    const char* why;
  };
  for (const Case& c : {Case{"at = 7\n", "sample 7 (t = 7 s)", "lo = 2 and hi = 1 are not ordered"},
                        Case{"at = 4\nmode = nan\n", "sample 4 (t = 4 s)", "): it wrote NaN"}}) {
    SCOPED_TRACE(c.keys);
    auto chain = Build(dir, std::string("[threshold.bad]\nplugin = misbehaving_threshold\n"
                                        "input = u\n") +
                                c.keys);
    try {
      chain->Run(1);
      ADD_FAILURE() << "no RunError";
    } catch (const RunError& e) {
      EXPECT_THAT(e.what(), HasSubstr(std::string("[threshold.bad] (plugin misbehaving_threshold) "
                                                  "failed at ") +
                                      c.where));
      EXPECT_THAT(e.what(), HasSubstr(c.why));
    }
  }
}

TEST(Chain, ASignedFaultExplainsOnlyAlarmsInItsDirection) {
  test::TempDir dir;
  WriteRecordings(dir);
  // The bias is +0.45: the windowed residual rises above hi at k = 102.
  for (const auto& [faults, label] : {std::pair{"bias+", "bias"}, std::pair{"bias-", "unknown"}}) {
    SCOPED_TRACE(faults);
    std::string config = kLimits;
    config.replace(config.find("faults = bias"), 13, std::string("faults = ") + faults);
    auto chain = Build(dir, config);
    test::TempDir out;
    RunToFolder(*chain, out / "run", false, 1);
    const std::string events = test::ReadText(out / "run" / "events.csv");
    EXPECT_THAT(events, HasSubstr("102,102,alarm_on,test.limits,up\n102,102,isolated,decision," +
                                  std::string(label) + "\n"));
  }
}

TEST(Chain, FaultListsAreChecked) {
  test::TempDir dir;
  WriteRecordings(dir);
  static const PluginLoader loader = PluginLoader::BuiltIn();
  const auto error = [&](const std::string& faults) {
    std::string config = std::string(kCommon) + kLimits;
    config.replace(config.find("faults = bias"), 13, "faults = " + faults);
    return test::ConfigErrorOf(
        [&] { Chain::Build(Config::FromText(config, "chain.ini", dir.path()), loader); });
  };
  EXPECT_THAT(error("+"), HasSubstr("[test.limits] faults: '+' is not a fault name, optionally "
                                    "followed by one + or -."));
  EXPECT_THAT(error("bias+-"), HasSubstr("'bias+-' is not a fault name"));
  EXPECT_THAT(error("bias bias-"), HasSubstr("[test.limits] lists fault 'bias' twice."));
}

TEST(Chain, CalibrateOnNamesDataThatStagesCalibrateOnInsteadOfTheHeldOutRows) {
  // The model trains on train.csv, where y = 2 u + 1 exactly; the residual normalises by its
  // figures on every row of test.csv, which no model trained on: r = 1.95 at k = 50 and 0.45 for
  // k in [100, 150), else 0.
  test::TempDir dir;
  WriteRecordings(dir);
  auto chain = Build(dir, R"(
[data.cal]
plugin = csv_replay
file = test.csv

[train]
calibrate_on = data.cal

[residual.y]
plugin = difference
measured = y
estimate = y_hat
output = r
normalise = true
)");
  chain->Ready();
  const nlohmann::json bin = chain->calibration().at("residual.y").at("bins").at(0);
  std::vector<double> r(300, 0.0);
  r[50] = 1.95;
  for (int k = 100; k < 150; ++k) r[static_cast<std::size_t>(k)] = 0.45;
  const test::MeanStd expected = test::TwoPass(r);
  EXPECT_EQ(bin.at("samples").get<int>(), 300);
  EXPECT_NEAR(bin.at("mean").get<double>(), expected.mean, 1e-9);
  EXPECT_NEAR(bin.at("sigma").get<double>(), expected.std, 1e-9);
}

TEST(Chain, CalibrateOnNamesDataSections) {
  EXPECT_THAT(BuildError("[train]\ncalibrate_on = data.nowhere\n"),
              HasSubstr("[train] calibrate_on names 'data.nowhere', which is not a [data.NAME]"));
  EXPECT_THAT(BuildError("[data.spare]\nplugin = csv_replay\nfile = test.csv\n"),
              HasSubstr("[data.spare] is not used: list it in [train] data (or calibrate_on)"));
}

}  // namespace
}  // namespace fdi
