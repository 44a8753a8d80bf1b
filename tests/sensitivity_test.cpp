// The sensitivity of fdi bench: the moments a run keeps of its judged residuals and the shift
// they give, against hand computation on a synthetic recording; the merge of moments against a
// direct two-pass computation over the joined data.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include "fdi/bench.hpp"
#include "fdi/chain.hpp"
#include "fdi/config.hpp"
#include "fdi/running_stats.hpp"
#include "fdi_test_support.hpp"

namespace fdi {
namespace {

using ::testing::HasSubstr;

// y = 0.5 + 1 at even k, 0.5 - 1 at odd k; z = 0. During fault `bias` (k in [100, 150)) y is
// 3 higher; in the grace period after it (k in [150, 160), grace 10 s) y is 100, which the
// fault-free moments must not see. Fault `other` never happens.
void WriteRecording(const test::TempDir& dir) {
  std::ostringstream csv;
  csv << "t,y,z,fault_bias,fault_other\n";
  for (int k = 0; k < 300; ++k) {
    const bool fault = k >= 100 && k < 150;
    const bool grace = k >= 150 && k < 160;
    const double y = grace ? 100.0 : 0.5 + (k % 2 == 0 ? 1.0 : -1.0) + (fault ? 3.0 : 0.0);
    csv << k << "," << y << ",0," << (fault ? 1 : 0) << ",0\n";
  }
  test::WriteText(dir / "test.csv", csv.str());
}

// r = y - z and s = z - y; r is judged by two tests, so it is kept once.
const char* const kChain = R"(
[plant]
plugin = csv_replay
file = test.csv

[residual.r]
plugin = difference
measured = y
estimate = z
output = r

[residual.s]
plugin = difference
measured = z
estimate = y
output = s

[threshold.t]
plugin = fixed_threshold
lo = -1000
hi = 1000

[test.a]
residual = r
threshold = threshold.t
faults = bias

[test.b]
residual = s
threshold = threshold.t
faults = bias

[test.c]
residual = r
threshold = threshold.t
faults = other

[run]
grace = 10
)";

TEST(Sensitivity, RunMomentsAndShiftMatchHandComputation) {
  test::TempDir dir;
  WriteRecording(dir);
  static const PluginLoader loader = PluginLoader::BuiltIn();
  auto chain = Chain::Build(Config::FromText(kChain, "chain.ini", dir.path()), loader);
  ASSERT_EQ(chain->warmup_samples(), 0);
  const MetricsSummary m = chain->Run(1).metrics;

  // Fault-free: k < 100 and k >= 160, 240 samples, half at 1.5 and half at -0.5: mean 0.5,
  // squared deviations 1 each (M2 = 240). In the fault: 50 samples, half 4.5, half 2.5: mean 3.5,
  // M2 = 50.
  ASSERT_EQ(m.residuals.size(), 2u);
  EXPECT_EQ(m.residuals[0].residual, "r");
  EXPECT_EQ(m.residuals[1].residual, "s");
  for (const auto& [residual, sign] : {std::pair{0, 1.0}, std::pair{1, -1.0}}) {
    const ResidualMoments& r = m.residuals[static_cast<std::size_t>(residual)];
    EXPECT_EQ(r.fault_free.count(), 240);
    EXPECT_NEAR(r.fault_free.mean(), sign * 0.5, 1e-12);
    EXPECT_NEAR(r.fault_free.m2(), 240.0, 1e-9);
    ASSERT_EQ(r.faults.size(), 2u);
    EXPECT_EQ(r.faults[0].first, "bias");
    EXPECT_EQ(r.faults[0].second.count(), 50);
    EXPECT_NEAR(r.faults[0].second.mean(), sign * 3.5, 1e-12);
    EXPECT_NEAR(r.faults[0].second.m2(), 50.0, 1e-9);
    EXPECT_EQ(r.faults[1].first, "other");
    EXPECT_EQ(r.faults[1].second.count(), 0);
  }

  // Two runs of the same moments: the shift is that of one, the counts double.
  BenchResults results;
  results.chains.push_back({"c", "c", "", "", {}, nullptr, ""});
  results.runs.resize(2);
  results.jobs = {0, 1};
  results.results.resize(2);
  results.results[0].metrics = m;
  results.results[1].metrics = MetricsSummary::FromJson(m.ToJson());
  const auto sensitivity = ComputeSensitivity(results);
  ASSERT_EQ(sensitivity.size(), 1u);
  const BenchSensitivity& s = sensitivity[0];
  EXPECT_EQ(s.faults, (std::vector<std::string>{"bias", "other"}));
  EXPECT_EQ(s.residuals, (std::vector<std::string>{"r", "s"}));
  EXPECT_EQ(s.fault_free_samples, (std::vector<std::int64_t>{480, 480}));
  // Fault-free standard deviation over both runs: sqrt(480 / 479); the shift (3.5 - 0.5) / it.
  const double shift = 3.0 / std::sqrt(480.0 / 479.0);
  EXPECT_NEAR(s.shift_sigma[0][0], shift, 1e-12);
  EXPECT_NEAR(s.shift_sigma[0][1], -shift, 1e-12);
  EXPECT_TRUE(std::isnan(s.shift_sigma[1][0]));
  EXPECT_TRUE(std::isnan(s.shift_sigma[1][1]));
  EXPECT_EQ(s.samples, (std::vector<std::vector<std::int64_t>>{{100, 100}, {0, 0}}));

  // In the report.
  results.campaign = "synthetic";
  results.target = "bias";
  test::TempDir out;
  WriteBenchReport(results, out.path());
  const std::string md = test::ReadText(out.path() / "bench.md");
  EXPECT_THAT(md.substr(md.find("\n## Sensitivity\n")),
              HasSubstr("\n### c\n\n| fault | r | s |\n| --- | ---: | ---: |\n"
                        "| bias | +3.0 | -3.0 |\n| other | - | - |\n"));
  const nlohmann::json json = nlohmann::json::parse(test::ReadText(out.path() / "bench.json"));
  EXPECT_EQ(json["sensitivity"][0]["chain"], "c");
  EXPECT_NEAR(json["sensitivity"][0]["shift_sigma"][0][0].get<double>(), shift, 1e-12);
  EXPECT_TRUE(json["sensitivity"][0]["shift_sigma"][1][0].is_null());
  std::istringstream csv(test::ReadText(out.path() / "sensitivity.csv"));
  std::vector<std::string> lines;
  for (std::string line; std::getline(csv, line);) lines.push_back(line);
  ASSERT_EQ(lines.size(), 5u);
  EXPECT_EQ(lines[0], "chain,fault,residual,shift_sigma,samples");
  for (const auto& [line, start, sign] :
       {std::tuple{1, "c,bias,r,", 1.0}, {2, "c,bias,s,", -1.0}}) {
    const std::string& text = lines[static_cast<std::size_t>(line)];
    ASSERT_EQ(text.rfind(start, 0), 0u) << text;
    EXPECT_EQ(text.substr(text.rfind(',')), ",100");
    EXPECT_NEAR(std::stod(text.substr(std::string(start).size())), sign * shift, 1e-12);
  }
  EXPECT_EQ(lines[3], "c,other,r,,0");
  EXPECT_EQ(lines[4], "c,other,s,,0");
}

TEST(Sensitivity, MergedMomentsEqualTwoPassMomentsOfTheJoinedData) {
  // Values far from zero with a small spread, where sums of squares would cancel.
  std::vector<double> values;
  for (int k = 0; k < 1000; ++k) values.push_back(1e6 + std::sin(0.37 * k) + 0.001 * k);
  double mean = 0.0;
  for (const double v : values) mean += v;
  mean /= static_cast<double>(values.size());
  double m2 = 0.0;
  for (const double v : values) m2 += (v - mean) * (v - mean);

  // Uneven pieces, an empty one among them, merged left to right.
  RunningStats merged;
  std::size_t begin = 0;
  for (const std::size_t end :
       {std::size_t{1}, std::size_t{1}, std::size_t{250}, std::size_t{999}, std::size_t{1000}}) {
    RunningStats piece;
    for (std::size_t k = begin; k < end; ++k) piece.Add(values[k]);
    merged.Merge(piece);
    begin = end;
  }
  EXPECT_EQ(merged.count(), 1000);
  EXPECT_NEAR(merged.mean(), mean, 1e-12 * std::abs(mean));
  EXPECT_NEAR(merged.m2(), m2, 1e-7 * m2);
  EXPECT_NEAR(merged.variance(), m2 / 999.0, 1e-7 * m2 / 999.0);

  RunningStats empty;
  empty.Merge(RunningStats());
  EXPECT_EQ(empty.count(), 0);
  EXPECT_TRUE(std::isnan(empty.variance()));
}

}  // namespace
}  // namespace fdi
