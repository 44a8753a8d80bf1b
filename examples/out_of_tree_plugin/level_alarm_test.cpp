// The test of the out-of-tree example, with the helpers fdi installs (fdi/testkit.hpp): the
// plugin made from INI text, run on given samples against the rule written out, and a bad
// value refused with a message naming the key.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include <fdi/error.hpp>
#include <fdi/testkit.hpp>

namespace {

TEST(LevelAlarm, IsActiveWhileTheInputIsFurtherFromTheCenterThanTheLimit) {
  auto alarm = fdi::testkit::MakeStage<fdi::ChangeDetector>(
      "[detector.level]\nplugin = level_alarm\ninput = x\ncenter = 2\nlimit = 0.5\n",
      "detector.level");
  const std::vector<double> x = {2.0, 2.4, 2.6, 1.4, 1.6, 2.0, -3.0};
  std::vector<std::vector<double>> rows;
  for (const double v : x) rows.push_back({v});
  const auto out = fdi::testkit::RunStage(*alarm, rows);
  ASSERT_EQ(out.size(), x.size());
  for (std::size_t k = 0; k < x.size(); ++k) {
    const double distance = std::abs(x[k] - 2.0);
    EXPECT_EQ(out[k][0], distance > 0.5 ? 1.0 : 0.0) << "x = " << x[k];  // `active`
    EXPECT_DOUBLE_EQ(out[k][1], distance) << "x = " << x[k];             // `.distance`
  }
}

TEST(LevelAlarm, ANegativeLimitIsAConfigErrorNamingTheKey) {
  const auto message = fdi::testkit::MessageOf<fdi::ConfigError>([] {
    fdi::testkit::MakeStage("[detector.level]\nplugin = level_alarm\ninput = x\nlimit = -1\n",
                            "detector.level");
  });
  ASSERT_TRUE(message.has_value());
  EXPECT_THAT(*message, ::testing::HasSubstr("limit"));
}

}  // namespace
