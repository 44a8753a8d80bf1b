// The confusion matrices of fdi bench: against hand computation on made-up episodes, through
// the dummies on real chains (every answer: a label, a shared label, unknown, ambiguous, missed),
// the same for any thread count and for merged shards, and their place in the report.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "bench_test_support.hpp"
#include "fdi/bench.hpp"
#include "fdi_test_support.hpp"

namespace fdi {
namespace {

namespace fs = std::filesystem;
using test::ConfusionText;
using test::Loader;
using ::testing::ElementsAre;
using ::testing::HasSubstr;

using Row = std::vector<std::int64_t>;

EpisodeResult Episode(const std::string& fault, bool detected, const std::string& isolated) {
  EpisodeResult e;
  e.fault = fault;
  e.detected = detected;
  e.isolated_as = isolated;
  return e;
}

RunResult Run(std::vector<EpisodeResult> episodes) {
  RunResult r;
  r.metrics.episodes = std::move(episodes);
  r.metrics.duration_s = 1000.0;
  r.metrics.samples = 1000;
  r.metrics.fault_free_s = 900.0;
  return r;
}

// Two chains on three runs. Chain a: gain isolated right, as another fault and without a label;
// a sensor fault missed and one isolated as unknown. Chain b: gain missed and ambiguous; a
// sensor fault under a shared label; no episode in its third run.
BenchResults MadeUpResults() {
  BenchResults b;
  b.campaign = "made_up";
  b.chains = {{"a", "a", "", "", {"gain"}, {}, ""}, {"b", "b", "", "", {"gain"}, {}, ""}};
  b.runs = {{"", 1}, {"", 2}, {"", 3}};
  b.jobs = {0, 1, 2, 3, 4, 5};
  b.results = {
      Run({Episode("sensor", false, ""), Episode("gain", true, "gain")}),
      Run({Episode("gain", true, "z_other")}),
      Run({Episode("gain", true, ""), Episode("sensor", true, "unknown")}),
      Run({Episode("gain", false, ""), Episode("sensor", true, "a|b")}),
      Run({Episode("gain", true, "ambiguous")}),
      Run({}),
  };
  return b;
}

TEST(BenchConfusion, AnEpisodeIsMissedNotIsolatedOrItsLabel) {
  EXPECT_EQ(ConfusionAnswer(Episode("gain", false, "")), "missed");
  EXPECT_EQ(ConfusionAnswer(Episode("gain", true, "")), "not isolated");
  EXPECT_EQ(ConfusionAnswer(Episode("gain", true, "gain|leak")), "gain|leak");
  EXPECT_EQ(ConfusionAnswer(Episode("gain", true, "unknown")), "unknown");
}

TEST(BenchConfusion, MatricesOfMadeUpEpisodesMatchHandComputation) {
  const auto m = ComputeConfusion(MadeUpResults());
  ASSERT_EQ(m.size(), 2u);
  EXPECT_EQ(m[0].chain, "a");
  // Rows sorted by fault; the labels sorted, then the four answers that name no fault.
  EXPECT_THAT(m[0].faults, ElementsAre("gain", "sensor"));
  EXPECT_THAT(m[0].answers,
              ElementsAre("gain", "z_other", "unknown", "ambiguous", "not isolated", "missed"));
  EXPECT_THAT(m[0].episodes, ElementsAre(Row{1, 1, 0, 0, 1, 0}, Row{0, 0, 1, 0, 0, 1}));
  EXPECT_EQ(m[1].chain, "b");
  EXPECT_THAT(m[1].faults, ElementsAre("gain", "sensor"));
  EXPECT_THAT(m[1].answers, ElementsAre("a|b", "unknown", "ambiguous", "not isolated", "missed"));
  EXPECT_THAT(m[1].episodes, ElementsAre(Row{0, 0, 1, 0, 1}, Row{1, 0, 0, 0, 0}));

  std::ostringstream table;
  PrintConfusionTable(table, m[1]);
  EXPECT_EQ(table.str(),
            "| fault | a|b | unknown | ambiguous | not isolated | missed |\n"
            "| --- | ---: | ---: | ---: | ---: | ---: |\n"
            "| gain | 0 | 0 | 1 | 0 | 1 |\n"
            "| sensor | 1 | 0 | 0 | 0 | 0 |\n");
}

TEST(BenchConfusion, AChainWithoutEpisodesHasNoRowAndTheAnswersThatNameNoFault) {
  BenchResults b = MadeUpResults();
  for (auto& r : b.results) r.metrics.episodes.clear();
  const auto m = ComputeConfusion(b);
  ASSERT_EQ(m.size(), 2u);
  EXPECT_TRUE(m[0].faults.empty());
  EXPECT_TRUE(m[0].episodes.empty());
  EXPECT_THAT(m[0].answers, ElementsAre("unknown", "ambiguous", "not isolated", "missed"));
  std::ostringstream table;
  PrintConfusionTable(table, m[0]);
  EXPECT_EQ(table.str(), "No fault episode.\n");
}

TEST(BenchConfusion, TheReportWritesTheMatricesInEveryForm) {
  test::TempDir dir;
  const std::string problem = WriteBenchReport(MadeUpResults(), dir.path());
  EXPECT_EQ(test::ReadText(dir / "confusion.csv"),
            "chain,fault,answer,episodes\n"
            "a,gain,gain,1\na,gain,z_other,1\na,gain,unknown,0\na,gain,ambiguous,0\n"
            "a,gain,not isolated,1\na,gain,missed,0\n"
            "a,sensor,gain,0\na,sensor,z_other,0\na,sensor,unknown,1\na,sensor,ambiguous,0\n"
            "a,sensor,not isolated,0\na,sensor,missed,1\n"
            "b,gain,a|b,0\nb,gain,unknown,0\nb,gain,ambiguous,1\nb,gain,not isolated,0\n"
            "b,gain,missed,1\n"
            "b,sensor,a|b,1\nb,sensor,unknown,0\nb,sensor,ambiguous,0\nb,sensor,not isolated,0\n"
            "b,sensor,missed,0\n");
  // bench.md: the table of figures as before, then a table per chain.
  const std::string md = test::ReadText(dir / "bench.md");
  std::ostringstream figures;
  PrintBenchTable(figures, ComputeFigures(MadeUpResults()));
  const auto confusion_at = md.find("\n## Confusion matrices\n");
  ASSERT_NE(confusion_at, std::string::npos);
  EXPECT_EQ(md.substr(0, confusion_at),
            "# fdi bench: made_up\n\n3 runs per chain.\n\n" + figures.str());
  EXPECT_THAT(md.substr(confusion_at),
              HasSubstr("\n### a\n\n| fault | gain | z_other | unknown |"));
  EXPECT_THAT(md.substr(confusion_at), HasSubstr("\n### b\n\n| fault | a|b | unknown |"));
  EXPECT_THAT(md, HasSubstr("| sensor | 0 | 0 | 1 | 0 | 0 | 1 |\n"));
  const auto json = nlohmann::json::parse(test::ReadText(dir / "bench.json"));
  ASSERT_EQ(json["confusion"].size(), 2u);
  EXPECT_EQ(json["confusion"][1]["chain"], "b");
  EXPECT_EQ(json["confusion"][1]["faults"], nlohmann::json({"gain", "sensor"}));
  EXPECT_EQ(json["confusion"][1]["answers"],
            nlohmann::json({"a|b", "unknown", "ambiguous", "not isolated", "missed"}));
  EXPECT_EQ(json["confusion"][1]["episodes"], nlohmann::json({{0, 0, 1, 0, 1}, {1, 0, 0, 0, 0}}));
  // A heat map per chain, numbered from 1, with the counts in its cells.
  for (const char* n : {"1", "2"}) {
    const fs::path gp = dir / ("confusion-" + std::string(n) + ".gp");
    ASSERT_TRUE(fs::is_regular_file(gp)) << gp;
    EXPECT_THAT(test::ReadText(gp),
                HasSubstr("set output \"confusion-" + std::string(n) + ".png\""));
    EXPECT_EQ(problem.empty(), fs::is_regular_file(dir / ("confusion-" + std::string(n) + ".png")))
        << problem;
  }
  EXPECT_FALSE(fs::exists(dir / "confusion-3.gp"));
  // Chain b's cells: answer (column), fault (row), share of the fault's episodes, count.
  EXPECT_THAT(test::ReadText(dir / "confusion-2.gp"),
              HasSubstr("$m << EOD\n0 0 0 0\n1 0 0 0\n2 0 0.5 1\n3 0 0 0\n4 0 0.5 1\n"
                        "0 1 1 1\n1 1 0 0\n"));
}

// ---- The dummies on ship chains -----------------------------------------------------------------

// Always on (`on`) or never (`off`), on the measured speed; no model to train.
std::string DummyChain(const std::string& tests) {
  return "[plant]\nplugin = ship_propulsion\nscenario = test.ini\n"
         "[detector.on]\nplugin = always_alarm\ninput = U_m\n"
         "[detector.off]\nplugin = never_alarm\ninput = U_m\n" +
         tests + "[run]\ngrace = 30\n";
}

std::string Test(const std::string& name, const std::string& detector, const std::string& faults) {
  return "[test." + name + "]\nresidual = U_m\ndetector = detector." + detector +
         "\nfaults = " + faults + "\n";
}

// Each run: a gain fault and a shaft speed sensor fault, at times the scenario fixes. Chains:
// never alarms; always, with one test that lists one fault (swept: engine_gain, then
// shaft_speed_high); one test that lists both faults (one signature: a shared label); a test per
// fault (both alarm: no fault explains both, unknown); one alarming test that lists both and a
// silent one per fault (two faults explain it equally: ambiguous).
struct DummyCampaign {
  test::TempDir dir;
  Campaign campaign;
};

std::unique_ptr<DummyCampaign> MakeDummyCampaign() {
  auto c = std::make_unique<DummyCampaign>();
  test::WriteText(c->dir / "test.ini",
                  "[scenario]\nduration = 1500\nmode = combinator\ninitial_lever = 0.7\n"
                  "lever = random\nlever_levels = 0.5 0.95\nlever_dwell = 200 500\nseed = 12\n"
                  "fault = engine_gain 300 200 -0.25\nfault = shaft_speed_high 900 200 0.2\n");
  test::WriteText(c->dir / "never.ini", DummyChain(Test("a", "off", "engine_gain")));
  test::WriteText(c->dir / "always.ini", DummyChain(Test("a", "on", "engine_gain")));
  test::WriteText(c->dir / "shared.ini",
                  DummyChain(Test("a", "on", "engine_gain shaft_speed_high")));
  test::WriteText(c->dir / "unknown.ini",
                  DummyChain(Test("a", "on", "engine_gain") + Test("b", "on", "shaft_speed_high")));
  test::WriteText(
      c->dir / "ambiguous.ini",
      DummyChain(Test("a", "on", "engine_gain shaft_speed_high") + Test("b", "off", "engine_gain") +
                 Test("c", "off", "shaft_speed_high")));
  test::WriteText(c->dir / "c.ini",
                  "[campaign]\nname = dummies\n"
                  "[generator]\nscenario = test.ini\nruns = 3\nbase_seed = 5\n"
                  "[chain.never]\nconfig = never.ini\n"
                  "[chain.always]\nconfig = always.ini\nsweep = test.a.faults\n"
                  "values = engine_gain shaft_speed_high\n"
                  "[chain.shared]\nconfig = shared.ini\n"
                  "[chain.unknown]\nconfig = unknown.ini\n"
                  "[chain.ambiguous]\nconfig = ambiguous.ini\n");
  c->campaign = Campaign::FromFile(c->dir / "c.ini", {});
  return c;
}

TEST(BenchConfusion, TheDummiesAnswerAsTheirTestsSayForAnyThreadCountAndShards) {
  const auto c = MakeDummyCampaign();
  std::ostringstream log;
  BenchOptions one;
  one.threads = 1;
  const BenchResults serial = RunCampaign(c->campaign, Loader(), one, log);
  const auto m = ComputeConfusion(serial);
  ASSERT_EQ(m.size(), 6u);
  const std::vector<std::string> none{"unknown", "ambiguous", "not isolated", "missed"};
  const auto with = [&](const std::string& label) {
    std::vector<std::string> answers{label};
    answers.insert(answers.end(), none.begin(), none.end());
    return answers;
  };
  // Three runs, each with one episode of each fault.
  const std::vector<std::string> faults{"engine_gain", "shaft_speed_high"};
  const std::vector<std::string> chains{
      "never", "always@engine_gain", "always@shaft_speed_high", "shared", "unknown", "ambiguous"};
  const std::vector<std::vector<std::string>> answers{none,
                                                      with("engine_gain"),
                                                      with("shaft_speed_high"),
                                                      with("engine_gain|shaft_speed_high"),
                                                      none,
                                                      none};
  const std::vector<Row> rows{{0, 0, 0, 3},    {3, 0, 0, 0, 0}, {3, 0, 0, 0, 0},
                              {3, 0, 0, 0, 0}, {3, 0, 0, 0},    {0, 3, 0, 0}};
  for (std::size_t k = 0; k < m.size(); ++k) {
    EXPECT_EQ(m[k].chain, chains[k]);
    EXPECT_EQ(m[k].faults, faults) << chains[k];
    EXPECT_EQ(m[k].answers, answers[k]) << chains[k];
    EXPECT_THAT(m[k].episodes, ElementsAre(rows[k], rows[k])) << chains[k];
  }

  BenchOptions three = one;
  three.threads = 3;
  EXPECT_EQ(ConfusionText(ComputeConfusion(RunCampaign(c->campaign, Loader(), three, log))),
            ConfusionText(m));
  std::vector<BenchResults> shards;
  for (const int i : {2, 0, 1}) {
    BenchOptions s = one;
    s.shard_index = i;
    s.shard_count = 3;
    shards.push_back(BenchResults::FromJson(RunCampaign(c->campaign, Loader(), s, log).ToJson(),
                                            "s" + std::to_string(i)));
  }
  const BenchResults merged = MergeShards(shards, {"s2", "s0", "s1"});
  EXPECT_EQ(ConfusionText(ComputeConfusion(merged)), ConfusionText(m));
}

}  // namespace
}  // namespace fdi
