// The decision stage on hand-made buses: isolation by signatures (most specific wins, shared
// labels, unknown, ambiguous) and per-sample judging (evaluations, the window rule after a closed
// gate, warm-up, detectors), with the event stream checked line by line.

#include "fdi/decision.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <vector>

#include "fdi/events.hpp"
#include "fdi_test_support.hpp"

namespace fdi {
namespace {

// A test that only carries its fault list (isolation does not read channels).
JudgedTest Listing(std::vector<std::string> faults) {
  JudgedTest t;
  t.spec.section = "test.x";
  t.spec.faults = std::move(faults);
  return t;
}

// A test listing faults with the directions they expect (+1 up, -1 down, 0 either).
JudgedTest Signed(std::vector<std::string> faults, std::vector<int> signs) {
  JudgedTest t = Listing(std::move(faults));
  t.spec.signs = std::move(signs);
  return t;
}

std::uint64_t Bits(std::initializer_list<int> tests) {
  std::uint64_t pattern = 0;
  for (const int i : tests) pattern |= std::uint64_t{1} << i;
  return pattern;
}

std::string Label(const Decision& d, std::uint64_t pattern, std::uint64_t up = 0,
                  std::uint64_t down = 0) {
  const int label = d.Isolate(pattern, up, down);
  return label < 0 ? "none" : d.labels()[static_cast<std::size_t>(label)];
}

TEST(DecisionIsolation, TheMostSpecificSignatureWinsNotTheFirstThatMatches) {
  // wide = {0, 1, 2} comes first in every order (config, label, signature value 7 < 10);
  // narrow = {1, 3} has fewer tests. Test 1 alone is explained by both: narrow wins. A rule
  // taking the first signature that contains the pattern would answer `wide`.
  const Decision d(
      {Listing({"wide"}), Listing({"wide", "narrow"}), Listing({"wide"}), Listing({"narrow"})}, 9);
  ASSERT_EQ(d.labels(), (std::vector<std::string>{"wide", "narrow", "unknown", "ambiguous"}));
  EXPECT_EQ(Label(d, Bits({1})), "narrow");
  EXPECT_EQ(Label(d, Bits({1, 3})), "narrow");
  EXPECT_EQ(Label(d, Bits({0, 1})), "wide");  // only wide lists test 0
  EXPECT_EQ(Label(d, Bits({0, 2})), "wide");
  EXPECT_EQ(Label(d, 0), "none");
}

TEST(DecisionIsolation, AmbiguousWhenEquallySpecificUnknownWhenNoneExplains) {
  // a = {0, 1}, b = {1, 2}: test 1 alone fits both, two tests each.
  const Decision d({Listing({"a"}), Listing({"a", "b"}), Listing({"b"})}, 9);
  EXPECT_EQ(Label(d, Bits({1})), "ambiguous");
  EXPECT_EQ(Label(d, Bits({0})), "a");
  EXPECT_EQ(Label(d, Bits({2, 1})), "b");
  EXPECT_EQ(Label(d, Bits({0, 2})), "unknown");  // no fault sets off both
  EXPECT_EQ(Label(d, Bits({0, 1, 2})), "unknown");
}

TEST(DecisionIsolation, FaultsWithEqualSignaturesShareALabel) {
  // p and q are listed by exactly the same tests: they cannot be told apart, so one label.
  const Decision d({Listing({"p", "r"}), Listing({"q", "p"}), Listing({"q"})}, 9);
  // Signatures: p = {0, 1} = 3, r = {0} = 1, q = {1, 2} = 6; labels in signature order.
  ASSERT_EQ(d.labels(), (std::vector<std::string>{"r", "p", "q", "unknown", "ambiguous"}));
  const Decision shared({Listing({"p", "q"}), Listing({"q", "p"})}, 9);
  ASSERT_EQ(shared.labels(), (std::vector<std::string>{"p|q", "unknown", "ambiguous"}));
  EXPECT_EQ(Label(shared, Bits({0})), "p|q");
  EXPECT_EQ(Label(shared, Bits({0, 1})), "p|q");
}

TEST(DecisionIsolation, SignsTellApartFaultsThatSetOffTheSameTests) {
  // high and low both set off tests 0 and 1, in opposite directions; `level` only test 0, either
  // way.
  const Decision d({Signed({"high", "low", "level"}, {1, -1, 0}), Signed({"high", "low"}, {-1, 1})},
                   9);
  EXPECT_EQ(Label(d, Bits({0, 1}), Bits({0}), Bits({1})), "high");
  EXPECT_EQ(Label(d, Bits({0, 1}), Bits({1}), Bits({0})), "low");
  EXPECT_EQ(Label(d, Bits({0, 1}), Bits({0, 1}), 0), "unknown");  // each fault needs one down
  EXPECT_EQ(Label(d, Bits({0, 1})), "ambiguous");                 // no direction told: both fit
  EXPECT_EQ(Label(d, Bits({0}), Bits({0})), "level");             // fewer tests than high
  EXPECT_EQ(Label(d, Bits({1}), 0, Bits({1})), "high");           // low would go up on test 1
  // Equal tests but other signs are other classes; written back with their signs.
  EXPECT_EQ(d.labels(), (std::vector<std::string>{"level", "high", "low", "unknown", "ambiguous"}));
  EXPECT_EQ(SignedFaults(d.tests()[0].spec), (std::vector<std::string>{"high+", "low-", "level"}));
}

TEST(DecisionIsolation, AFaultOfEitherSignExplainsItsMirroredPatternButNotAMix) {
  // bias sets off test 0 up and tests 1 and 2 down, or (either sign) the mirror of that; leak
  // sets off test 0 down alone; clog tests 0 up and 1 down.
  const Decision d({Signed({"bias", "leak", "clog"}, {1, -1, 1}),
                    Signed({"bias", "clog"}, {-1, -1}), Signed({"bias"}, {-1})},
                   9, 0, {"bias"});
  EXPECT_EQ(Label(d, Bits({0, 1, 2}), Bits({0}), Bits({1, 2})), "bias");     // as written
  EXPECT_EQ(Label(d, Bits({0, 1, 2}), Bits({1, 2}), Bits({0})), "bias");     // mirrored
  EXPECT_EQ(Label(d, Bits({0, 1, 2}), Bits({0, 1}), Bits({2})), "unknown");  // a mix of the two
  EXPECT_EQ(Label(d, Bits({0}), 0, Bits({0})), "leak");  // fewer tests than the mirrored bias
  EXPECT_EQ(Label(d, Bits({0, 1}), Bits({0}), Bits({1})), "clog");
  EXPECT_EQ(Label(d, Bits({0, 1}), Bits({1}), Bits({0})), "bias");  // only the mirror fits
  // Every pattern of the three tests (off, up, down, no direction) against the rule written out:
  // a fault explains it when it lists every alarmed test and no direction contradicts its signs
  // (for bias, as written or all flipped); the fewest tests win, a tie is ambiguous.
  struct Fault {
    const char* name;
    int signs[3];  // per test: +1, -1, 0 (either way), 9 (not listed)
    bool either;
  };
  const Fault faults[] = {
      {"bias", {1, -1, -1}, true}, {"leak", {-1, 9, 9}, false}, {"clog", {1, -1, 9}, false}};
  for (int code = 1; code < 64; ++code) {
    int state[3];  // 0 off, 1 up, 2 down, 3 alarmed without a direction
    std::uint64_t pattern = 0, up = 0, down = 0;
    for (int i = 0; i < 3; ++i) {
      state[i] = (code >> (2 * i)) & 3;
      if (state[i] != 0) pattern |= Bits({i});
      if (state[i] == 1) up |= Bits({i});
      if (state[i] == 2) down |= Bits({i});
    }
    if (pattern == 0) continue;
    std::string want = "unknown";
    int fewest = 99;
    for (const Fault& f : faults) {
      bool fits = false;
      for (const int flip : {1, -1}) {
        if (flip < 0 && !f.either) continue;
        bool ok = true;
        for (int i = 0; i < 3; ++i) {
          if (state[i] == 0) continue;
          if (f.signs[i] == 9) ok = false;
          const int expected = f.signs[i] == 9 ? 0 : f.signs[i] * flip;
          if ((state[i] == 1 && expected < 0) || (state[i] == 2 && expected > 0)) ok = false;
        }
        fits = fits || ok;
      }
      if (!fits) continue;
      int size = 0;
      for (const int sign : f.signs) size += sign != 9;
      if (size < fewest) {
        fewest = size;
        want = f.name;
      } else if (size == fewest) {
        want = "ambiguous";
      }
    }
    EXPECT_EQ(Label(d, pattern, up, down), want) << "pattern code " << code;
  }
}

// Bus channels of the judging tests.
enum : int { kT, kR, kLo, kHi, kActive, kGate, kAlarm0, kAlarm1, kBlind, kDirection, kChannels };

// Test 0: residual r against the limits of threshold stage 0, gated by `gate`.
// Test 1: the detector whose `active` channel is kActive.
Decision TwoTests() {
  JudgedTest limits;
  limits.spec.section = "test.limits";
  limits.spec.faults = {"f"};
  limits.residual = kR;
  limits.threshold = 0;
  limits.lo = kLo;
  limits.hi = kHi;
  limits.gates = {kGate};
  limits.alarm_channel = kAlarm0;
  JudgedTest cusum;
  cusum.spec.section = "test.cusum";
  cusum.spec.faults = {"f", "g"};
  cusum.detector = kActive;
  cusum.alarm_channel = kAlarm1;
  return Decision({limits, cusum}, kBlind);
}

struct Sample {
  double r;
  bool evaluated;
  bool gate;
  bool active;
};

TEST(DecisionJudging, ThresholdsJudgeAtEvaluationsAndNotAfterAClosedGate) {
  Decision d = TwoTests();
  d.Reset();
  test::TempDir dir;
  // Band [-1, 1]. k: what happens (expected alarm of test.limits, test.cusum).
  const std::vector<Sample> samples = {
      {0.0, true, false, false},   // 0: warm-up: nothing is judged (r in band anyway)
      {5.0, false, false, false},  // 1: out of band, no evaluation: nothing yet
      {5.0, true, false, false},   // 2: evaluation, out of band: alarm
      {0.0, false, false, false},  // 3: back in band between evaluations: the alarm holds
      {0.0, true, false, false},   // 4: evaluation in band: alarm off
      {5.0, false, true, false},   // 5: gate closed: blind, nothing alarms
      {5.0, true, false, false},   // 6: evaluation out of band, but the gate closed since 4: no
      {5.0, true, false, false},   // 7: gate open since 6: alarm
      {5.0, false, true, true},    // 8: gate closed: limits silent; the detector alarms
      {0.0, true, false, false},   // 9: both off
  };
  const std::vector<std::pair<bool, bool>> expected = {
      {false, false}, {false, false}, {true, false}, {true, false}, {false, false},
      {false, false}, {false, false}, {true, false}, {false, true}, {false, false}};
  {
    EventWriter events(dir / "events.csv");
    std::vector<double> bus(kChannels, 0.0);
    bus[kLo] = -1.0;
    bus[kHi] = 1.0;
    for (std::size_t k = 0; k < samples.size(); ++k) {
      const Sample& s = samples[k];
      bus[kT] = static_cast<double>(k);
      bus[kR] = s.r;
      bus[kGate] = s.gate ? 1.0 : 0.0;
      bus[kActive] = s.active ? 1.0 : 0.0;
      const std::vector<char> evaluated = {static_cast<char>(s.evaluated)};
      const auto v =
          d.Judge(static_cast<std::int64_t>(k), bus[kT], bus, evaluated, k == 0, &events);
      SCOPED_TRACE("k = " + std::to_string(k));
      EXPECT_EQ(bus[kAlarm0], expected[k].first ? 1.0 : 0.0);
      EXPECT_EQ(bus[kAlarm1], expected[k].second ? 1.0 : 0.0);
      EXPECT_EQ(v.alarm, expected[k].first || expected[k].second);
      EXPECT_EQ(v.blind, s.gate);
      EXPECT_EQ(bus[kBlind], s.gate ? 1.0 : 0.0);
    }
    events.Close();
  }
  // Signatures f = {0, 1}, g = {1}. test.limits alone: only f lists it; test.cusum alone: both
  // list it, g with fewer tests.
  EXPECT_EQ(test::ReadText(dir / "events.csv"),
            "sample,t,event,source,detail\n"
            "2,2,alarm_on,test.limits,up\n"
            "2,2,isolated,decision,f\n"
            "4,4,alarm_off,test.limits,\n"
            "5,5,gate_closed,decision,\n"
            "6,6,gate_open,decision,\n"
            "7,7,alarm_on,test.limits,up\n"
            "7,7,isolated,decision,f\n"
            "8,8,alarm_off,test.limits,\n"
            "8,8,alarm_on,test.cusum,\n"
            "8,8,gate_closed,decision,\n"
            "8,8,isolated,decision,g\n"
            "9,9,alarm_off,test.cusum,\n"
            "9,9,gate_open,decision,\n");
}

TEST(DecisionJudging, ResetForgetsTheRunState) {
  Decision d = TwoTests();
  std::vector<double> bus(kChannels, 0.0);
  bus[kLo] = -1.0;
  bus[kHi] = 1.0;
  bus[kR] = 5.0;
  const std::vector<char> yes = {1}, no = {0};
  EXPECT_TRUE(d.Judge(0, 0.0, bus, yes, false, nullptr).alarm);
  EXPECT_TRUE(d.Judge(1, 1.0, bus, no, false, nullptr).alarm);  // held
  d.Reset();
  EXPECT_FALSE(d.Judge(0, 0.0, bus, no, false, nullptr).alarm);  // nothing held after Reset
  const int isolated = d.Judge(1, 1.0, bus, yes, false, nullptr).isolated;
  ASSERT_GE(isolated, 0);
  EXPECT_EQ(d.labels()[static_cast<std::size_t>(isolated)], "f");
}

TEST(DecisionJudging, AlarmsTakeTheDirectionOfTheirCause) {
  // test.limits: `f` when it goes down; test.cusum: `g` when it goes up, read from its
  // detector's direction channel.
  JudgedTest limits;
  limits.spec = {"test.limits", "r", "threshold.t", "", {}, {"f"}, {-1}};
  limits.residual = kR;
  limits.threshold = 0;
  limits.lo = kLo;
  limits.hi = kHi;
  limits.alarm_channel = kAlarm0;
  JudgedTest cusum;
  cusum.spec = {"test.cusum", "r", "", "detector.c", {}, {"g"}, {1}};
  cusum.detector = kActive;
  cusum.direction = kDirection;
  cusum.alarm_channel = kAlarm1;
  Decision d({limits, cusum}, kBlind);
  d.Reset();
  test::TempDir dir;
  std::vector<double> bus(kChannels, 0.0);
  bus[kLo] = -1.0;
  bus[kHi] = 1.0;
  const std::vector<char> yes = {1};
  std::vector<std::string> isolated;
  {
    EventWriter events(dir / "events.csv");
    const auto judge = [&](std::int64_t k) {
      const int label = d.Judge(k, static_cast<double>(k), bus, yes, false, &events).isolated;
      isolated.push_back(label < 0 ? "none" : d.labels()[static_cast<std::size_t>(label)]);
    };
    bus[kR] = -5.0;  // 0: below lo: down, as f expects
    judge(0);
    bus[kR] = 5.0;  // 1: above hi: up, which f does not do
    judge(1);
    bus[kR] = 0.0;  // 2: the detector rises
    bus[kActive] = 1.0;
    bus[kDirection] = 1.0;
    judge(2);
    bus[kDirection] = -1.0;  // 3: it falls, which g does not do
    judge(3);
    events.Close();
  }
  EXPECT_EQ(isolated, (std::vector<std::string>{"f", "unknown", "g", "unknown"}));
  EXPECT_EQ(test::ReadText(dir / "events.csv"),
            "sample,t,event,source,detail\n"
            "0,0,alarm_on,test.limits,down\n"
            "0,0,isolated,decision,f\n"
            "1,1,isolated,decision,unknown\n"
            "2,2,alarm_off,test.limits,\n"
            "2,2,alarm_on,test.cusum,up\n"
            "2,2,isolated,decision,g\n"
            "3,3,isolated,decision,unknown\n");
}

TEST(DecisionJudging, AHeldAlarmStaysOnAfterItsCauseUntilAGateCloses) {
  JudgedTest cusum;
  cusum.spec.section = "test.cusum";
  cusum.detector = kActive;
  cusum.gates = {kGate};
  cusum.alarm_channel = kAlarm1;
  cusum.hold_samples = 3;
  Decision d({cusum}, kBlind);
  std::vector<double> bus(kChannels, 0.0);
  const std::vector<char> none;
  // k:       0  1  2  3  4  5  6  7  8  9
  // active:  0  1  0  0  0  0  1  0  0  0
  // gate:    0  0  0  0  0  0  0  0  1  0
  // alarm:   0  1  1  1  1  0  1  1  0  0   (held 3 samples; the closed gate ends the hold)
  const std::vector<int> active = {0, 1, 0, 0, 0, 0, 1, 0, 0, 0};
  const std::vector<int> gate = {0, 0, 0, 0, 0, 0, 0, 0, 1, 0};
  const std::vector<int> expected = {0, 1, 1, 1, 1, 0, 1, 1, 0, 0};
  for (std::size_t k = 0; k < active.size(); ++k) {
    bus[kActive] = active[k];
    bus[kGate] = gate[k];
    const bool alarm =
        d.Judge(static_cast<std::int64_t>(k), static_cast<double>(k), bus, none, false, nullptr)
            .alarm;
    EXPECT_EQ(alarm, expected[k] == 1) << "k = " << k;
  }
}

TEST(DecisionJudging, AnIsolationWindowIsolatesOnEverythingSeenSinceTheFirstAlarm) {
  // a lists test 0 alone, b tests 0 and 1. Window: 3 samples.
  JudgedTest t0, t1;
  t0.spec = {"test.0", "", "", "detector.0", {}, {"a", "b"}, {}};
  t0.detector = kActive;
  t0.alarm_channel = kAlarm0;
  t1.spec = {"test.1", "", "", "detector.1", {}, {"b"}, {}};
  t1.detector = kGate;  // any channel will do as the second detector's `active`
  t1.alarm_channel = kAlarm1;
  Decision d({t0, t1}, kBlind, 3);
  std::vector<double> bus(kChannels, 0.0);
  // k:      0  1  2  3  4  5  6  7  8  9 10 11
  // test 0: 1  1  1  .  .  .  .  .  .  .  .  .
  // test 1: .  1  .  .  .  .  .  1  .  .  .  .
  // The first window opens at 0 and isolates at 3 on tests {0, 1}: b (without the window, k = 0
  // would say a). It closes at 6, more than 3 samples after the last alarm (2). The second opens
  // at 7 and isolates at 10 on test 1: b; it closes at 11.
  const std::vector<int> on0 = {1, 1, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0};
  const std::vector<int> on1 = {0, 1, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0};
  const std::vector<std::string> expected = {"none", "none", "none", "b",    "b", "b",
                                             "none", "none", "none", "none", "b", "none"};
  for (std::size_t k = 0; k < on0.size(); ++k) {
    bus[kActive] = on0[k];
    bus[kGate] = on1[k];
    const int label =
        d.Judge(static_cast<std::int64_t>(k), static_cast<double>(k), bus, {}, false, nullptr)
            .isolated;
    EXPECT_EQ(label < 0 ? "none" : d.labels()[static_cast<std::size_t>(label)], expected[k])
        << "k = " << k;
  }
}

}  // namespace
}  // namespace fdi
