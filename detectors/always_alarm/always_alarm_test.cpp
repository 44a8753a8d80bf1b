// Tests of always_alarm: wired like any detector (one input, the `active` output), active at
// every sample whatever it reads, no calibration, and the config checks.

#include <gtest/gtest.h>

#include "detector_test_support.hpp"

namespace fdi {
namespace {

using ::fdi::test::DetectorUnderTest;

const DetectorUnderTest kDetector{"always_alarm", "detector.a"};

TEST(AlwaysAlarm, ReadsItsInputAndDeclaresOnlyActive) {
  ::fdi::test::ExpectReadsItsInputAndDeclaresOnlyActive(kDetector);
}

TEST(AlwaysAlarm, IsAlwaysActive) {
  // Noise, a large step, extreme values and NaN: always active, and `active` is written as 1.
  ::fdi::test::ExpectAlwaysInState(kDetector, /*active=*/true, 51);
}

TEST(AlwaysAlarm, HasNothingToCalibrate) {
  ::fdi::test::ExpectNothingToCalibrate(kDetector);
}

TEST(AlwaysAlarm, NeedsAnInputAndNoOtherKey) {
  ::fdi::test::ExpectNeedsAnInputAndNoOtherKey(kDetector);
}

}  // namespace
}  // namespace fdi
