// Tests of never_alarm: wired like any detector (one input, the `active` output), never active
// whatever it reads, no calibration, and the config checks.

#include <gtest/gtest.h>

#include "detector_test_support.hpp"

namespace fdi {
namespace {

using ::fdi::testing::DetectorUnderTest;

const DetectorUnderTest kDetector{"never_alarm", "detector.n"};

TEST(NeverAlarm, ReadsItsInputAndDeclaresOnlyActive) {
  ::fdi::testing::ExpectReadsItsInputAndDeclaresOnlyActive(kDetector);
}

TEST(NeverAlarm, IsNeverActive) {
  // Noise, a large step, extreme values and NaN: never active, and `active` is written as 0.
  ::fdi::testing::ExpectAlwaysInState(kDetector, /*active=*/false, 51);
}

TEST(NeverAlarm, HasNothingToCalibrate) {
  ::fdi::testing::ExpectNothingToCalibrate(kDetector);
}

TEST(NeverAlarm, NeedsAnInputAndNoOtherKey) {
  ::fdi::testing::ExpectNeedsAnInputAndNoOtherKey(kDetector);
}

}  // namespace
}  // namespace fdi
