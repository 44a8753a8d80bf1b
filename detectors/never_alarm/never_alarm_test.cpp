// Tests of never_alarm: wired like any detector (one input, the `active` output), never active
// whatever it reads, no calibration, and the config checks.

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

Instance<ChangeDetector> MakeNever(const std::string& keys) {
  return MakeStage<ChangeDetector>("[detector.n]\nplugin = never_alarm\n" + keys, "detector.n");
}

TEST(NeverAlarm, ReadsItsInputAndDeclaresOnlyActive) {
  const auto d = MakeNever("input = r_y\n");
  ASSERT_EQ(d->inputs().size(), 1u);
  EXPECT_EQ(d->inputs()[0], (ChannelRef{"r_y", 0}));
  ASSERT_EQ(d->outputs().size(), 1u);
  EXPECT_EQ(d->outputs()[0].name, "detector.n.active");
}

TEST(NeverAlarm, IsNeverActive) {
  // Noise, a large step, extreme values and NaN: never active, and `active` is written as 0.
  const auto d = MakeNever("input = r\n");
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
    ASSERT_FALSE(d->Update(std::span<const double>(&x[k], 1), out)) << "sample " << k;
    ASSERT_EQ(out[0], 0.0) << "sample " << k;
  }
  d->Reset();
  std::vector<double> out(1);
  EXPECT_FALSE(d->Update(std::span<const double>(&x[0], 1), out));
}

TEST(NeverAlarm, HasNothingToCalibrate) {
  const auto d = MakeNever("input = r\n");
  EXPECT_FALSE(d->needs_calibration());
  EXPECT_TRUE(d->calibration().empty());
}

TEST(NeverAlarm, NeedsAnInputAndNoOtherKey) {
  EXPECT_THAT(ConfigErrorOf([] { MakeNever(""); }),
              HasSubstr("[detector.n] (plugin never_alarm) needs key 'input'"));
  EXPECT_THAT(ConfigErrorOf([] { MakeNever("input = r\nthreshold = 3\n"); }),
              HasSubstr("[detector.n] (plugin never_alarm) has no key 'threshold'"));
  EXPECT_THAT(ConfigErrorOf([] { MakeNever("inptu = r\n"); }),
              HasSubstr("has no key 'inptu'; did you mean 'input'?"));
}

}  // namespace
}  // namespace fdi
