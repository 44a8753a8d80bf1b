// The paper's chain end to end (examples/ship/paper.ini: ship plant, MLP, windowed residual,
// Lemma-1 threshold, adaptive CUSUM gate, decision) on a shortened test scenario: the network is
// trained on the two training scenarios of examples/ship, then a 3600 s run with a shaft speed
// sensor fault and an engine gain fault checks the outcome the README reports. Alongside, the
// claims the README makes about the other Lemma-1 methods: the box bound with the margin misses
// the gain fault, and without a margin both box and exact raise false alarms.

#include <gtest/gtest.h>

#include <filesystem>
#include <memory>
#include <sstream>
#include <string>

#include "fdi/chain.hpp"
#include "fdi/config.hpp"
#include "fdi/loader.hpp"
#include "fdi_test_support.hpp"

namespace fdi {
namespace {

namespace fs = std::filesystem;

const fs::path kShip = fs::path(FDI_SOURCE_DIR) / "examples" / "ship";

// paper_test.ini in half the time: steady at lever 0.9 for the sensor fault, a step down and up,
// the gain fault at lever 0.85 as in the paper's run.
constexpr const char* kShortScenario = R"(
[scenario]
duration = 3600
sample_period = 1.0
seed = 1
mode = combinator
initial_lever = 0.7
lever = 600:0.9, 1600:0.6, 2300:0.85
fault = shaft_speed_high 1000 500 0.25
fault = engine_gain 2900 500 -0.20
)";

// paper.ini with the model file and the plant's scenario in `dir`, and one line of it replaced.
std::string PaperConfig(const test::TempDir& dir, const std::string& line = "",
                        const std::string& by = "") {
  std::string text = test::ReadText(kShip / "paper.ini");
  const auto replace = [&](const std::string& from, const std::string& to) {
    const auto at = text.find(from);
    if (at == std::string::npos) throw std::runtime_error("paper.ini has no '" + from + "'");
    text.replace(at, from.size(), to);
  };
  replace("file = models/paper_speed_mlp.json", "file = " + (dir / "speed_mlp.json").string());
  replace("[plant]\nplugin = ship_propulsion\nscenario = paper_test.ini",
          "[plant]\nplugin = ship_propulsion\nscenario = " + (dir / "short.ini").string());
  if (!line.empty()) replace(line + "\n", by + "\n");
  return text;
}

std::unique_ptr<Chain> Build(const std::string& text) {
  static const PluginLoader loader = PluginLoader::BuiltIn();
  return Chain::Build(Config::FromText(text, "paper.ini", kShip), loader);
}

const EpisodeResult* Episode(const MetricsSummary& m, const std::string& fault) {
  for (const auto& e : m.episodes) {
    if (e.fault == fault) return &e;
  }
  return nullptr;
}

// One test, so the network is trained once (training is most of the time under the sanitizers).
TEST(PaperChain, DetectsTheGainFaultAndNothingElseWhereTheOtherBoundsFallShort) {
  test::TempDir dir;
  test::WriteText(dir / "short.ini", kShortScenario);
  {
    auto chain = Build(PaperConfig(dir));
    std::ostringstream log;
    chain->Train(log);
  }
  {
    SCOPED_TRACE("the shipped chain, seed 1");
    auto chain = Build(PaperConfig(dir));
    const MetricsSummary m = chain->Run(1).metrics;
    ASSERT_EQ(m.episodes.size(), 2u);
    const EpisodeResult* gain = Episode(m, "engine_gain");
    const EpisodeResult* sensor = Episode(m, "shaft_speed_high");
    ASSERT_NE(gain, nullptr);
    ASSERT_NE(sensor, nullptr);
    EXPECT_TRUE(gain->detected);
    EXPECT_LE(gain->delay_s, 150.0);
    EXPECT_EQ(gain->isolated_as, "engine_gain");
    EXPECT_FALSE(sensor->detected);
    EXPECT_EQ(m.false_alarms, 0);
    // The gate suspends the test during the lever steps and the fault transients, not for long.
    EXPECT_GT(m.blind_time_s, 0.0);
    EXPECT_LT(m.blind_time_s, 0.15 * m.duration_s);
    // Other noise seeds.
    for (const std::uint64_t seed : {2u, 3u, 4u}) {
      const MetricsSummary n = chain->Run(seed).metrics;
      const EpisodeResult* g = Episode(n, "engine_gain");
      ASSERT_NE(g, nullptr);
      EXPECT_TRUE(g->detected) << "seed " << seed;
      EXPECT_LE(g->delay_s, 150.0) << "seed " << seed;
      EXPECT_FALSE(Episode(n, "shaft_speed_high")->detected) << "seed " << seed;
      EXPECT_EQ(n.false_alarms, 0) << "seed " << seed;
    }
    // The same seed gives the same result, from a chain built afresh.
    auto again = Build(PaperConfig(dir));
    const MetricsSummary a = again->Run(1).metrics;
    EXPECT_EQ(a.episodes[1].delay_s, m.episodes[1].delay_s);
    EXPECT_EQ(a.blind_time_s, m.blind_time_s);
    EXPECT_EQ(a.alarms, m.alarms);
  }
  {
    SCOPED_TRACE("box (Lemma 1 as printed) with the margin misses the gain fault");
    auto chain = Build(PaperConfig(dir, "method = exact", "method = box"));
    const MetricsSummary m = chain->Run(1).metrics;
    EXPECT_FALSE(Episode(m, "engine_gain")->detected);
    EXPECT_EQ(m.alarms, 0);
  }
  {
    SCOPED_TRACE("without the margin, exact and box raise false alarms");
    auto exact = Build(PaperConfig(dir, "margin_sigma = 2", "margin_sigma = 0"));
    EXPECT_GT(exact->Run(1).metrics.false_alarms, 0);
    std::string box_text = PaperConfig(dir, "margin_sigma = 2", "margin_sigma = 0");
    box_text.replace(box_text.find("method = exact"), 14, "method = box");
    auto box = Build(box_text);
    std::int64_t false_alarms = 0;
    for (const std::uint64_t seed : {1u, 2u, 3u, 4u, 5u}) {
      false_alarms += box->Run(seed).metrics.false_alarms;
    }
    EXPECT_GT(false_alarms, 0);
  }
}

}  // namespace
}  // namespace fdi
