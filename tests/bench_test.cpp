// fdi bench campaigns: the campaign file, the figures against hand computation, the dummies'
// figures through real chains, and results that do not depend on the thread count or on sharding
// (checked against a fresh chain per run). Where the report and the shards are written:
// bench_output_test.cpp; the confusion matrices: bench_confusion_test.cpp.

#include "fdi/bench.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <sstream>
#include <string>

#include "bench_test_support.hpp"
#include "fdi/bench_output.hpp"
#include "fdi/chain.hpp"
#include "fdi/config.hpp"
#include "fdi/error.hpp"
#include "fdi/loader.hpp"
#include "fdi_test_support.hpp"

namespace fdi {
namespace {

namespace fs = std::filesystem;
using test::kCusumJudge;
using test::kFixedJudge;
using test::Loader;
using test::ShipChain;
using test::WriteShipScenarios;
using ::testing::HasSubstr;

// ---- Figures against hand computation -----------------------------------------------------------

TEST(Bench, QuantileInterpolatesBetweenOrderStatistics) {
  EXPECT_TRUE(std::isnan(Quantile({}, 0.5)));
  EXPECT_EQ(Quantile({7.0}, 0.9), 7.0);
  // Order statistics 1 2 3 4: q = 0.9 sits at position 0.9 * 3 = 2.7, between 3 and 4.
  EXPECT_DOUBLE_EQ(Quantile({4.0, 1.0, 3.0, 2.0}, 0.9), 3.7);
  EXPECT_DOUBLE_EQ(Quantile({4.0, 1.0, 3.0, 2.0}, 0.5), 2.5);
  EXPECT_DOUBLE_EQ(Quantile({5.0, 1.0, 3.0}, 0.5), 3.0);
  EXPECT_EQ(Quantile({2.0, 9.0}, 0.0), 2.0);
  EXPECT_EQ(Quantile({2.0, 9.0}, 1.0), 9.0);
}

// An episode of 100 s, its alarm on for `alarm_s` of the time after detection.
EpisodeResult Episode(const std::string& fault, bool detected, double delay,
                      const std::string& isolated, double alarm_s = -1.0) {
  EpisodeResult e;
  e.fault = fault;
  e.detected = detected;
  e.delay_s = delay;
  e.isolated_as = isolated;
  e.start_s = 1000.0;
  e.end_s = 1100.0;
  e.alarm_s = alarm_s >= 0.0 ? alarm_s : detected ? 100.0 - delay : 0.0;
  return e;
}

RunResult MakeRun(std::vector<EpisodeResult> episodes, std::int64_t false_alarms,
                  double fault_free_s, double blind_s) {
  RunResult r;
  r.metrics.episodes = std::move(episodes);
  r.metrics.false_alarms = false_alarms;
  r.metrics.fault_free_s = fault_free_s;
  r.metrics.blind_time_s = blind_s;
  r.metrics.duration_s = 1000.0;
  r.metrics.samples = 1000;
  r.compute_seconds = 0.002;
  return r;
}

TEST(Bench, FiguresPerChainAndFaultMatchHandComputation) {
  BenchResults b;
  b.chains = {{"a", "a", "", "", {"gain"}, {}, ""}, {"b", "b", "", "", {}, {}, ""}};
  b.runs = {{"", 1}, {"", 2}, {"", 3}};
  b.jobs = {0, 1, 2, 3, 4, 5};
  b.results = {
      // chain a: gain detected after 10, 30 and 20 s (two isolated right), one sensor fault missed
      MakeRun({Episode("gain", true, 10.0, "gain"), Episode("sensor", false, 0.0, "")}, 1, 1800.0,
              100.0),
      // (its alarm held for 60 of the 70 s after detection: less than 90 %)
      MakeRun({Episode("gain", true, 30.0, "other", 60.0)}, 0, 1800.0, 0.0),
      MakeRun({Episode("gain", true, 20.0, "gain")}, 2, 3600.0, 50.0),
      // chain b: gain missed twice, detected once at 40 s unisolated; the sensor fault at 5 s
      MakeRun({Episode("gain", false, 0.0, ""), Episode("sensor", true, 5.0, "")}, 0, 3600.0, 0.0),
      MakeRun({Episode("gain", false, 0.0, "")}, 0, 3600.0, 0.0),
      MakeRun({Episode("gain", true, 40.0, "")}, 3, 3600.0, 0.0),
  };
  const auto f = ComputeFigures(b);
  ASSERT_EQ(f.size(), 4u);
  // Chain a, gain: 3 of 3; delays 10 20 30: median 20, p90 at position 1.8: 20 + 0.8 * 10.
  EXPECT_EQ(f[0].chain, "a");
  EXPECT_EQ(f[0].fault, "gain");
  EXPECT_EQ(f[0].episodes, 3);
  EXPECT_EQ(f[0].detected, 3);
  EXPECT_DOUBLE_EQ(f[0].detection_rate, 1.0);
  EXPECT_DOUBLE_EQ(f[0].median_delay_s, 20.0);
  EXPECT_DOUBLE_EQ(f[0].p90_delay_s, 28.0);
  EXPECT_DOUBLE_EQ(f[0].isolation_accuracy, 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(f[0].held_rate, 2.0 / 3.0);
  // 3 false alarms in 0.5 + 0.5 + 1 fault-free hours; blind 150 s of 3000 s.
  EXPECT_EQ(f[0].false_alarms, 3);
  EXPECT_DOUBLE_EQ(f[0].fault_free_h, 2.0);
  EXPECT_DOUBLE_EQ(f[0].false_alarms_per_hour, 1.5);
  EXPECT_DOUBLE_EQ(f[0].blind_share, 150.0 / 3000.0);
  // 6 ms over 3000 samples.
  EXPECT_NEAR(f[0].us_per_sample, 2.0, 1e-12);
  EXPECT_EQ(f[1].fault, "sensor");
  EXPECT_EQ(f[1].episodes, 1);
  EXPECT_EQ(f[1].detected, 0);
  EXPECT_EQ(f[1].detection_rate, 0.0);
  EXPECT_TRUE(std::isnan(f[1].median_delay_s));
  EXPECT_TRUE(std::isnan(f[1].isolation_accuracy));
  EXPECT_EQ(f[2].chain, "b");
  EXPECT_DOUBLE_EQ(f[2].detection_rate, 1.0 / 3.0);
  EXPECT_DOUBLE_EQ(f[2].median_delay_s, 40.0);
  EXPECT_DOUBLE_EQ(f[2].isolation_accuracy, 0.0);
  EXPECT_DOUBLE_EQ(f[2].held_rate, 1.0);
  EXPECT_DOUBLE_EQ(f[2].false_alarms_per_hour, 1.0);
  EXPECT_EQ(f[3].fault, "sensor");
  EXPECT_DOUBLE_EQ(f[3].detection_rate, 1.0);
  EXPECT_DOUBLE_EQ(f[3].median_delay_s, 5.0);

  std::ostringstream table;
  PrintBenchTable(table, f);
  EXPECT_THAT(table.str(),
              HasSubstr("| a | gain | 3 | 3 | 3 | 1 | 20 | 28 | 0.667 | 0.667 | 3 | 1.5 |"));
  EXPECT_THAT(table.str(), HasSubstr("| a | sensor | 3 | 1 | 0 | 0 | - | - | - |"));
}

// ---- Campaigns on the ship plant
// -------------------------------------------------------------------

struct ShipCampaign {
  test::TempDir dir;
  fs::path file;
};

std::unique_ptr<ShipCampaign> MakeShipCampaign(const std::string& extra_chains) {
  auto c = std::make_unique<ShipCampaign>();
  const fs::path& dir = c->dir.path();
  WriteShipScenarios(dir);
  test::WriteText(dir / "fixed.ini", ShipChain(dir, kFixedJudge));
  test::WriteText(dir / "cusum.ini", ShipChain(dir, kCusumJudge));
  c->file = dir / "campaign.ini";
  test::WriteText(c->file,
                  "[campaign]\ntrain = yes\n"
                  "[generator]\nscenario = test.ini\nruns = 7\nbase_seed = 40\n"
                  "[chain.fixed]\nconfig = fixed.ini\nsweep = threshold.fixed.k\n"
                  "values = 3 5\n"
                  "[chain.cusum]\nconfig = cusum.ini\n" +
                      extra_chains);
  return c;
}

// The results without what is measured (compute times, provenance) and without where the models
// were trained to, as text (a mismatch prints the first differing job, not the whole campaign).
std::string Comparable(const BenchResults& b) {
  nlohmann::json j = b.ToJson();
  j.erase("provenance");
  j.erase("shard");
  for (auto& chain : j["chains"]) chain.erase("config");
  for (auto& job : j["jobs"]) job.erase("compute_seconds");
  std::string text = j.dump();
  for (const auto& job : j["jobs"]) text += "\n" + job.dump();
  return text;
}

TEST(Bench, ResultsDoNotDependOnThreadsOrShardsAndMatchAFreshChainPerRun) {
  const auto c = MakeShipCampaign("");
  const Campaign campaign = Campaign::FromFile(c->file, {});
  ASSERT_EQ(campaign.chains.size(), 3u);
  EXPECT_EQ(campaign.chains[0].name, "fixed@3");
  EXPECT_EQ(campaign.chains[1].name, "fixed@5");
  EXPECT_EQ(campaign.runs.size(), 7u);
  EXPECT_EQ(campaign.runs.back().seed, 46u);
  std::ostringstream log;
  BenchOptions one;
  one.threads = 1;
  one.models_folder = c->dir / "models1";
  const BenchResults serial = RunCampaign(campaign, Loader(), one, log);
  BenchOptions three = one;
  three.threads = 3;
  three.models_folder = c->dir / "models3";
  const BenchResults parallel = RunCampaign(campaign, Loader(), three, log);
  EXPECT_EQ(Comparable(serial), Comparable(parallel));
  EXPECT_EQ(serial.jobs.size(), 21u);

  std::vector<BenchResults> shards;
  for (int i = 0; i < 3; ++i) {
    BenchOptions s = one;
    s.shard_index = i;
    s.shard_count = 3;
    s.models_folder = c->dir / ("models-shard" + std::to_string(i));
    shards.push_back(RunCampaign(campaign, Loader(), s, log));
  }
  EXPECT_EQ(shards[0].jobs.size() + shards[1].jobs.size() + shards[2].jobs.size(), 21u);
  // Through JSON, as `fdi bench merge` reads them, in any order.
  std::vector<BenchResults> read{BenchResults::FromJson(shards[2].ToJson(), "s3"),
                                 BenchResults::FromJson(shards[0].ToJson(), "s1"),
                                 BenchResults::FromJson(shards[1].ToJson(), "s2")};
  const BenchResults merged = MergeShards(read, {"s3", "s1", "s2"});
  EXPECT_EQ(Comparable(merged), Comparable(serial));

  // Each job against its own freshly built, trained chain.
  for (std::size_t chain = 0; chain < campaign.chains.size(); ++chain) {
    Config config = campaign.chains[chain].config;
    config.Override("model.speed.file=" + (c->dir / "fresh.json").string());
    config.Override("plant.scenario=" + (c->dir / "test.ini").string());
    for (const std::size_t run : {std::size_t{0}, std::size_t{6}}) {
      const auto fresh = Chain::Build(config, Loader());
      fresh->Train(log);
      const RunResult want = fresh->Run(campaign.runs[run].seed);
      const RunResult& got = serial.results[chain * campaign.runs.size() + run];
      EXPECT_EQ(got.metrics.ToJson(), want.metrics.ToJson())
          << campaign.chains[chain].name << " run " << run;
    }
  }
  // The gain fault is there in every run, and the runs differ.
  const auto figures = ComputeFigures(serial);
  ASSERT_FALSE(figures.empty());
  EXPECT_EQ(figures[0].fault, "engine_gain");
  EXPECT_EQ(figures[0].episodes, 7);
  EXPECT_NE(serial.results[0].metrics.ToJson(), serial.results[1].metrics.ToJson());

  // The confusion matrices: the same for any thread count and for the merged shards. The one
  // test lists engine_gain alone, so each detected episode is isolated as engine_gain and the
  // others are missed.
  // So are the sensitivity tables, byte for byte: the runs' moments merge in job order.
  const std::string sensitivity = test::SensitivityText(ComputeSensitivity(serial));
  EXPECT_EQ(test::SensitivityText(ComputeSensitivity(parallel)), sensitivity);
  EXPECT_EQ(test::SensitivityText(ComputeSensitivity(merged)), sensitivity);
  EXPECT_NE(sensitivity.find("\nengine_gain "), std::string::npos);
  const auto confusion = ComputeConfusion(serial);
  EXPECT_EQ(test::ConfusionText(ComputeConfusion(parallel)), test::ConfusionText(confusion));
  EXPECT_EQ(test::ConfusionText(ComputeConfusion(merged)), test::ConfusionText(confusion));
  ASSERT_EQ(confusion.size(), 3u);
  for (std::size_t chain = 0; chain < confusion.size(); ++chain) {
    const auto& m = confusion[chain];
    std::int64_t detected = 0;
    for (std::size_t run = 0; run < campaign.runs.size(); ++run) {
      for (const auto& e : serial.results[chain * campaign.runs.size() + run].metrics.episodes)
        detected += e.detected ? 1 : 0;
    }
    std::vector<std::string> answers{"unknown", "ambiguous", "not isolated", "missed"};
    std::vector<std::int64_t> row{0, 0, 0, 7 - detected};
    if (detected > 0) {
      answers.insert(answers.begin(), "engine_gain");
      row.insert(row.begin(), detected);
    }
    EXPECT_EQ(m.chain, campaign.chains[chain].name);
    EXPECT_EQ(m.faults, std::vector<std::string>{"engine_gain"}) << m.chain;
    EXPECT_EQ(m.answers, answers) << m.chain;
    EXPECT_EQ(m.episodes, std::vector<std::vector<std::int64_t>>{row}) << m.chain;
  }

  // A missing or repeated shard, or a shard of another campaign, is refused.
  EXPECT_THAT(
      [&] {
        try {
          MergeShards({shards[0], shards[1]}, {"a", "b"});
        } catch (const DataError& e) {
          throw std::runtime_error(e.what());
        }
      },
      ::testing::ThrowsMessage<std::runtime_error>(HasSubstr("miss job")));
  EXPECT_THAT(
      [&] {
        try {
          MergeShards({shards[0], shards[1], shards[2], shards[1]}, {"a", "b", "c", "d"});
        } catch (const DataError& e) {
          throw std::runtime_error(e.what());
        }
      },
      ::testing::ThrowsMessage<std::runtime_error>(HasSubstr("repeat")));
  BenchResults other = shards[2];
  other.digest = "0000000000000000";
  EXPECT_THAT(
      [&] {
        try {
          MergeShards({shards[0], shards[1], other}, {"a", "b", "c"});
        } catch (const DataError& e) {
          throw std::runtime_error(e.what());
        }
      },
      ::testing::ThrowsMessage<std::runtime_error>(HasSubstr("c: its campaign")));
}

TEST(Bench, TheDummiesDetectAllOrNothingWithTheFalseAlarmsExpected) {
  const auto c = MakeShipCampaign(
      "[chain.never]\nconfig = never.ini\n"
      "[chain.always]\nconfig = always.ini\n");
  test::WriteText(c->dir / "never.ini",
                  ShipChain(c->dir.path(),
                            "[detector.never]\nplugin = never_alarm\ninput = r_U\n"
                            "[test.speed]\nresidual = r_U\ndetector = detector.never\n"
                            "faults = engine_gain\n"));
  test::WriteText(c->dir / "always.ini",
                  ShipChain(c->dir.path(),
                            "[detector.always]\nplugin = always_alarm\ninput = r_U\n"
                            "[test.speed]\nresidual = r_U\ndetector = detector.always\n"
                            "faults = engine_gain\n"));
  const Campaign campaign = Campaign::FromFile(c->file, {});
  std::ostringstream log;
  BenchOptions options;
  options.models_folder = c->dir / "models";
  const BenchResults results = RunCampaign(campaign, Loader(), options, log);
  const auto figures = ComputeFigures(results);
  const BenchFigures* never = nullptr;
  const BenchFigures* always = nullptr;
  for (const auto& f : figures) {
    if (f.chain == "never") never = &f;
    if (f.chain == "always") always = &f;
  }
  ASSERT_NE(never, nullptr);
  ASSERT_NE(always, nullptr);
  EXPECT_EQ(never->episodes, 7);
  EXPECT_EQ(never->detection_rate, 0.0);
  EXPECT_EQ(never->false_alarms, 0);
  EXPECT_EQ(never->false_alarms_per_hour, 0.0);
  EXPECT_EQ(always->detection_rate, 1.0);
  // On from the first decision, the alarm never falls: delay 0, one false alarm per run (its
  // rising edge, at a fault-free sample after warm-up).
  EXPECT_EQ(always->median_delay_s, 0.0);
  EXPECT_EQ(always->p90_delay_s, 0.0);
  EXPECT_EQ(always->false_alarms, 7);
  EXPECT_DOUBLE_EQ(always->false_alarms_per_hour, 7.0 / always->fault_free_h);
  EXPECT_EQ(always->isolation_accuracy, 1.0);
}

// ---- The campaign file
// ---------------------------------------------------------------------------

std::string CampaignError(const std::string& text) {
  test::TempDir dir;
  WriteShipScenarios(dir.path());
  test::WriteText(dir / "fixed.ini", ShipChain(dir.path(), kFixedJudge));
  test::WriteText(dir / "c.ini", text);
  return test::ConfigErrorOf([&] { Campaign::FromFile(dir / "c.ini", {}); });
}

TEST(Bench, AnUnknownSweptKeyNamesTheChainAndTheKey) {
  test::TempDir dir;
  WriteShipScenarios(dir.path());
  test::WriteText(dir / "fixed.ini", ShipChain(dir.path(), kFixedJudge));
  test::WriteText(dir / "c.ini",
                  "[campaign]\ntrain = no\n[generator]\nscenario = test.ini\n"
                  "runs = 2\n[chain.a]\nconfig = fixed.ini\n"
                  "sweep = threshold.fixed.kk\nvalues = 3\n");
  const Campaign campaign = Campaign::FromFile(dir / "c.ini", {});
  std::ostringstream log;
  const std::string m =
      test::ConfigErrorOf([&] { RunCampaign(campaign, Loader(), BenchOptions{}, log); });
  EXPECT_THAT(m, HasSubstr("chain a@3: "));
  EXPECT_THAT(m, HasSubstr("has no key 'kk'; did you mean 'k'?"));
}

TEST(Bench, CampaignFileErrorsNameFileLineAndKey) {
  const std::string chain = "[chain.a]\nconfig = fixed.ini\n";
  const std::string runs = "[generator]\nscenario = test.ini\nruns = 3\n";
  EXPECT_THAT(CampaignError(runs + chain + "[plant]\nplugin = x\n"),
              HasSubstr("c.ini:6: a campaign has no section [plant]"));
  EXPECT_THAT(CampaignError(chain), HasSubstr("the campaign has no runs"));
  EXPECT_THAT(CampaignError(runs), HasSubstr("no [chain.NAME] section"));
  EXPECT_THAT(CampaignError(runs + "[chain.a]\nconfig = fixed.ini\nsweep = threshold.fixed.k\n"),
              HasSubstr("needs both 'sweep = SECTION.KEY' and 'values"));
  EXPECT_THAT(CampaignError("[generator]\nscenario = test.ini\nruns = 0\n" + chain),
              HasSubstr("c.ini:3"));
  EXPECT_THAT(CampaignError(runs + "[chain.a]\nconfig = nowhere.ini\n"),
              HasSubstr("c.ini:4: [chain.a] config = "));
  EXPECT_THAT(CampaignError(runs + "[chain.a]\nconfig = nowhere.ini\n"), HasSubstr("nowhere.ini"));
  EXPECT_THAT(CampaignError(runs + "[chain.a]\nconfg = fixed.ini\n"),
              HasSubstr("did you mean 'config'?"));
  EXPECT_THAT(CampaignError("[scenarios]\nfile = test.ini\nseeds = 3-1\n" + chain),
              HasSubstr("'3-1' is not a seed or a range"));
  EXPECT_THAT(CampaignError(runs + "[chain.a]\nconfig = fixed.ini\nset = threshold.fixed\n"),
              HasSubstr("expected section.key=value"));
  EXPECT_THAT(CampaignError(runs + "[chain.a]\nconfig = fixed.ini\nsweep = threshold.fixed.k\n"
                                   "values = 3 4 3\n"),
              HasSubstr("two chains are named a@3"));
}

TEST(Bench, AChainsSetTakesARelativePathFromTheCampaignFilesFolder) {
  // The chain config lives in chains/, its scenarios beside it; the campaign sets the plant's
  // scenario to one beside the campaign file.
  test::TempDir dir;
  fs::create_directories(dir / "chains");
  WriteShipScenarios(dir / "chains");
  WriteShipScenarios(dir.path());
  test::WriteText(dir / "chains" / "fixed.ini", ShipChain(dir.path(), kFixedJudge));
  test::WriteText(dir / "c.ini",
                  "[campaign]\ntrain = no\n[scenarios]\nseeds = 1\n[chain.a]\n"
                  "config = chains/fixed.ini\nset = plant.scenario=test.ini\n");
  const Campaign campaign = Campaign::FromFile(dir / "c.ini", {});
  ASSERT_EQ(campaign.chains.size(), 1u);
  const auto chain = Chain::Build(campaign.chains[0].config, Loader());
  EXPECT_EQ(chain->resolved()[0].GetPath("scenario"), (dir / "test.ini").lexically_normal());
}

TEST(Bench, SeedListsRefuseASeedTwiceAndMoreThanTheLimit) {
  struct Case {
    std::string seeds;
    std::string message;
  };
  std::string eleven_million;
  for (int i = 0; i < 11; ++i) {
    eleven_million += (i > 0 ? "," : "") + std::to_string(i * 1000000 + 1) + "-" +
                      std::to_string((i + 1) * 1000000);
  }
  const Case cases[] = {
      {"1-5,3", "--seeds: '3' repeats seed 3 of '1-5'; list each seed once."},
      {"7, 7", "--seeds: '7' repeats seed 7 of '7'; list each seed once."},
      {"10-20,1-10", "--seeds: '1-10' repeats seed 10 of '10-20'; list each seed once."},
      {eleven_million,
       "--seeds: '10000001-11000000' makes more than the 10000000 seeds a list may have."},
  };
  for (const Case& c : cases) {
    EXPECT_EQ(test::ConfigErrorOf([&] { ParseSeeds(c.seeds, "--seeds"); }), c.message);
  }
  EXPECT_EQ(ParseSeeds("1-3,5", "--seeds"), (std::vector<std::uint64_t>{1, 2, 3, 5}));
  // The largest seed ends its range.
  EXPECT_EQ(ParseSeeds("9223372036854775806-9223372036854775807", "--seeds"),
            (std::vector<std::uint64_t>{9223372036854775806u, 9223372036854775807u}));
}

TEST(Bench, CampaignLimitsAndNamesAreErrorsNamingTheSection) {
  const std::string chain = "[chain.a]\nconfig = fixed.ini\n";
  std::string files;
  for (int i = 0; i < 11; ++i) files += "file = test.ini\n";
  EXPECT_THAT(CampaignError("[scenarios]\n" + files + "seeds = 1-1000000\n" + chain),
              HasSubstr("c.ini:1: [scenarios] makes 11000000 runs (11 scenarios times 1000000 "
                        "seeds), with 0 of [generator] more than the 10000000 a campaign may "
                        "have."));
  std::string values;
  for (std::size_t i = 0; i <= kMaxChains; ++i) values += " " + std::to_string(i);
  EXPECT_THAT(CampaignError("[generator]\nscenario = test.ini\nruns = 1\n[chain.a]\n"
                            "config = fixed.ini\nsweep = threshold.fixed.k\nvalues =" +
                            values + "\n"),
              HasSubstr("c.ini:4: [chain.a] values make more than the 10000 chains a campaign "
                        "may have."));
  EXPECT_THAT(CampaignError("[campaign]\nname = ../elsewhere\n[generator]\nscenario = test.ini\n"
                            "runs = 1\n" +
                            chain),
              HasSubstr("c.ini:1: [campaign] name = '../elsewhere' cannot name the report folder "
                        "and the shard files"));
}

TEST(Bench, ConfigsAndVariantsMakeDistinctlyNamedChains) {
  test::TempDir dir;
  WriteShipScenarios(dir.path());
  for (const char* sub : {"a", "b"}) {
    fs::create_directories(dir / sub);
    test::WriteText(dir / sub / "fixed.ini", ShipChain(dir.path(), kFixedJudge));
  }
  const std::string a = (dir / "a" / "fixed.ini").string();
  const std::string b = (dir / "b" / "fixed.ini").string();
  EXPECT_THAT(test::ConfigErrorOf([&] {
                Campaign::FromConfigs({a, b}, {}, {1}, {});
              }),
              HasSubstr("two chains are named 'fixed'"));
  EXPECT_THAT(
      test::ConfigErrorOf([&] {
        Campaign::FromConfigs({a}, {"k4:threshold.fixed.k=4", "k4:threshold.fixed.k=5"}, {1}, {});
      }),
      HasSubstr("two chains are named 'fixed/k4'"));
  EXPECT_EQ(test::ConfigErrorOf(
                [&] { Campaign::FromConfigs({a}, {"k/4:threshold.fixed.k=4"}, {1}, {}); }),
            "--variant 'k/4:threshold.fixed.k=4': the name 'k/4' is not letters, digits, '_', "
            "'-' and '.'.");
  EXPECT_EQ(Campaign::FromConfigs({a}, {"k4:threshold.fixed.k=4"}, {1}, {}).chains.size(), 2u);
}

}  // namespace
}  // namespace fdi
