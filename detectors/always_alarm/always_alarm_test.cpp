// Tests of always_alarm: wired like any detector (one input, the `active` output), active at
// every sample whatever it reads, no calibration, and the config checks.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstddef>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include "fdi/error.hpp"
#include "fdi/stage.hpp"
#include "fdi_test_support.hpp"

namespace fdi {
namespace {

using ::fdi::testing::ConfigErrorOf;
using ::fdi::testing::Gaussian;
using ::fdi::testing::MakeStage;
using ::testing::HasSubstr;

Instance<ChangeDetector> MakeAlways(const std::string& keys) {
  return MakeStage<ChangeDetector>("[detector.a]\nplugin = always_alarm\n" + keys, "detector.a");
}

TEST(AlwaysAlarm, ReadsItsInputAndDeclaresOnlyActive) {
  const auto d = MakeAlways("input = r_y\n");
  ASSERT_EQ(d->inputs().size(), 1u);
  EXPECT_EQ(d->inputs()[0], (ChannelRef{"r_y", 0}));
  ASSERT_EQ(d->outputs().size(), 1u);
  EXPECT_EQ(d->outputs()[0].name, "detector.a.active");
}

TEST(AlwaysAlarm, IsAlwaysActive) {
  // Noise, a large step, extreme values and NaN: always active, and `active` is written as 1.
  const auto d = MakeAlways("input = r\n");
  EXPECT_FALSE(d->needs_calibration());
  d->Prepare(0.1);
  std::vector<double> x = Gaussian(5000, 0.0, 1.0, 51);
  for (std::size_t k = 2500; k < x.size(); ++k) x[k] += 100.0;
  for (const double v : {1e300, -1e300, std::numeric_limits<double>::infinity(),
                         std::numeric_limits<double>::quiet_NaN()}) {
    x.push_back(v);
  }
  for (std::size_t k = 0; k < x.size(); ++k) {
    std::vector<double> out(1, std::numeric_limits<double>::quiet_NaN());
    ASSERT_TRUE(d->Update(std::span<const double>(&x[k], 1), out)) << "sample " << k;
    ASSERT_EQ(out[0], 1.0) << "sample " << k;
  }
  d->Reset();
  std::vector<double> out(1);
  EXPECT_TRUE(d->Update(std::span<const double>(&x[0], 1), out));
}

TEST(AlwaysAlarm, HasNothingToCalibrate) {
  const auto d = MakeAlways("input = r\n");
  EXPECT_FALSE(d->needs_calibration());
  EXPECT_TRUE(d->calibration().empty());
}

TEST(AlwaysAlarm, NeedsAnInputAndNoOtherKey) {
  EXPECT_THAT(ConfigErrorOf([] { MakeAlways(""); }),
              HasSubstr("[detector.a] (plugin always_alarm) needs key 'input'"));
  EXPECT_THAT(ConfigErrorOf([] { MakeAlways("input = r\nthreshold = 3\n"); }),
              HasSubstr("[detector.a] (plugin always_alarm) has no key 'threshold'"));
  EXPECT_THAT(ConfigErrorOf([] { MakeAlways("inptu = r\n"); }),
              HasSubstr("has no key 'inptu'; did you mean 'input'?"));
}

}  // namespace
}  // namespace fdi
