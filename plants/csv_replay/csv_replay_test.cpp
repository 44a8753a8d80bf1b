// Tests of the csv_replay plant: what it replays, how it reads the sample period, and the errors
// a user can cause with the file or the config.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

#include "fdi/error.hpp"
#include "fdi/stage.hpp"
#include "fdi_test_support.hpp"

namespace fdi {
namespace {

using ::fdi::test::ErrorOf;
using ::fdi::test::MakeStage;
using ::fdi::test::TempDir;
using ::fdi::test::WriteText;
using ::testing::HasSubstr;

// A plant section replaying `file` with extra `key = value` lines.
std::string PlantIni(const std::string& extra = "") {
  return "[plant]\nplugin = csv_replay\nfile = data.csv\n" + extra;
}

Instance<Plant> MakePlant(const TempDir& dir, const std::string& csv,
                          const std::string& extra = "") {
  WriteText(dir / "data.csv", csv);
  return MakeStage<Plant>(PlantIni(extra), "plant", dir.path());
}

// All samples of one pass, after Start.
std::vector<std::vector<double>> Replay(Plant& plant) {
  plant.Start(1);
  std::vector<std::vector<double>> samples;
  std::vector<double> row(plant.outputs().size());
  while (plant.Step(row)) samples.push_back(row);
  return samples;
}

std::vector<std::string> OutputNames(const Plant& plant) {
  std::vector<std::string> names;
  for (const auto& out : plant.outputs()) names.push_back(out.name);
  return names;
}

TEST(CsvReplay, ReplaysColumnsInFileOrder) {
  TempDir dir;
  const auto plant = MakePlant(dir, "t,a,fault_x,b\n0,1,0,2\n0.5,3,1,4\n1,5,0,-6\n");
  EXPECT_EQ(OutputNames(*plant), (std::vector<std::string>{"a", "fault_x", "b"}));
  const std::vector<std::vector<double>> expected{{1, 0, 2}, {3, 1, 4}, {5, 0, -6}};
  EXPECT_EQ(Replay(*plant), expected);
}

TEST(CsvReplay, StepReturnsFalseAfterTheLastRow) {
  TempDir dir;
  const auto plant = MakePlant(dir, "t,a\n0,1\n1,2\n");
  plant->Start(1);
  std::vector<double> row(1);
  EXPECT_TRUE(plant->Step(row));
  EXPECT_TRUE(plant->Step(row));
  EXPECT_FALSE(plant->Step(row));
  EXPECT_FALSE(plant->Step(row));
}

TEST(CsvReplay, FaultColumnsAreFaultFlagsAndOthersMeasured) {
  TempDir dir;
  const auto plant = MakePlant(dir, "t,u,fault_bias,y,fault_drift\n0,1,0,2,0\n1,1,0,2,0\n");
  ASSERT_EQ(plant->outputs().size(), 4u);
  EXPECT_EQ(plant->outputs()[0].kind, ChannelKind::kMeasured);
  EXPECT_EQ(plant->outputs()[1].kind, ChannelKind::kFaultFlag);
  EXPECT_EQ(plant->outputs()[2].kind, ChannelKind::kMeasured);
  EXPECT_EQ(plant->outputs()[3].kind, ChannelKind::kFaultFlag);
  EXPECT_EQ(plant->role(), Role::kPlant);
  EXPECT_TRUE(plant->inputs().empty());
}

TEST(CsvReplay, SamplePeriodAndStartTimeComeFromTheTimeColumn) {
  TempDir dir;
  const auto plant = MakePlant(dir, "t,a\n10,1\n10.25,2\n10.5,3\n10.75,4\n");
  EXPECT_EQ(plant->start_time(), 10.0);
  EXPECT_EQ(plant->plant_sample_period(), 0.25);
  EXPECT_EQ(Replay(*plant).size(), 4u);
}

TEST(CsvReplay, TimeColumnNameIsConfigurable) {
  TempDir dir;
  const auto plant = MakePlant(dir, "a,time\n1,2\n3,4.5\n5,7\n", "time_column = time\n");
  EXPECT_EQ(OutputNames(*plant), (std::vector<std::string>{"a"}));
  EXPECT_EQ(plant->start_time(), 2.0);
  EXPECT_EQ(plant->plant_sample_period(), 2.5);
}

TEST(CsvReplay, ChannelsSelectsAndReorders) {
  TempDir dir;
  const auto plant = MakePlant(dir, "t,a,b,c\n0,1,2,3\n1,4,5,6\n", "channels = c a\n");
  EXPECT_EQ(OutputNames(*plant), (std::vector<std::string>{"c", "a"}));
  const std::vector<std::vector<double>> expected{{3, 1}, {6, 4}};
  EXPECT_EQ(Replay(*plant), expected);
}

TEST(CsvReplay, MissingChannelErrorListsTheColumns) {
  TempDir dir;
  const std::string message =
      ErrorOf([&] { MakePlant(dir, "t,a,b\n0,1,2\n1,3,4\n", "channels = a zz\n"); });
  EXPECT_THAT(message, HasSubstr("no column 'zz'"));
  EXPECT_THAT(message, HasSubstr("[plant] channels"));
  EXPECT_THAT(message, HasSubstr("the columns are: t, a, b"));
  EXPECT_THAT(message, HasSubstr((dir / "data.csv").string()));
}

TEST(CsvReplay, NoTimeColumnWithoutSamplePeriodIsAnError) {
  TempDir dir;
  const std::string message = ErrorOf([&] { MakePlant(dir, "a,b\n1,2\n3,4\n"); });
  EXPECT_THAT(message, HasSubstr("no time column 't'"));
  EXPECT_THAT(message, HasSubstr("set sample_period"));
}

TEST(CsvReplay, NoTimeColumnUsesSamplePeriodAndReplaysAllColumns) {
  TempDir dir;
  const auto plant = MakePlant(dir, "a,b\n1,2\n3,4\n5,6\n", "sample_period = 0.125\n");
  EXPECT_EQ(plant->plant_sample_period(), 0.125);
  EXPECT_EQ(plant->start_time(), 0.0);
  EXPECT_EQ(OutputNames(*plant), (std::vector<std::string>{"a", "b"}));
  const std::vector<std::vector<double>> expected{{1, 2}, {3, 4}, {5, 6}};
  EXPECT_EQ(Replay(*plant), expected);
}

TEST(CsvReplay, SamplePeriodWithATimeColumnMustAgreeWithIt) {
  TempDir dir;
  const std::string message =
      ErrorOf([&] { MakePlant(dir, "t,a\n0,1\n1,2\n", "sample_period = 0.4\n"); });
  EXPECT_THAT(message, HasSubstr("data.csv:3: time 1 breaks the sample period 0.4 s"));
}

TEST(CsvReplay, SamplePeriodBelowItsMinimumIsRejected) {
  TempDir dir;
  const std::string message = ErrorOf([&] { MakePlant(dir, "a\n1\n2\n", "sample_period = 0\n"); });
  EXPECT_THAT(message, HasSubstr("key 'sample_period' = '0' is not valid"));
}

TEST(CsvReplay, TimeJitterIsADataErrorNamingFileAndLine) {
  TempDir dir;
  // Lines: 1 header, 2..5 rows; the row on line 5 comes 0.5 s late.
  const auto plant = MakePlant(dir, "t,a\n0,1\n1,2\n2,3\n3.5,4\n4,5\n");
  plant->Start(1);
  std::vector<double> row(1);
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(plant->Step(row));
  try {
    plant->Step(row);
    FAIL() << "no DataError";
  } catch (const DataError& e) {
    EXPECT_THAT(e.what(), HasSubstr((dir / "data.csv").string() + ":5:"));
    EXPECT_THAT(e.what(), HasSubstr("time 3.5 breaks the sample period 1 s"));
    EXPECT_THAT(e.what(), HasSubstr("expected 3"));
  }
}

TEST(CsvReplay, MissingRowIsADataError) {
  TempDir dir;
  const auto plant = MakePlant(dir, "t,a\n0,1\n1,2\n3,4\n");
  plant->Start(1);
  std::vector<double> row(1);
  ASSERT_TRUE(plant->Step(row));
  ASSERT_TRUE(plant->Step(row));
  EXPECT_THROW(plant->Step(row), DataError);
}

TEST(CsvReplay, JitterWithinTheToleranceIsAccepted) {
  TempDir dir;
  // The tolerance is 1e-6 of the period: 1e-7 s on a 1 s period passes.
  const auto plant = MakePlant(dir, "t,a\n0,1\n1,2\n2.0000001,3\n2.9999999,4\n");
  EXPECT_EQ(Replay(*plant).size(), 4u);
}

TEST(CsvReplay, NonIncreasingTimeIsRejectedAtCreation) {
  TempDir dir;
  const std::string message = ErrorOf([&] { MakePlant(dir, "t,a\n5,1\n5,2\n6,3\n"); });
  EXPECT_THAT(message, HasSubstr((dir / "data.csv").string() + ":3: time 5"));
  EXPECT_THAT(message, HasSubstr("does not come after 5 on line 2"));
}

TEST(CsvReplay, FileWithoutRowsIsRejectedAtCreation) {
  TempDir dir;
  const std::string message = ErrorOf([&] { MakePlant(dir, "t,a\n"); });
  EXPECT_THAT(message, HasSubstr("has no data rows"));
}

TEST(CsvReplay, SingleRowWithTimeColumnIsRejectedAtCreation) {
  TempDir dir;
  const std::string message = ErrorOf([&] { MakePlant(dir, "t,a\n0,1\n"); });
  EXPECT_THAT(message, HasSubstr("has a single row"));
  EXPECT_THAT(message,
              HasSubstr("its time column cannot give the sample period; set sample_period"));
}

TEST(CsvReplay, SingleRowAdviceCanBeFollowed) {
  TempDir dir;
  EXPECT_EQ(ErrorOf([&] { MakePlant(dir, "t,a\n0,1\n", "sample_period = 1\nchannels = a\n"); }),
            "");
}

TEST(CsvReplay, NonIncreasingTimeErrorNamesTheRightLine) {
  TempDir dir;
  // A blank line before the header: the rows are on lines 3 and 4.
  const std::string message = ErrorOf([&] { MakePlant(dir, "\nt,a\n5,1\n5,2\n"); });
  EXPECT_THAT(message, HasSubstr((dir / "data.csv").string() + ":4: time 5"));
  EXPECT_THAT(message, HasSubstr("on line 3"));
}

TEST(CsvReplay, StartRewinds) {
  TempDir dir;
  const auto plant =
      MakePlant(dir, "t,a,b\n0,1.5,-2\n0.1,2.25,3e-3\n0.2,1e10,4\n0.3,-0,5\n0.4,7,8\n");
  const auto first = Replay(*plant);
  const auto second = Replay(*plant);
  ASSERT_EQ(first.size(), 5u);
  EXPECT_EQ(first, second);
}

TEST(CsvReplay, StartInTheMiddleOfAPassRewinds) {
  TempDir dir;
  const auto plant = MakePlant(dir, "t,a\n0,10\n1,11\n2,12\n3,13\n");
  plant->Start(1);
  std::vector<double> row(1);
  ASSERT_TRUE(plant->Step(row));
  ASSERT_TRUE(plant->Step(row));
  ASSERT_TRUE(plant->Step(row));
  EXPECT_EQ(row[0], 12.0);
  plant->Start(2);
  ASSERT_TRUE(plant->Step(row));
  EXPECT_EQ(row[0], 10.0);
}

TEST(CsvReplay, BadNumberIsADataErrorNamingFileLineAndColumn) {
  TempDir dir;
  const auto plant = MakePlant(dir, "t,a,b\n0,1,2\n1,3,4\n2,5,x7\n");
  plant->Start(1);
  std::vector<double> row(2);
  ASSERT_TRUE(plant->Step(row));
  ASSERT_TRUE(plant->Step(row));
  try {
    plant->Step(row);
    FAIL() << "no DataError";
  } catch (const DataError& e) {
    EXPECT_THAT(e.what(), HasSubstr((dir / "data.csv").string() + ":4: column 3 ('b')"));
    EXPECT_THAT(e.what(), HasSubstr("'x7' is not a number"));
  }
}

TEST(CsvReplay, BadNumberInTheFirstRowsIsReportedAtCreation) {
  TempDir dir;
  const std::string message = ErrorOf([&] { MakePlant(dir, "t,a\n0,1\nzero,2\n"); });
  EXPECT_THAT(message, HasSubstr("[plant] (plugin csv_replay)"));
  EXPECT_THAT(message, HasSubstr((dir / "data.csv").string() + ":3: column 1 ('t')"));
}

TEST(CsvReplay, MissingFileIsAnError) {
  TempDir dir;
  const std::string message = ErrorOf([&] { MakeStage<Plant>(PlantIni(), "plant", dir.path()); });
  EXPECT_THAT(message, HasSubstr("cannot open CSV file '" + (dir / "data.csv").string() + "'"));
}

TEST(CsvReplay, LongRecordingWithEpochTimestampsIsAccepted) {
  TempDir dir;
  std::string csv = "t,a\n";
  char line[64];
  const int rows = 40000;  // 40 s at 1 kHz
  for (int k = 0; k < rows; ++k) {
    // Exact decimal timestamps 1700000000.000, .001, ...: the file is perfectly regular.
    std::snprintf(line, sizeof line, "%d.%03d,%d\n", 1700000000 + k / 1000, k % 1000, k);
    csv += line;
  }
  const auto plant = MakePlant(dir, csv);
  EXPECT_NEAR(plant->plant_sample_period(), 0.001, 1e-9);
  std::size_t replayed = 0;
  EXPECT_EQ(ErrorOf([&] { replayed = Replay(*plant).size(); }), "");
  EXPECT_EQ(replayed, static_cast<std::size_t>(rows));
}

TEST(CsvReplay, FaultFlagsOtherThanZeroOrOneAreADataErrorNamingTheLine) {
  struct Case {
    std::string value;
    std::string shown;
  };
  const Case cases[] = {{"0.5", "0.5"}, {"2", "2"}, {"-1", "-1"}, {"1e-300", "1e-300"}};
  for (const Case& c : cases) {
    TempDir dir;
    const auto plant = MakePlant(dir, "t,a,fault_x\n0,1,0\n1,2,1\n2,3," + c.value + "\n");
    EXPECT_EQ(ErrorOf([&] { Replay(*plant); }),
              (dir / "data.csv").string() + ":4: column 3 ('fault_x') holds " + c.shown +
                  "; a fault flag is 0 (no fault) or 1 (the fault is present).");
  }
}

TEST(CsvReplay, ALineLongerThanMaxLineBytesIsADataErrorNamingTheKey) {
  TempDir dir;
  const std::string csv = "t,a\n0,1\n1,2\n2," + std::string(100, '0') + "3\n";
  const auto plant = MakePlant(dir, csv, "max_line_bytes = 100\n");
  EXPECT_EQ(ErrorOf([&] { Replay(*plant); }),
            (dir / "data.csv").string() +
                ":4: the line is longer than 100 bytes; raise [plant] max_line_bytes to read "
                "longer lines");
  EXPECT_EQ(Replay(*MakePlant(dir, csv, "max_line_bytes = 103\n")).back().back(), 3.0);
  // 1 MiB by default.
  const std::string message = ErrorOf(
      [&] { MakePlant(dir, "t,a\n0,1\n1," + std::string(std::size_t{1} << 20, '0') + "\n"); });
  EXPECT_THAT(message, HasSubstr((dir / "data.csv").string() +
                                 ":3: the line is longer than 1 MiB; raise [plant] "
                                 "max_line_bytes to read longer lines"));
}

// --- Real recordings ---------------------------------------------------------------------------

// Every sample of one pass with the plant's time and gap after each Step.
struct Timed {
  std::vector<double> values;
  double t;
  std::int64_t gap;
};
std::vector<Timed> ReplayTimed(Plant& plant) {
  plant.Start(1);
  std::vector<Timed> samples;
  std::vector<double> row(plant.outputs().size());
  while (plant.Step(row)) samples.push_back({row, plant.time(), plant.gap()});
  return samples;
}

TEST(CsvReplay, ASemicolonFileWithQuotedFieldsReplays) {
  TempDir dir;
  const auto plant = MakePlant(dir, "\"t\";\"U, m/s\";y\n0;\"1,5\";2\n1;\"2.5\";\"3\"\n",
                               "delimiter = ;\nchannels = y\n");
  EXPECT_EQ(Replay(*plant), (std::vector<std::vector<double>>{{2}, {3}}));
  // A decimal comma is not a number; a name that is no channel name cannot be replayed.
  EXPECT_THAT(ErrorOf([&] { Replay(*MakePlant(dir, "t;U\n0;\"1,5\"\n", "delimiter = ;\n")); }),
              HasSubstr("data.csv:2: column 2 ('U'): '1,5' is not a number"));
  EXPECT_THAT(ErrorOf([&] { MakePlant(dir, "t;\"U, m/s\"\n0;1\n", "delimiter = ;\n"); }),
              HasSubstr("channel 'U, m/s' is not a valid channel name"));
  const auto tabs = MakePlant(dir, "t\ta\n0\t1\n1\t2\n", "delimiter = tab\n");
  EXPECT_EQ(Replay(*tabs), (std::vector<std::vector<double>>{{1}, {2}}));
  for (const char* bad : {"\"", ",,", "", " "}) {
    EXPECT_THAT(ErrorOf([&] {
                  MakePlant(dir, "t,a\n0,1\n", std::string("delimiter = \"") + bad + "\"\n");
                }),
                HasSubstr("[plant] delimiter = "))
        << bad;
  }
}

TEST(CsvReplay, AnIso8601TimeColumnGivesTheStartTimeAndThePeriod) {
  TempDir dir;
  const auto plant = MakePlant(dir,
                               "t,a\n2026-12-22T13:45:00.000Z,1\n2026-12-22T14:45:00.100+01:00,2\n"
                               "2026-12-22T13:45:00.200Z,3\n");
  EXPECT_EQ(plant->start_time(), 1797947100.0);  // Python: datetime(2026,12,22,13,45).timestamp()
  EXPECT_EQ(plant->plant_sample_period(), 0.1);
  const auto samples = ReplayTimed(*plant);
  ASSERT_EQ(samples.size(), 3u);
  EXPECT_NEAR(samples[2].t, 1797947100.2, 1e-6);
}

TEST(CsvReplay, AMissingValueIsAnErrorByDefaultNamingLineColumnAndKey) {
  TempDir dir;
  EXPECT_THAT(ErrorOf([&] { Replay(*MakePlant(dir, "t,a,b\n0,1,2\n1,,3\n")); }),
              HasSubstr((dir / "data.csv").string() +
                        ":3: column 2 ('a') is empty, a missing value; set [plant] missing = "
                        "hold or skip to replay rows with missing values"));
  // A column not replayed is not read.
  EXPECT_EQ(Replay(*MakePlant(dir, "t,a,note\n0,1,\n1,2,x\n", "channels = a\n")).size(), 2u);
  EXPECT_THAT(ErrorOf([&] { Replay(*MakePlant(dir, "t,a,b\n0,1,2\n1,NA,3\n")); }),
              HasSubstr(":3: column 2 ('a') holds 'NA', a missing value"));
}

TEST(CsvReplay, HoldFillsAMissingValueWithTheLastOneOfItsColumn) {
  TempDir dir;
  const auto plant = MakePlant(dir, "t,a,b\n0,1,2\n1,,3\n2,NA,nan\n3,4,5\n", "missing = hold\n");
  const auto samples = ReplayTimed(*plant);
  ASSERT_EQ(samples.size(), 4u);
  const std::vector<std::vector<double>> expected{{1, 2}, {1, 3}, {1, 3}, {4, 5}};
  for (std::size_t k = 0; k < 4; ++k) {
    EXPECT_EQ(samples[k].values, expected[k]) << k;
    EXPECT_EQ(samples[k].gap, 0) << k;
    EXPECT_EQ(samples[k].t, static_cast<double>(k));
  }
  EXPECT_THAT(ErrorOf([&] { MakePlant(dir, "t,a\n0,\n1,2\n", "missing = hold\n"); }),
              HasSubstr(":2: column 2 ('a') is missing in the first row, so there is no value "
                        "to hold"));
}

TEST(CsvReplay, SkipDropsTheRowAndTheNextSampleFollowsAGap) {
  TempDir dir;
  // Rows at 0..5; those at 2 and 3 miss a value: samples at 0, 1, then 4 after a gap of two.
  const auto plant = MakePlant(dir, "t,a\n0,10\n1,11\n2,\n3,NA\n4,14\n5,15\n", "missing = skip\n");
  const auto samples = ReplayTimed(*plant);
  ASSERT_EQ(samples.size(), 4u);
  const double times[] = {0, 1, 4, 5};
  const std::int64_t gaps[] = {0, 0, 2, 0};
  for (std::size_t k = 0; k < 4; ++k) {
    EXPECT_EQ(samples[k].values[0], 10 + times[k]) << k;
    EXPECT_EQ(samples[k].t, times[k]) << k;
    EXPECT_EQ(samples[k].gap, gaps[k]) << k;
  }
  // Without a time column each dropped row is a missing sample all the same.
  const auto untimed = ReplayTimed(
      *MakePlant(dir, "a,b\n10,0\n11,0\n,0\n13,0\n", "missing = skip\nsample_period = 2\n"));
  ASSERT_EQ(untimed.size(), 3u);
  EXPECT_EQ(untimed[2].values[0], 13);
  EXPECT_EQ(untimed[2].gap, 1);
  EXPECT_EQ(untimed[2].t, 6.0);
}

TEST(CsvReplay, AGapInTheTimeColumnIsRefusedHeldOrSkipped) {
  TempDir dir;
  const std::string csv = "t,a,fault_f\n0,1,0\n1,2,0\n4,5,1\n5,6,1\n";
  EXPECT_EQ(ErrorOf([&] { Replay(*MakePlant(dir, csv)); }),
            (dir / "data.csv").string() +
                ":4: time 4 comes 3 s after 1: a gap of 2 missing samples; set [plant] missing "
                "= hold or skip to replay across gaps.");
  // hold: the samples at 2 and 3 repeat the row at 1.
  const auto held = ReplayTimed(*MakePlant(dir, csv, "missing = hold\n"));
  ASSERT_EQ(held.size(), 6u);
  const std::vector<std::vector<double>> expected{{1, 0}, {2, 0}, {2, 0}, {2, 0}, {5, 1}, {6, 1}};
  for (std::size_t k = 0; k < 6; ++k) {
    EXPECT_EQ(held[k].values, expected[k]) << k;
    EXPECT_EQ(held[k].t, static_cast<double>(k)) << k;
    EXPECT_EQ(held[k].gap, 0) << k;
  }
  // skip: the sample at 4 follows a gap of two.
  const auto skipped = ReplayTimed(*MakePlant(dir, csv, "missing = skip\n"));
  ASSERT_EQ(skipped.size(), 4u);
  EXPECT_EQ(skipped[2].values, (std::vector<double>{5, 1}));
  EXPECT_EQ(skipped[2].t, 4.0);
  EXPECT_EQ(skipped[2].gap, 2);
  // A step off the period is no gap: refused, with the way out.
  EXPECT_THAT(
      ErrorOf([&] { Replay(*MakePlant(dir, "t,a\n0,1\n1,2\n2.5,3\n", "missing = skip\n")); }),
      HasSubstr(":4: time 2.5 breaks the sample period 1 s (expected 2); set [plant] "
                "resample = true to resample the recording to a fixed period."));
}

// A signal at irregular times, for resampling: t_i = 0.37 i + 0.2 sin(i), y = sin(t).
std::string Irregular(int rows, double from_gap = 1e300, double gap = 0.0) {
  std::ostringstream csv;
  csv.precision(17);
  csv << "t,y,fault_f\n";
  for (int i = 0; i < rows; ++i) {
    double t = 0.37 * i + 0.2 * std::sin(i);
    if (t >= from_gap) t += gap;
    csv << t << "," << std::sin(t) << "," << (t >= 10.0 ? 1 : 0) << "\n";
  }
  return csv.str();
}

TEST(CsvReplay, ResampleInterpolatesBetweenTheRowsAroundEachSample) {
  TempDir dir;
  const int rows = 60;
  const auto plant = MakePlant(dir, Irregular(rows), "resample = true\nsample_period = 0.4\n");
  const auto samples = ReplayTimed(*plant);
  // The rows, read back: each sample against the straight line through the two rows around it,
  // found by a search here, and against sin itself within the bound of linear interpolation
  // (h^2 / 8 max|sin''| with h the widest step).
  std::vector<double> t(rows), y(rows);
  double widest = 0.0;
  for (int i = 0; i < rows; ++i) {
    t[i] = 0.37 * i + 0.2 * std::sin(i);
    y[i] = std::sin(t[i]);
    if (i > 0) widest = std::max(widest, t[i] - t[i - 1]);
  }
  ASSERT_LT(widest, 0.8);  // within the default max_gap of 2 periods
  const auto expected_count = static_cast<std::size_t>(std::floor((t.back() - t[0]) / 0.4)) + 1;
  ASSERT_EQ(samples.size(), expected_count);
  for (std::size_t k = 0; k < samples.size(); ++k) {
    const double g = t[0] + 0.4 * static_cast<double>(k);
    EXPECT_NEAR(samples[k].t, g, 1e-12);
    std::size_t i = 0;
    while (t[i + 1] < g) ++i;
    const double line = y[i] + (g - t[i]) / (t[i + 1] - t[i]) * (y[i + 1] - y[i]);
    EXPECT_NEAR(samples[k].values[0], line, 1e-12) << k;
    EXPECT_NEAR(samples[k].values[0], std::sin(g), widest * widest / 8 + 1e-12) << k;
    // A fault flag is the row's at or before the sample.
    const double flag = g >= t[i + 1] ? (t[i + 1] >= 10 ? 1 : 0) : (t[i] >= 10 ? 1 : 0);
    EXPECT_EQ(samples[k].values[1], flag) << k;
  }
}

TEST(CsvReplay, ResampleMakesAGapOfRowsFurtherApartThanMaxGap) {
  TempDir dir;
  // The rows from t >= 5 come 3 s later: a step of about 3.4 s, beyond max_gap = 1 s. The grid
  // points between the rows around the step are missing: counted here one by one.
  const std::string csv = Irregular(40, 5.0, 3.0);
  const std::string keys = "resample = true\nsample_period = 0.25\nmax_gap = 1\n";
  double before = 0.0, after = 0.0, t0 = 0.0;
  for (int i = 0; i < 40; ++i) {
    const double t = 0.37 * i + 0.2 * std::sin(i);
    if (i == 0) t0 = t;
    if (t < 5.0) before = t;
    if (t >= 5.0 && after == 0.0) after = t + 3.0;
  }
  std::int64_t missing = 0;
  for (int k = 0; t0 + 0.25 * k < after; ++k) missing += t0 + 0.25 * k > before ? 1 : 0;
  ASSERT_GT(missing, 10);
  EXPECT_THAT(ErrorOf([&] { Replay(*MakePlant(dir, csv, keys)); }),
              HasSubstr("a gap of " + std::to_string(missing) +
                        " missing samples; set [plant] missing = hold or skip"));
  const auto skipped = ReplayTimed(*MakePlant(dir, csv, keys + "missing = skip\n"));
  std::int64_t gaps = 0;
  for (std::size_t k = 1; k < skipped.size(); ++k) {
    gaps += skipped[k].gap;
    // t keeps the grid across the gap.
    EXPECT_NEAR(skipped[k].t - skipped[k - 1].t, 0.25 * static_cast<double>(1 + skipped[k].gap),
                1e-9);
    if (skipped[k].gap > 0) {
      // The first sample after the gap is interpolated within the rows after it.
      EXPECT_GE(skipped[k].t, 5.0 + 3.0);
      EXPECT_NEAR(skipped[k].values[0], std::sin(skipped[k].t), 0.02);
    }
  }
  EXPECT_EQ(gaps, missing);
  const auto held = ReplayTimed(*MakePlant(dir, csv, keys + "missing = hold\n"));
  EXPECT_EQ(held.size(), skipped.size() + static_cast<std::size_t>(missing));
  EXPECT_THAT(ErrorOf([&] { MakePlant(dir, csv, "resample = true\n"); }),
              HasSubstr("[plant] resample = true needs a time column ('t' in"));
  EXPECT_THAT(ErrorOf([&] { MakePlant(dir, csv, "max_gap = 1\n"); }),
              HasSubstr("[plant] max_gap applies to resampling"));
}

}  // namespace
}  // namespace fdi
