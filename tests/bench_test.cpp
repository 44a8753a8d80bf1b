// fdi bench campaigns: the campaign file, the figures against hand computation, the dummies'
// figures through real chains, results that do not depend on the thread count or on sharding
// (checked against a fresh chain per run), and where the report and the shards are written.

#include "fdi/bench.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <sstream>
#include <string>

#include "fdi/bench_output.hpp"
#include "fdi/chain.hpp"
#include "fdi/config.hpp"
#include "fdi/error.hpp"
#include "fdi/loader.hpp"
#include "fdi_test_support.hpp"

namespace fdi {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

const PluginLoader& Loader() {
  static const PluginLoader loader = PluginLoader::BuiltIn();
  return loader;
}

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

EpisodeResult Episode(const std::string& fault, bool detected, double delay,
                      const std::string& isolated) {
  EpisodeResult e;
  e.fault = fault;
  e.detected = detected;
  e.delay_s = delay;
  e.isolated_as = isolated;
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
      MakeRun({Episode("gain", true, 30.0, "other")}, 0, 1800.0, 0.0),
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
  EXPECT_DOUBLE_EQ(f[2].false_alarms_per_hour, 1.0);
  EXPECT_EQ(f[3].fault, "sensor");
  EXPECT_DOUBLE_EQ(f[3].detection_rate, 1.0);
  EXPECT_DOUBLE_EQ(f[3].median_delay_s, 5.0);

  std::ostringstream table;
  PrintBenchTable(table, f);
  EXPECT_THAT(table.str(), HasSubstr("| a | gain | 3 | 3 | 3 | 1 | 20 | 28 | 0.667 | 3 | 1.5 |"));
  EXPECT_THAT(table.str(), HasSubstr("| a | sensor | 3 | 1 | 0 | 0 | - | - | - |"));
}

// ---- Campaigns on the ship plant
// -------------------------------------------------------------------

// A ship chain with a linear model of the speed (fast to train), judged by fixed limits and by a
// CUSUM, or by a dummy.
std::string ShipChain(const fs::path& dir, const std::string& judge) {
  return "[plant]\nplugin = ship_propulsion\nscenario = test.ini\n"
         "[data.train]\nplugin = ship_propulsion\nscenario = train.ini\n"
         "[train]\ndata = data.train\n"
         "[model.speed]\nplugin = linear\ninputs = theta_m Y_m U_m[-25]\ntarget = U_m\n"
         "output = U_hat\nfile = " +
         (dir / "unused.json").string() +
         "\n"
         "[residual.speed]\nplugin = difference\nmeasured = U_m\nestimate = U_hat\noutput = r_U\n"
         "window = 20\n" +
         judge + "[run]\ngrace = 30\n";
}

const char* const kFixedJudge =
    "[threshold.fixed]\nplugin = fixed_threshold\nk = 5\nresidual = r_U\n"
    "[test.speed]\nresidual = r_U\nthreshold = threshold.fixed\nfaults = engine_gain\n";
const char* const kCusumJudge =
    "[detector.cusum]\nplugin = two_sided_cusum\ninput = r_U\nscale = sigma\nthreshold = 30\n"
    "[test.speed]\nresidual = r_U\ndetector = detector.cusum\nfaults = engine_gain\n";

struct ShipCampaign {
  test::TempDir dir;
  fs::path file;
};

// Random lever; a gain fault whose time the scenario fixes; the run seed draws the noise and the
// profile.
void WriteShipScenarios(const fs::path& dir) {
  test::WriteText(dir / "train.ini",
                  "[scenario]\nduration = 3000\nmode = combinator\ninitial_lever = 0.7\n"
                  "lever = random\nlever_levels = 0.4 0.95\nlever_dwell = 200 500\nseed = 11\n");
  test::WriteText(dir / "test.ini",
                  "[scenario]\nduration = 1500\nmode = combinator\ninitial_lever = 0.7\n"
                  "lever = random\nlever_levels = 0.5 0.95\nlever_dwell = 200 500\nseed = 12\n"
                  "fault = engine_gain 700 400 -0.25\n");
}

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

// ---- Where the report and the shards go
// --------------------------------------------------------------------

TEST(BenchOutput, ParseShardReadsIOfNCountingFromOne) {
  EXPECT_EQ(ParseShard("1/1"), std::make_pair(0, 1));
  EXPECT_EQ(ParseShard("2/8"), std::make_pair(1, 8));
  EXPECT_EQ(ParseShard("8/8"), std::make_pair(7, 8));
  EXPECT_EQ(ParseShard("100000/100000"), std::make_pair(99999, 100000));
}

TEST(BenchOutput, ParseShardRefusesAnythingButIOfNWithinItsCount) {
  for (const std::string text : {"0/2", "3/2", "2", "/2", "2/", "a/b", "1/0", "-1/2", "1/-2",
                                 "1/2/3", "1/100001", "100001/100001", ""}) {
    EXPECT_EQ(test::ConfigErrorOf([&] { ParseShard(text); }),
              "--shard '" + text + "': expected i/N with 1 <= i <= N, e.g. 2/8.")
        << text;
  }
}

TEST(BenchOutput, DefaultNamesCountShardsFromOne) {
  EXPECT_EQ(DefaultShardFile("ship", 0, 2), fs::path("ship.shard-1-of-2.json"));
  EXPECT_EQ(DefaultShardFile("bench", 7, 8), fs::path("bench.shard-8-of-8.json"));
  EXPECT_EQ(DefaultBenchFolder("ship"), fs::path("runs") / "ship");
}

TEST(BenchOutput, AScratchFolderIsItsOwnAndGoesWithEverythingInIt) {
  fs::path kept;
  {
    const ScratchFolder a;
    const ScratchFolder b;
    kept = a.path();
    EXPECT_NE(a.path(), b.path());
    const std::string name = a.path().filename().string();
    EXPECT_EQ(a.path(), fs::temp_directory_path() / name);
    EXPECT_EQ(name.substr(0, 10), "fdi-bench-");
    EXPECT_EQ(name.size(), 16u);
    ASSERT_TRUE(fs::is_directory(a.path()));
    fs::create_directories(a.path() / "training-1");
    test::WriteText(a.path() / "training-1" / "model.json", "{}");
  }
  EXPECT_FALSE(fs::exists(kept));
}

// A campaign of one chain on two runs of the ship, whose model is trained first.
struct SmallCampaign {
  test::TempDir dir;
  Campaign campaign;
};

std::unique_ptr<SmallCampaign> MakeSmallCampaign() {
  auto c = std::make_unique<SmallCampaign>();
  WriteShipScenarios(c->dir.path());
  test::WriteText(c->dir / "fixed.ini", ShipChain(c->dir.path(), kFixedJudge));
  test::WriteText(c->dir / "c.ini",
                  "[campaign]\nname = small\ntrain = yes\n"
                  "[generator]\nscenario = test.ini\nruns = 2\nbase_seed = 40\n"
                  "[chain.fixed]\nconfig = fixed.ini\n");
  c->campaign = Campaign::FromFile(c->dir / "c.ini", {});
  return c;
}

// A CSV without its last column (the compute time, a measurement).
std::string WithoutLastColumn(const std::string& csv) {
  std::string out;
  std::istringstream lines(csv);
  for (std::string line; std::getline(lines, line);) out += line.substr(0, line.rfind(',')) + "\n";
  return out;
}

std::vector<std::string> Names(const fs::path& folder) {
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(folder)) {
    names.push_back(entry.path().filename().string());
  }
  std::sort(names.begin(), names.end());
  return names;
}

std::string RunFolderExists(const fs::path& folder) {
  return "The run folder '" + folder.string() +
         "' exists already; pass --force to replace it, or -o to pick another.";
}

TEST(BenchOutput, TheReportFolderIsRefusedIfItExistsUnlessForcedAndWrittenWhole) {
  const auto c = MakeSmallCampaign();
  const fs::path out = c->dir / "out";
  const fs::path folder = out / "report";
  fs::create_directories(folder);
  test::WriteText(folder / "keep", "old");
  std::ostringstream table;
  EXPECT_EQ(test::ConfigErrorOf([&] {
              RunBenchToFolder(c->campaign, Loader(), BenchOptions{}, folder, false, table);
            }),
            RunFolderExists(folder));
  EXPECT_EQ(table.str(), "");  // refused before any run
  EXPECT_EQ(test::ReadText(folder / "keep"), "old");

  const BenchWritten written =
      RunBenchToFolder(c->campaign, Loader(), BenchOptions{}, folder, true, table);
  EXPECT_EQ(written.folder, folder);
  // Two runs, each with its one gain fault.
  EXPECT_THAT(table.str(), HasSubstr("\n| fixed | engine_gain | 2 | 2 | "));
  EXPECT_EQ(Names(out), std::vector<std::string>{"report"});  // nothing left beside it
  EXPECT_FALSE(fs::exists(folder / "keep"));
  for (const char* file : {"bench.md", "bench.csv", "bench.json", "curve.csv", "curve.gp",
                           "delays.csv", "delays.gp", "train.log"}) {
    EXPECT_TRUE(fs::is_regular_file(folder / file)) << file;
  }
  EXPECT_EQ(written.problem.empty(), fs::exists(folder / "curve.png")) << written.problem;
  // The model is trained into the folder's models/, and the report names it there.
  const fs::path model = fs::absolute(folder / "models" / "training-1" / "model.speed.json");
  EXPECT_TRUE(fs::is_regular_file(model));
  EXPECT_FALSE(fs::exists(c->dir / "unused.json"));
  EXPECT_EQ(test::ReadText(folder / "train.log").substr(0, 28), "training fixed (training 1)\n");
  const auto json = nlohmann::json::parse(test::ReadText(folder / "bench.json"));
  EXPECT_EQ(json["provenance"]["trained"][0]["file"], model.string());
  EXPECT_THAT(json["chains"][0]["config"].get<std::string>(),
              HasSubstr("file = " + model.string() + "\n"));
}

TEST(BenchOutput, WithoutAFolderOnlyTheTableIsPrinted) {
  const auto c = MakeSmallCampaign();
  std::ostringstream table;
  const BenchWritten written =
      RunBenchToFolder(c->campaign, Loader(), BenchOptions{}, "", false, table);
  EXPECT_EQ(written.folder, fs::path());
  EXPECT_EQ(written.problem, "");
  EXPECT_THAT(table.str(), HasSubstr("\n| fixed | engine_gain | 2 | 2 | "));
  // Trained elsewhere than the config's model file, into a folder of its own.
  EXPECT_FALSE(fs::exists(c->dir / "unused.json"));
  EXPECT_EQ(Names(c->dir.path()),
            (std::vector<std::string>{"c.ini", "fixed.ini", "test.ini", "train.ini"}));
}

TEST(BenchOutput, ShardFilesAreRefusedIfTheyExistUnlessForcedAndMergeToTheWholeReport) {
  const auto c = MakeSmallCampaign();
  const fs::path s1 = c->dir / "s1.json", s2 = c->dir / "s2.json";
  test::WriteText(s1, "old");
  BenchOptions options;
  options.shard_count = 2;
  EXPECT_EQ(test::ConfigErrorOf([&] { RunShardToFile(c->campaign, Loader(), options, s1, false); }),
            "'" + s1.string() +
                "' exists already; pass --force to replace it, or -o to pick "
                "another.");
  EXPECT_EQ(test::ReadText(s1), "old");
  // Two jobs (one chain, two runs): the first shard runs job 0, the second job 1.
  EXPECT_EQ(RunShardToFile(c->campaign, Loader(), options, s1, true).jobs,
            std::vector<std::int64_t>{0});
  options.shard_index = 1;
  EXPECT_EQ(RunShardToFile(c->campaign, Loader(), options, s2, false).jobs,
            std::vector<std::int64_t>{1});
  const BenchResults read = BenchResults::FromJson(nlohmann::json::parse(test::ReadText(s2)), "s2");
  EXPECT_EQ(read.shard_index, 1);
  EXPECT_EQ(read.shard_count, 2);
  EXPECT_EQ(read.jobs, std::vector<std::int64_t>{1});

  std::ostringstream table;
  const fs::path merged = c->dir / "merged";
  const BenchWritten written =
      MergeShardsToFolder({s2.string(), s1.string()}, merged, false, table);
  EXPECT_EQ(written.folder, merged);
  EXPECT_THAT(table.str(), HasSubstr("\n| fixed | engine_gain | 2 | 2 | "));
  const fs::path whole = c->dir / "whole";
  RunBenchToFolder(c->campaign, Loader(), BenchOptions{}, whole, false, table);
  EXPECT_EQ(WithoutLastColumn(test::ReadText(merged / "bench.csv")),
            WithoutLastColumn(test::ReadText(whole / "bench.csv")));
  for (const char* file : {"curve.csv", "delays.csv"}) {
    EXPECT_EQ(test::ReadText(merged / file), test::ReadText(whole / file)) << file;
  }
  EXPECT_FALSE(fs::exists(merged / "train.log"));  // a shard keeps no training log

  EXPECT_EQ(test::ConfigErrorOf([&] {
              MergeShardsToFolder({s1.string(), s2.string()}, merged, false, table);
            }),
            RunFolderExists(merged));
  EXPECT_EQ(MergeShardsToFolder({s1.string(), s2.string()}, merged, true, table).folder, merged);
  test::WriteText(c->dir / "bad.json", "not json");
  const std::string bad = (c->dir / "bad.json").string();
  EXPECT_THAT(test::ErrorOf([&] {
                MergeShardsToFolder({s1.string(), bad}, c->dir / "m2", false, table);
              }),
              ::testing::StartsWith(bad + ": not JSON ("));
  EXPECT_FALSE(fs::exists(c->dir / "m2"));

  // Without a folder, the merge goes to runs/<campaign> from where it runs.
  const fs::path cwd = fs::current_path();
  fs::current_path(c->dir.path());
  const BenchWritten by_default = MergeShardsToFolder({s1.string(), s2.string()}, "", false, table);
  fs::current_path(cwd);
  EXPECT_EQ(by_default.folder, fs::path("runs") / "small");
  EXPECT_TRUE(fs::is_regular_file(c->dir / "runs" / "small" / "bench.csv"));
}

}  // namespace
}  // namespace fdi
