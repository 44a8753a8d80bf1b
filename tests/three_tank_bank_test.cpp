// The three-tank residual bank end to end (examples/three_tank/bank.ini: three_tank plant, three
// MLP balances, normalised residuals, CUSUMs with thresholds from a false-alarm budget, signed
// signatures with a sensor bias of either sign, the isolation window): trained briefly on the
// config's own training data, calibrated on its 100 fault-free hours, then run on its test
// scenario, where the plant's fault flags say which fault is on. Every one of the eleven episodes
// must be detected and isolated as its own class, or as the class of the faults no residual
// structure tells apart (docs/three-tank.md), with no false alarm, for several noise seeds.

#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>

#include "chain_test_support.hpp"
#include "fdi/chain.hpp"
#include "fdi_test_support.hpp"

namespace fdi {
namespace {

namespace fs = std::filesystem;

const fs::path kTanks = fs::path(FDI_SOURCE_DIR) / "examples" / "three_tank";

TEST(ThreeTankBank, DetectsAndIsolatesEveryFaultOfTheTestRunWithoutFalseAlarms) {
  test::TempDir dir;
  auto chain = test::TrainBriefly(kTanks / "bank.ini", {"model.t1", "model.t2", "model.t3"}, dir);
  // A leak and a pump loss of one tank take the same flow from the same balance.
  const std::map<std::string, std::string> group = {{"leak1", "leak1|pump1"},
                                                    {"pump1", "leak1|pump1"},
                                                    {"leak2", "leak2|pump2"},
                                                    {"pump2", "leak2|pump2"}};
  for (const std::uint64_t seed : {1u, 2u, 3u}) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const MetricsSummary m = chain->Run(seed).metrics;
    ASSERT_EQ(m.episodes.size(), 11u);
    for (const auto& e : m.episodes) {
      EXPECT_TRUE(e.detected) << e.fault << " at " << e.start_s << " s";
      const auto g = group.find(e.fault);
      EXPECT_EQ(e.isolated_as, g == group.end() ? e.fault : g->second)
          << e.fault << " at " << e.start_s << " s";
      EXPECT_LE(e.delay_s, 60.0) << e.fault;
    }
    EXPECT_EQ(m.false_alarms, 0);
  }
  const nlohmann::json c = chain->calibration();
  for (const char* detector : {"detector.t1", "detector.t2", "detector.t3"}) {
    EXPECT_EQ(c.at(detector).at("false_alarms_per_hour").get<double>(), 0.005) << detector;
    EXPECT_NEAR(c.at(detector).at("hours").get<double>(), 100.0, 0.1) << detector;
  }
}

}  // namespace
}  // namespace fdi
