// The ship's residual bank end to end (examples/ship/isolation.ini: ship plant, three MLP
// relations, normalised residuals, CUSUMs with thresholds from a false-alarm budget, signed
// signatures, the isolation window): trained briefly on the config's own training data,
// calibrated on its 100 fault-free hours, then run on its test scenario, where the simulator's
// fault flags say which fault is on. Every one of the six episodes must be detected and isolated
// as its own class, with no false alarm, for several noise seeds.

#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <string>

#include "chain_test_support.hpp"
#include "fdi/chain.hpp"
#include "fdi_test_support.hpp"

namespace fdi {
namespace {

namespace fs = std::filesystem;

const fs::path kShip = fs::path(FDI_SOURCE_DIR) / "examples" / "ship";

TEST(BankChain, DetectsAndIsolatesEveryFaultOfTheTestRunWithoutFalseAlarms) {
  test::TempDir dir;
  auto chain =
      test::TrainBriefly(kShip / "isolation.ini", {"model.fuel", "model.hull", "model.pitch"}, dir);
  for (const std::uint64_t seed : {1u, 2u, 3u}) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const MetricsSummary m = chain->Run(seed).metrics;
    ASSERT_EQ(m.episodes.size(), 6u);
    for (const auto& e : m.episodes) {
      EXPECT_TRUE(e.detected) << e.fault << " at " << e.start_s << " s";
      EXPECT_EQ(e.isolated_as, e.fault) << e.fault << " at " << e.start_s << " s";
      // The leak builds up over its 100 s rise; the others show within seconds.
      EXPECT_LE(e.delay_s, e.fault == "pitch_leak" ? 150.0 : 30.0) << e.fault;
    }
    EXPECT_EQ(m.false_alarms, 0);
    EXPECT_EQ(m.blind_time_s, 0.0);
  }
  // Each detector's threshold came from its budget, extrapolated from the calibration data.
  const nlohmann::json c = chain->calibration();
  for (const char* detector :
       {"detector.fuel", "detector.hull", "detector.pitch_jump", "detector.pitch_drift"}) {
    EXPECT_EQ(c.at(detector).at("false_alarms_per_hour").get<double>(), 0.002) << detector;
    EXPECT_NEAR(c.at(detector).at("hours").get<double>(), 100.0, 0.1) << detector;
  }
}

}  // namespace
}  // namespace fdi
