// Tests of the csv_replay plant: what it replays, how it reads the sample period, and the errors
// a user can cause with the file or the config.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdint>
#include <cstdio>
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
      ErrorOf([&] { MakePlant(dir, "t,a\n0,1\n1,2\n", "sample_period = 0.5\n"); });
  EXPECT_THAT(message, HasSubstr("data.csv:3: time 1 breaks the sample period 0.5 s"));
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

}  // namespace
}  // namespace fdi
