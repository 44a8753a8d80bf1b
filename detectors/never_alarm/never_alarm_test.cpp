// Tests of never_alarm: wired like any detector (one input, the `active` output), never active
// whatever it reads, no calibration, and the config checks.

#include <gtest/gtest.h>

#include "detector_test_support.hpp"

namespace fdi {
namespace {

using ::fdi::test::DetectorUnderTest;

const DetectorUnderTest kDetector{"never_alarm", "detector.n"};

TEST(NeverAlarm, ReadsItsInputAndDeclaresOnlyActive) {
  ::fdi::test::ExpectReadsItsInputAndDeclaresOnlyActive(kDetector);
}

TEST(NeverAlarm, IsNeverActive) {
  // Noise, a large step, extreme values and NaN: never active, and `active` is written as 0.
  ::fdi::test::ExpectAlwaysInState(kDetector, /*active=*/false, 51);
}

TEST(NeverAlarm, HasNothingToCalibrate) {
  ::fdi::test::ExpectNothingToCalibrate(kDetector);
}

TEST(NeverAlarm, NeedsAnInputAndNoOtherKey) {
  ::fdi::test::ExpectNeedsAnInputAndNoOtherKey(kDetector);
}

}  // namespace
}  // namespace fdi
