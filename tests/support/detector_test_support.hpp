#pragma once

// Helpers shared by the tests of the change detectors: a detector plugin in a section of a test
// INI, one sample through it, calibration, step responses, the checks of a calibration against a
// two-pass mean and standard deviation, and the behaviours every one-channel detector shares.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <limits>
#include <random>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "fdi/config.hpp"
#include "fdi/error.hpp"
#include "fdi/loader.hpp"
#include "fdi/stage.hpp"
#include "fdi_test_support.hpp"

namespace fdi::test {

/// Detector plugin `plugin` configured in section `section` (e.g. "detector.p") of a test INI.
struct DetectorUnderTest {
  std::string plugin;
  std::string section;

  /// The prefix of the plugin's messages, "[section] (plugin name)".
  std::string Who() const { return "[" + section + "] (plugin " + plugin + ")"; }

  /// The section with `plugin =`, then `keys`.
  std::string IniWithoutInput(const std::string& keys) const {
    return "[" + section + "]\nplugin = " + plugin + "\n" + keys;
  }
  /// The section with `plugin =` and `input = r`, then `keys`.
  std::string Ini(const std::string& keys) const { return IniWithoutInput("input = r\n" + keys); }

  Instance<ChangeDetector> Make(const std::string& keys) const {
    return MakeStage<ChangeDetector>(Ini(keys), section);
  }
  Instance<ChangeDetector> MakeWithoutInput(const std::string& keys) const {
    return MakeStage<ChangeDetector>(IniWithoutInput(keys), section);
  }

  /// The message Resolve gives for the section Ini(keys), or "".
  std::string ResolveError(const std::string& keys) const {
    const PluginLoader loader = PluginLoader::BuiltIn();
    const auto opened = loader.Open(plugin);
    const Config config = Config::FromText(Ini(keys), "test.ini", "/tmp");
    return ErrorOf([&] { Resolve(config, section, opened->schema(), opened->name()); });
  }
};

/// What one sample x gives: whether active, and every output (NaN where the detector left it).
struct DetectorStep {
  bool active;
  std::vector<double> out;
};
inline DetectorStep UpdateOne(ChangeDetector& d, double x) {
  std::vector<double> out(d.outputs().size(), std::numeric_limits<double>::quiet_NaN());
  const bool active = d.Update(std::span<const double>(&x, 1), out);
  return {active, std::move(out)};
}

/// Observes the samples `x` for calibration, then finishes the calibration.
inline void Calibrate(ChangeDetector& d, const std::vector<double>& x) {
  for (const double v : x) d.ObserveCalibration(std::span<const double>(&v, 1));
  d.FinishCalibration();
}

/// Index (from the step) of the first active sample for a noise-free step of size `step` after
/// `before` samples at mu0, or -1.
inline int FirstAlarmAfterStep(ChangeDetector& d, double mu0, double step, int before = 100) {
  for (int k = 0; k < before; ++k) {
    if (UpdateOne(d, mu0).active) return -1;
  }
  for (int j = 1; j <= 1000; ++j) {
    if (UpdateOne(d, mu0 + step).active) return j;
  }
  return -1;
}

/// What `d`'s `<section>.direction` channel reads at the first active sample after a step of
/// `step` from 100 samples at mu0 (NaN if it never turns active, or the channel is not 0 before).
inline double DirectionAfterStep(ChangeDetector& d, double mu0, double step) {
  std::size_t slot = 0;
  for (std::size_t o = 0; o < d.outputs().size(); ++o) {
    if (d.outputs()[o].name == d.section() + ".direction") slot = o;
  }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  if (slot == 0) return nan;
  for (int k = 0; k < 100; ++k) {
    if (UpdateOne(d, mu0).out[slot] != 0.0) return nan;
  }
  for (int j = 1; j <= 1000; ++j) {
    const DetectorStep s = UpdateOne(d, mu0 + step);
    if (s.active) return s.out[slot];
    if (s.out[slot] != 0.0) return nan;
  }
  return nan;
}

/// Checks that `d` is active at each of the samples j = from..to, all equal to x.
inline void ExpectActiveOnSamples(ChangeDetector& d, double x, int from, int to) {
  for (int j = from; j <= to; ++j) ASSERT_TRUE(UpdateOne(d, x).active) << j;
}

/// Checks that 100 * period samples equal to x make `d` active at samples period, 2 period, ...
/// (counted from 1) and only there: 100 alarms of one sample each.
inline void ExpectOneActiveSampleEvery(ChangeDetector& d, double x, int period) {
  std::vector<int> alarms;
  for (int j = 1; j <= 100 * period; ++j) {
    if (UpdateOne(d, x).active) alarms.push_back(j);
  }
  ASSERT_EQ(alarms.size(), 100u);
  for (std::size_t i = 0; i < alarms.size(); ++i) {
    EXPECT_EQ(alarms[i], period * static_cast<int>(i + 1));
  }
}

/// n samples of N(mu0, sigma^2) noise in stretches of `stretch` samples: in control, shifted by
/// up * sigma, shifted by down * sigma, and again, so that statistics of both signs rise and fall.
inline std::vector<double> ShiftedNoise(std::size_t n, double mu0, double sigma, std::uint64_t seed,
                                        std::size_t stretch, double up, double down) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, sigma);
  std::vector<double> x(n);
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t part = (k / stretch) % 3;
    const double shift = part == 1 ? up * sigma : (part == 2 ? down * sigma : 0.0);
    x[k] = mu0 + shift + noise(rng);
  }
  return x;
}

/// Checks the calibration `c` on the samples `x` against a two-pass mean and standard deviation:
/// the sample count, and mean, mu0 and sigma to 1e-12. Returns the two-pass figures.
inline MeanStd ExpectCalibratedOnTwoPass(const nlohmann::json& c, const std::vector<double>& x) {
  const MeanStd expected = TwoPass(x);
  EXPECT_EQ(c.at("samples").get<std::size_t>(), x.size());
  EXPECT_NEAR(c.at("mean").get<double>(), expected.mean, 1e-12);
  EXPECT_NEAR(c.at("mu0").get<double>(), expected.mean, 1e-12);
  EXPECT_NEAR(c.at("sigma").get<double>(), expected.std, 1e-12);
  return expected;
}

/// Checks that mu0 and sigma in the calibration `c` on n draws of N(mean, sigma^2) are within 4
/// standard errors of mean and sigma: sigma / sqrt(n) and about sigma / sqrt(2 (n - 1)).
inline void ExpectWithinFourStandardErrors(const nlohmann::json& c, double mean, double sigma,
                                           std::size_t n) {
  EXPECT_NEAR(c.at("mu0").get<double>(), mean, 4.0 * sigma / std::sqrt(static_cast<double>(n)));
  EXPECT_NEAR(c.at("sigma").get<double>(), sigma,
              4.0 * sigma / std::sqrt(2.0 * static_cast<double>(n - 1)));
}

/// Checks that calibrating `t` made from `keys` on 0 or 1 samples throws the Error that says so.
inline void ExpectFewerThanTwoCalibrationSamplesRejected(const DetectorUnderTest& t,
                                                         const std::string& keys = "") {
  for (const std::size_t n : {0u, 1u}) {
    const auto d = t.Make(keys);
    const std::string message = ErrorOf([&] { Calibrate(*d, std::vector<double>(n, 1.0)); });
    EXPECT_THAT(message, ::testing::HasSubstr(t.Who() + ": calibration saw " + std::to_string(n) +
                                              " fault-free samples; it needs at least 2"));
  }
}

/// Checks that `t` made from `keys` needs no calibration and reports none.
inline void ExpectNoCalibration(const DetectorUnderTest& t, const std::string& keys) {
  const auto d = t.Make(keys);
  EXPECT_FALSE(d->needs_calibration());
  EXPECT_TRUE(d->calibration().empty());
}

/// Runs, for a step of +2 and of -2 at sample 1000 in 1100 draws of N(0, 1) (seeds `seed_up`,
/// `seed_down`), `t` made from `keys` beside the reference MakeReference() returns, a callable
/// (x, k) -> whether active at sample k; checks they agree at each sample up to the first alarm,
/// which must come at or after the change and within 40 samples of it.
template <class MakeReference>
void ExpectNoisyStepsDetectedWithin40Samples(const DetectorUnderTest& t, const std::string& keys,
                                             std::uint64_t seed_up, std::uint64_t seed_down,
                                             MakeReference make_reference) {
  for (const double step : {2.0, -2.0}) {
    const auto d = t.Make(keys);
    auto reference = make_reference();
    std::vector<double> x = Gaussian(1100, 0.0, 1.0, step > 0 ? seed_up : seed_down);
    for (std::size_t k = 1000; k < x.size(); ++k) x[k] += step;
    int first = -1;
    for (std::size_t k = 0; k < x.size() && first < 0; ++k) {
      const bool expected = reference(x, k);
      ASSERT_EQ(UpdateOne(*d, x[k]).active, expected) << "sample " << k;
      if (expected) first = static_cast<int>(k);
    }
    EXPECT_GE(first, 1000) << "step " << step;
    EXPECT_LE(first, 1040) << "step " << step;
  }
}

// The detectors whose state never changes (never_alarm, always_alarm): made from
// t.MakeWithoutInput, with `input =` among the keys.

/// Checks that `t` reads its input and declares only `active`.
inline void ExpectReadsItsInputAndDeclaresOnlyActive(const DetectorUnderTest& t) {
  const auto d = t.MakeWithoutInput("input = r_y\n");
  ASSERT_EQ(d->inputs().size(), 1u);
  EXPECT_EQ(d->inputs()[0], (ChannelRef{"r_y", 0}));
  ASSERT_EQ(d->outputs().size(), 1u);
  EXPECT_EQ(d->outputs()[0].name, t.section + ".active");
}

/// Checks that `t` is `active` at every sample (noise, a large step, extreme values and NaN), that
/// the `active` output is written as 1 or 0 accordingly, and that Reset changes nothing.
inline void ExpectAlwaysInState(const DetectorUnderTest& t, bool active, std::uint64_t seed) {
  const auto d = t.MakeWithoutInput("input = r\n");
  EXPECT_FALSE(d->needs_calibration());
  d->Prepare(0.1);
  std::vector<double> x = Gaussian(5000, 0.0, 1.0, seed);
  for (std::size_t k = 2500; k < x.size(); ++k) x[k] += 100.0;
  for (const double v : {1e300, -1e300, std::numeric_limits<double>::infinity(),
                         std::numeric_limits<double>::quiet_NaN()}) {
    x.push_back(v);
  }
  for (std::size_t k = 0; k < x.size(); ++k) {
    std::vector<double> out(1, std::numeric_limits<double>::quiet_NaN());
    ASSERT_EQ(d->Update(std::span<const double>(&x[k], 1), out), active) << "sample " << k;
    ASSERT_EQ(out[0], active ? 1.0 : 0.0) << "sample " << k;
  }
  d->Reset();
  std::vector<double> out(1);
  EXPECT_EQ(d->Update(std::span<const double>(&x[0], 1), out), active);
}

/// Checks that `t` needs no calibration and reports none.
inline void ExpectNothingToCalibrate(const DetectorUnderTest& t) {
  const auto d = t.MakeWithoutInput("input = r\n");
  EXPECT_FALSE(d->needs_calibration());
  EXPECT_TRUE(d->calibration().empty());
}

/// Checks that `t` rejects a missing `input` and any other key, suggesting `input` for a typo.
inline void ExpectNeedsAnInputAndNoOtherKey(const DetectorUnderTest& t) {
  EXPECT_THAT(ConfigErrorOf([&] { t.MakeWithoutInput(""); }),
              ::testing::HasSubstr(t.Who() + " needs key 'input'"));
  EXPECT_THAT(ConfigErrorOf([&] { t.MakeWithoutInput("input = r\nthreshold = 3\n"); }),
              ::testing::HasSubstr(t.Who() + " has no key 'threshold'"));
  EXPECT_THAT(ConfigErrorOf([&] { t.MakeWithoutInput("inptu = r\n"); }),
              ::testing::HasSubstr("has no key 'inptu'; did you mean 'input'?"));
}

}  // namespace fdi::test
