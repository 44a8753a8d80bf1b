// Where `fdi bench` writes: shard names and default folders, the scratch folder, the report
// folder written whole, and shard files merged into the report of the unsharded run.

#include "fdi/bench_output.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <functional>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "bench_test_support.hpp"
#include "fdi/bench.hpp"
#include "fdi/error.hpp"
#include "fdi_test_support.hpp"

namespace fdi {
namespace {

namespace fs = std::filesystem;
using test::kFixedJudge;
using test::Loader;
using test::ShipChain;
using test::WriteShipScenarios;
using ::testing::HasSubstr;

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
  EXPECT_EQ(test::ConfigErrorOf([&] { ParseShard(std::string("1/2\0x", 5)); }),
            "--shard '1/2\\x00x': expected i/N with 1 <= i <= N, e.g. 2/8.");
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
    EXPECT_THAT(name, testing::EndsWith(".fdi-tmp." + std::to_string(::getpid())));
    ASSERT_TRUE(fs::is_directory(a.path()));
    EXPECT_TRUE(IsFdiFolder(a.path()));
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
  // Not written by fdi: not replaced, even with --force.
  EXPECT_THAT(test::ConfigErrorOf([&] {
                RunBenchToFolder(c->campaign, Loader(), BenchOptions{}, folder, true, table);
              }),
              HasSubstr("--force does not replace it"));
  EXPECT_EQ(table.str(), "");  // refused before any run
  EXPECT_EQ(test::ReadText(folder / "keep"), "old");
  test::WriteText(folder / kFolderMarker, "");

  const BenchWritten written =
      RunBenchToFolder(c->campaign, Loader(), BenchOptions{}, folder, true, table);
  EXPECT_EQ(written.folder, folder);
  // Two runs, each with its one gain fault.
  EXPECT_THAT(table.str(), HasSubstr("\n| fixed | engine_gain | 2 | 2 | "));
  EXPECT_EQ(Names(out), std::vector<std::string>{"report"});  // nothing left beside it
  EXPECT_FALSE(fs::exists(folder / "keep"));
  for (const char* file :
       {"bench.md", "bench.csv", "bench.json", "curve.csv", "curve.gp", "delays.csv", "delays.gp",
        "confusion.csv", "confusion-1.gp", "train.log"}) {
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
            "The shard file '" + s1.string() +
                "' exists already; pass --force to replace it, or -o to pick "
                "another.");
  // Not a shard file: not replaced, even with --force.
  EXPECT_THAT(
      test::ConfigErrorOf([&] { RunShardToFile(c->campaign, Loader(), options, s1, true); }),
      HasSubstr("is not a shard file of fdi bench, so --force does not replace it"));
  EXPECT_EQ(test::ReadText(s1), "old");
  // Two jobs (one chain, two runs): the first shard runs job 0, the second job 1.
  fs::remove(s1);
  EXPECT_EQ(RunShardToFile(c->campaign, Loader(), options, s1, false).jobs,
            std::vector<std::int64_t>{0});
  // A shard file is replaced with --force.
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
  for (const char* file :
       {"curve.csv", "delays.csv", "confusion.csv", "confusion-1.gp", "sensitivity.csv"}) {
    EXPECT_EQ(test::ReadText(merged / file), test::ReadText(whole / file)) << file;
  }
  const auto confusion_of = [](const fs::path& folder) {
    const std::string md = test::ReadText(folder / "bench.md");
    return md.substr(md.find("\n## Confusion matrices\n"));
  };
  EXPECT_EQ(confusion_of(merged), confusion_of(whole));
  EXPECT_THAT(confusion_of(whole), HasSubstr("\n### fixed\n\n| fault |"));
  for (const char* part : {"confusion", "sensitivity"}) {
    EXPECT_EQ(nlohmann::json::parse(test::ReadText(merged / "bench.json"))[part],
              nlohmann::json::parse(test::ReadText(whole / "bench.json"))[part])
        << part;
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
              ::testing::StartsWith(bad + " is not valid JSON: "));
  EXPECT_FALSE(fs::exists(c->dir / "m2"));

  // Without a folder, the merge goes to runs/<campaign> from where it runs.
  const fs::path cwd = fs::current_path();
  fs::current_path(c->dir.path());
  const BenchWritten by_default = MergeShardsToFolder({s1.string(), s2.string()}, "", false, table);
  fs::current_path(cwd);
  EXPECT_EQ(by_default.folder, fs::path("runs") / "small");
  EXPECT_TRUE(fs::is_regular_file(c->dir / "runs" / "small" / "bench.csv"));
}

// A shard of one chain and two runs holding job 1, with an episode and a residual, as JSON.
nlohmann::json ValidShard() {
  BenchResults b;
  b.campaign = "small";
  b.digest = "0123456789abcdef";
  b.shard_index = 1;
  b.shard_count = 2;
  b.chains.push_back(
      {"fixed", "fixed", "", "", {"engine_gain"}, {{"fixed_threshold", "1.0.0"}}, "[plant]\n"});
  b.runs = {{"test.ini", 1}, {"test.ini", 2}};
  b.target = "engine_gain";
  RunResult r;
  r.seed = 2;
  r.compute_seconds = 0.5;
  r.metrics.episodes.push_back({"engine_gain", 10.0, 20.0, true, 3.0, "engine_gain"});
  r.metrics.samples = 100;
  r.metrics.residuals.push_back({"r", RunningStats(3, 0.5, 1.0), {{"engine_gain", {}}}});
  b.jobs = {1};
  b.results = {r};
  return b.ToJson();
}

TEST(BenchOutput, ShardFilesOfTheWrongTypesOrRangesAreRefusedNamingTheKey) {
  struct Case {
    std::function<void(nlohmann::json&)> change;
    std::string message;  // after "s.json: "
  };
  const Case cases[] = {
      {[](auto& j) { j["shard"]["index"] = 1.5; },
       "'shard.index' holds 1.5, not an integer in "
       "[1, 2]."},
      {[](auto& j) { j["shard"]["index"] = 3; },
       "'shard.index' holds 3, not an integer in [1, 2]."},
      {[](auto& j) { j["shard"]["count"] = true; },
       "'shard.count' holds true, not an integer in "
       "[1, 100000]."},
      {[](auto& j) { j["campaign"] = "../../elsewhere"; },
       "'campaign' holds \"../../elsewhere\", not a campaign name (letters, digits, '_', '-' and "
       "'.', not first)."},
      {[](auto& j) { j["runs"][0]["seed"] = -1; }, "'runs[0].seed' holds -1, not an integer >= 0."},
      {[](auto& j) { j["jobs"][0]["seed"] = "2"; },
       "'jobs[0].seed' holds \"2\", not an integer >= 0."},
      {[](auto& j) { j["jobs"][0]["compute_seconds"] = -0.5; },
       "'jobs[0].compute_seconds' holds -0.5, not a finite number >= 0."},
      {[](auto& j) { j["jobs"][0]["metrics"]["samples"] = 99.5; },
       "'jobs[0].metrics.samples' holds 99.5, not an integer >= 0."},
      {[](auto& j) { j["jobs"][0]["metrics"]["episodes"][0]["detected"] = 1; },
       "'jobs[0].metrics.episodes[0].detected' holds 1, not true or false."},
      {[](auto& j) { j["jobs"][0]["metrics"]["residuals"][0]["fault_free"]["m2"] = -1.0; },
       "'jobs[0].metrics.residuals[0].fault_free.m2' holds -1.0, not a finite number >= 0."},
      {[](auto& j) { j["jobs"][0]["metrics"]["residuals"][0]["faults"][0] = {"engine_gain"}; },
       "'jobs[0].metrics.residuals[0].faults[0]' holds [\"engine_gain\"], not [fault, moments]."},
      {[](auto& j) { j["chains"][0]["faults"] = "engine_gain"; },
       "'chains[0].faults' holds \"engine_gain\", not an array."},
      {[](auto& j) { j["jobs"] = nlohmann::json::object(); }, "'jobs' holds {}, not an array."},
      {[](auto& j) { j["jobs"][0].erase("metrics"); }, "'jobs[0]' has no key 'metrics'."},
  };
  EXPECT_EQ(BenchResults::FromJson(ValidShard(), "s.json").jobs, std::vector<std::int64_t>{1});
  for (const Case& c : cases) {
    nlohmann::json j = ValidShard();
    c.change(j);
    EXPECT_EQ(test::ErrorOf([&] { BenchResults::FromJson(j, "s.json"); }), "s.json: " + c.message);
  }
}

TEST(BenchOutput, AShardFileWithAKeyTwiceOrLargerThanTheLimitIsRefused) {
  test::TempDir dir;
  const fs::path twice = dir / "twice.json";
  std::string text = ValidShard().dump();
  text.insert(1, "\"target\": \"pitch_leak\", ");
  test::WriteText(twice, text);
  std::ostringstream table;
  EXPECT_EQ(test::ErrorOf([&] { MergeShardsToFolder({twice.string()}, dir / "m", false, table); }),
            twice.string() + " is not valid JSON: the key 'target' is given twice in one object.");
  // A sparse file: its size is read, not its bytes.
  const fs::path big = dir / "big.json";
  test::WriteText(big, "");
  fs::resize_file(big, kMaxShardFileBytes + 1);
  EXPECT_EQ(test::ErrorOf([&] { MergeShardsToFolder({big.string()}, dir / "m", false, table); }),
            "'" + big.string() + "' is larger than 1 GiB, the most fdi reads of such a file.");
  EXPECT_FALSE(fs::exists(dir / "m"));
}

}  // namespace
}  // namespace fdi
