#include "fdi/metrics.hpp"

#include <gtest/gtest.h>

#include <cstddef>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

namespace fdi {
namespace {

// A synthetic run written one character per sample, so the change points can be read off.
// `faults[i]`: '1' while fault i is flagged. `alarm`, `blind`, `warmup`: '1' while on.
// `isolated`: '.' for -1, a digit for a label index. An empty string means off at every sample.
struct Trace {
  std::vector<std::string> faults = {};
  std::string alarm = {};
  std::string isolated = {};
  std::string blind = {};
  std::string warmup = {};
};

bool On(const std::string& channel, std::size_t k) {
  return !channel.empty() && channel[k] == '1';
}

// Feeds `trace` to `metrics`, sample k at t = (first + k) * ts.
void Feed(MetricsAccumulator& metrics, double ts, const Trace& trace, std::size_t first = 0) {
  const std::size_t n = trace.alarm.size();
  for (const std::string& flags : trace.faults) ASSERT_EQ(flags.size(), n);
  for (const std::string* channel : {&trace.isolated, &trace.blind, &trace.warmup}) {
    ASSERT_TRUE(channel->empty() || channel->size() == n);
  }
  std::vector<double> flags(trace.faults.size());
  for (std::size_t k = 0; k < n; ++k) {
    for (std::size_t i = 0; i < flags.size(); ++i) flags[i] = On(trace.faults[i], k) ? 1.0 : 0.0;
    int isolated = -1;
    if (!trace.isolated.empty() && trace.isolated[k] != '.') isolated = trace.isolated[k] - '0';
    metrics.Observe(static_cast<double>(first + k) * ts, flags, On(trace.alarm, k), isolated,
                    On(trace.blind, k), On(trace.warmup, k));
  }
}

TEST(Metrics, SingleEpisodeDetectedWithKnownDelay) {
  // Ts = 0.5, grace 0. Sample k is at t = 0.5 k.
  //   k:     0123456789
  //   fault: 0001111100   flagged at k = 3..7
  //   alarm: 0000011110   on at k = 5..8
  // Episode: start t(3) = 1.5, end t(7) + 0.5 = 4.0, first alarm at t(5) = 2.5, delay 1.0.
  // One rising edge (k = 5), inside the episode: not false.
  // Fault-free: k = 0, 1, 2, 8, 9 (k = 8 at t = 4.0 >= 4.0 + 0) -> 5 * 0.5 = 2.5 s, with the alarm
  // on at k = 8 -> 0.5 s.
  MetricsAccumulator metrics({"leak"}, {}, 0.5, 0.0);
  Feed(metrics, 0.5, {.faults = {"0001111100"}, .alarm = "0000011110"});
  const MetricsSummary summary = metrics.Finish();
  ASSERT_EQ(summary.episodes.size(), 1u);
  const EpisodeResult& episode = summary.episodes[0];
  EXPECT_EQ(episode.fault, "leak");
  EXPECT_DOUBLE_EQ(episode.start_s, 1.5);
  EXPECT_DOUBLE_EQ(episode.end_s, 4.0);
  EXPECT_TRUE(episode.detected);
  EXPECT_DOUBLE_EQ(episode.delay_s, 1.0);
  EXPECT_EQ(episode.isolated_as, "");
  EXPECT_TRUE(summary.ground_truth);
  EXPECT_EQ(summary.samples, 10);
  EXPECT_DOUBLE_EQ(summary.seconds_per_sample, 0.5);
  EXPECT_DOUBLE_EQ(summary.duration_s, 5.0);
  EXPECT_EQ(summary.alarms, 1);
  EXPECT_EQ(summary.false_alarms, 0);
  EXPECT_DOUBLE_EQ(summary.false_alarms_per_hour, 0.0);
  EXPECT_DOUBLE_EQ(summary.fault_free_s, 2.5);
  EXPECT_DOUBLE_EQ(summary.alarm_time_fault_free_s, 0.5);
}

TEST(Metrics, MissedEpisode) {
  // Ts = 1: fault flagged at k = 2..4, alarm never on.
  // Episode: start 2, end 4 + 1 = 5, not detected, no isolation. No alarms at all.
  // Fault-free: k = 0, 1, 5, 6 -> 4 s.
  MetricsAccumulator metrics({"leak"}, {"leak"}, 1.0, 0.0);
  Feed(metrics, 1.0, {.faults = {"0011100"}, .alarm = "0000000"});
  const MetricsSummary summary = metrics.Finish();
  ASSERT_EQ(summary.episodes.size(), 1u);
  EXPECT_DOUBLE_EQ(summary.episodes[0].start_s, 2.0);
  EXPECT_DOUBLE_EQ(summary.episodes[0].end_s, 5.0);
  EXPECT_FALSE(summary.episodes[0].detected);
  EXPECT_EQ(summary.episodes[0].isolated_as, "");
  EXPECT_EQ(summary.alarms, 0);
  EXPECT_EQ(summary.false_alarms, 0);
  EXPECT_DOUBLE_EQ(summary.fault_free_s, 4.0);
}

TEST(Metrics, FalseAlarmBeforeEpisode) {
  // Ts = 1, grace 0.
  //   k:     0123456789
  //   fault: 0000011100   flagged at k = 5..7 -> episode [5, 8)
  //   alarm: 0110001100   rising at k = 1 (fault-free: false) and k = 6 (in the episode)
  // alarms 2, false alarms 1. Episode detected at t = 6, delay 1.
  // Fault-free: k = 0..4 and 8, 9 -> 7 s; alarm on there at k = 1, 2 (k = 8 is off) -> 2 s.
  // False alarms per hour: 1 / (7 / 3600) = 3600 / 7.
  MetricsAccumulator metrics({"leak"}, {}, 1.0, 0.0);
  Feed(metrics, 1.0, {.faults = {"0000011100"}, .alarm = "0110001100"});
  const MetricsSummary summary = metrics.Finish();
  ASSERT_EQ(summary.episodes.size(), 1u);
  EXPECT_TRUE(summary.episodes[0].detected);
  EXPECT_DOUBLE_EQ(summary.episodes[0].delay_s, 1.0);
  EXPECT_EQ(summary.alarms, 2);
  EXPECT_EQ(summary.false_alarms, 1);
  EXPECT_DOUBLE_EQ(summary.fault_free_s, 7.0);
  EXPECT_DOUBLE_EQ(summary.alarm_time_fault_free_s, 2.0);
  EXPECT_DOUBLE_EQ(summary.false_alarms_per_hour, 3600.0 / 7.0);
}

TEST(Metrics, AlarmRisingInGracePeriodIsNotFalseButAfterItIs) {
  // Ts = 1, grace 3.
  //   k:     0123456789012
  //   fault: 0011000000000   flagged at k = 2, 3 -> episode [2, 4), fault-free again from
  //                          t >= 4 + 3 = 7
  //   alarm: 0000010100000   rising at k = 5 (in the grace period) and at k = 7 (first sample
  //                          after it)
  // alarms 2, false alarms 1 (k = 7). Episode missed (alarm off at k = 2, 3).
  // Fault-free: k = 0, 1, 7..12 -> 8 s; alarm on there at k = 7 -> 1 s.
  MetricsAccumulator metrics({"leak"}, {}, 1.0, 3.0);
  Feed(metrics, 1.0, {.faults = {"0011000000000"}, .alarm = "0000010100000"});
  const MetricsSummary summary = metrics.Finish();
  ASSERT_EQ(summary.episodes.size(), 1u);
  EXPECT_FALSE(summary.episodes[0].detected);
  EXPECT_EQ(summary.alarms, 2);
  EXPECT_EQ(summary.false_alarms, 1);
  EXPECT_DOUBLE_EQ(summary.fault_free_s, 8.0);
  EXPECT_DOUBLE_EQ(summary.alarm_time_fault_free_s, 1.0);
}

TEST(Metrics, TwoFaultsOverlapping) {
  // Ts = 0.5, grace 0, faults a (index 0) and b (index 1).
  //   k:     0123456789
  //   a:     0011100000   k = 2..4 -> start 1.0, end 2.0 + 0.5 = 2.5 (ends first)
  //   b:     0111111110   k = 1..8 -> start 0.5, end 4.0 + 0.5 = 4.5
  //   alarm: 0000110000   first on at k = 4, t = 2.0
  // Listed by start: b, then a. a: delay 2.0 - 1.0 = 1.0; b: delay 2.0 - 0.5 = 1.5.
  // One rising edge (k = 4), during the faults: not false.
  // Fault-free: k = 0 and k = 9 -> 1.0 s; the alarm is off at both -> 0 s.
  MetricsAccumulator metrics({"a", "b"}, {}, 0.5, 0.0);
  Feed(metrics, 0.5, {.faults = {"0011100000", "0111111110"}, .alarm = "0000110000"});
  const MetricsSummary summary = metrics.Finish();
  ASSERT_EQ(summary.episodes.size(), 2u);
  EXPECT_EQ(summary.episodes[0].fault, "b");
  EXPECT_DOUBLE_EQ(summary.episodes[0].start_s, 0.5);
  EXPECT_DOUBLE_EQ(summary.episodes[0].end_s, 4.5);
  EXPECT_TRUE(summary.episodes[0].detected);
  EXPECT_DOUBLE_EQ(summary.episodes[0].delay_s, 1.5);
  EXPECT_EQ(summary.episodes[1].fault, "a");
  EXPECT_DOUBLE_EQ(summary.episodes[1].start_s, 1.0);
  EXPECT_DOUBLE_EQ(summary.episodes[1].end_s, 2.5);
  EXPECT_TRUE(summary.episodes[1].detected);
  EXPECT_DOUBLE_EQ(summary.episodes[1].delay_s, 1.0);
  EXPECT_EQ(summary.alarms, 1);
  EXPECT_EQ(summary.false_alarms, 0);
  EXPECT_DOUBLE_EQ(summary.fault_free_s, 1.0);
  EXPECT_DOUBLE_EQ(summary.alarm_time_fault_free_s, 0.0);
}

TEST(Metrics, EpisodesStartingTogetherAreListedInFaultOrder) {
  // Ts = 1. a (index 0) flagged at k = 1..3, b (index 1) only at k = 1: b ends first, both
  // start at t = 1, so the list is a, b.
  MetricsAccumulator metrics({"a", "b"}, {}, 1.0, 0.0);
  Feed(metrics, 1.0, {.faults = {"01110", "01000"}, .alarm = "00000"});
  const MetricsSummary summary = metrics.Finish();
  ASSERT_EQ(summary.episodes.size(), 2u);
  EXPECT_EQ(summary.episodes[0].fault, "a");
  EXPECT_DOUBLE_EQ(summary.episodes[0].end_s, 4.0);
  EXPECT_EQ(summary.episodes[1].fault, "b");
  EXPECT_DOUBLE_EQ(summary.episodes[1].end_s, 2.0);
}

// Two faults used by the dummy-detector tests. Ts = 1, grace 2.
//   k: 012345678901
//   a: 000110000000   k = 3, 4 -> [3, 5), grace until t < 7
//   b: 000000011000   k = 7, 8 -> [7, 9), grace until t < 11
// Fault-free: k = 0, 1, 2 and k = 11 -> 4 s (k = 5, 6, 9, 10 are in grace periods).
const std::vector<std::string> kDummyFaults = {"000110000000", "000000011000"};

TEST(Metrics, AlwaysAlarmDummy) {
  // Alarm on at every sample: one rising edge, at k = 0, which is fault-free -> 1 false alarm.
  // Every episode detected at its first sample (delay 0). Alarm time fault-free = 4 s.
  // False alarms per hour: 1 / (4 / 3600) = 900.
  MetricsAccumulator metrics({"a", "b"}, {}, 1.0, 2.0);
  Feed(metrics, 1.0, {.faults = kDummyFaults, .alarm = "111111111111"});
  const MetricsSummary summary = metrics.Finish();
  ASSERT_EQ(summary.episodes.size(), 2u);
  for (const EpisodeResult& episode : summary.episodes) {
    EXPECT_TRUE(episode.detected) << episode.fault;
    EXPECT_DOUBLE_EQ(episode.delay_s, 0.0) << episode.fault;
  }
  EXPECT_EQ(summary.alarms, 1);
  EXPECT_EQ(summary.false_alarms, 1);
  EXPECT_DOUBLE_EQ(summary.fault_free_s, 4.0);
  EXPECT_DOUBLE_EQ(summary.alarm_time_fault_free_s, 4.0);
  EXPECT_DOUBLE_EQ(summary.false_alarms_per_hour, 900.0);
}

TEST(Metrics, NeverAlarmDummy) {
  // Alarm never on: every episode missed, no alarm, no false alarm, fault-free time still 4 s.
  MetricsAccumulator metrics({"a", "b"}, {}, 1.0, 2.0);
  Feed(metrics, 1.0, {.faults = kDummyFaults, .alarm = "000000000000"});
  const MetricsSummary summary = metrics.Finish();
  ASSERT_EQ(summary.episodes.size(), 2u);
  for (const EpisodeResult& episode : summary.episodes) {
    EXPECT_FALSE(episode.detected) << episode.fault;
  }
  EXPECT_EQ(summary.alarms, 0);
  EXPECT_EQ(summary.false_alarms, 0);
  EXPECT_DOUBLE_EQ(summary.false_alarms_per_hour, 0.0);
  EXPECT_DOUBLE_EQ(summary.fault_free_s, 4.0);
  EXPECT_DOUBLE_EQ(summary.alarm_time_fault_free_s, 0.0);
}

TEST(Metrics, IsolationLabelIsFirstAtOrAfterDetectionWithinEpisode) {
  // Ts = 1, labels x (0), y (1), z (2). Three episodes of one fault.
  //   k:        01234567890123
  //   fault:    01111101110110   episodes k = 1..5, 7..9, 11..12
  //   alarm:    00011000100110   detections at k = 3, 8, 11
  //   isolated: 1.2.012.1....2
  // Episode 1: k = 0 (before it) and k = 2 (before detection) ignored, k = 3 none, k = 4 gives x;
  //            the later y at k = 5 does not replace it -> "x".
  // Episode 2: y at the detection sample k = 8 -> "y" (z at k = 6 lies between episodes).
  // Episode 3: nothing while flagged, z at k = 13 is after its end -> "".
  MetricsAccumulator metrics({"leak"}, {"x", "y", "z"}, 1.0, 0.0);
  Feed(metrics, 1.0,
       {.faults = {"01111101110110"}, .alarm = "00011000100110", .isolated = "1.2.012.1....2"});
  const MetricsSummary summary = metrics.Finish();
  ASSERT_EQ(summary.episodes.size(), 3u);
  EXPECT_EQ(summary.episodes[0].isolated_as, "x");
  EXPECT_EQ(summary.episodes[1].isolated_as, "y");
  EXPECT_TRUE(summary.episodes[2].detected);
  EXPECT_EQ(summary.episodes[2].isolated_as, "");
}

TEST(Metrics, WarmupExcludedFromFaultFreeTime) {
  // Ts = 0.5, no fault flagged.
  //   k:      0123456789
  //   warmup: 1111000000   4 samples -> warmup 2.0 s
  //   alarm:  1100001000   rising at k = 0 (warm-up: counts, not false) and k = 6 (false)
  // alarms 2, false alarms 1. Fault-free: k = 4..9 -> 3.0 s, alarm on there at k = 6 -> 0.5 s.
  // Warm-up still counts in samples and duration: 10 samples, 5.0 s.
  MetricsAccumulator metrics({"leak"}, {}, 0.5, 0.0);
  Feed(metrics, 0.5, {.faults = {"0000000000"}, .alarm = "1100001000", .warmup = "1111000000"});
  const MetricsSummary summary = metrics.Finish();
  EXPECT_TRUE(summary.episodes.empty());
  EXPECT_EQ(summary.samples, 10);
  EXPECT_DOUBLE_EQ(summary.duration_s, 5.0);
  EXPECT_DOUBLE_EQ(summary.warmup_s, 2.0);
  EXPECT_EQ(summary.alarms, 2);
  EXPECT_EQ(summary.false_alarms, 1);
  EXPECT_DOUBLE_EQ(summary.fault_free_s, 3.0);
  EXPECT_DOUBLE_EQ(summary.alarm_time_fault_free_s, 0.5);
}

TEST(Metrics, BlindTime) {
  // Ts = 0.5, blind at k = 2, 3, 4, 7, 8 -> 5 * 0.5 = 2.5 s. Being blind does not make a sample
  // faulty: all 10 samples are fault-free -> 5.0 s.
  MetricsAccumulator metrics({"leak"}, {}, 0.5, 0.0);
  Feed(metrics, 0.5, {.faults = {"0000000000"}, .alarm = "0000000000", .blind = "0011100110"});
  const MetricsSummary summary = metrics.Finish();
  EXPECT_DOUBLE_EQ(summary.blind_time_s, 2.5);
  EXPECT_DOUBLE_EQ(summary.fault_free_s, 5.0);
}

TEST(Metrics, EpisodeStillOpenAtFinish) {
  // Ts = 0.5, fault flagged at k = 3..5 and still at the last sample (t = 2.5).
  // Episode: start 1.5, end 2.5 + 0.5 = 3.0; alarm first on at k = 5 -> delay 2.5 - 1.5 = 1.0.
  // Fault-free: k = 0..2 -> 1.5 s.
  MetricsAccumulator metrics({"leak"}, {}, 0.5, 0.0);
  Feed(metrics, 0.5, {.faults = {"000111"}, .alarm = "000001"});
  const MetricsSummary summary = metrics.Finish();
  ASSERT_EQ(summary.episodes.size(), 1u);
  EXPECT_DOUBLE_EQ(summary.episodes[0].start_s, 1.5);
  EXPECT_DOUBLE_EQ(summary.episodes[0].end_s, 3.0);
  EXPECT_TRUE(summary.episodes[0].detected);
  EXPECT_DOUBLE_EQ(summary.episodes[0].delay_s, 1.0);
  EXPECT_DOUBLE_EQ(summary.fault_free_s, 1.5);
}

TEST(Metrics, FinishCallableTwiceWithSameResult) {
  // Ts = 1, fault flagged at k = 2, 3 and still open: two Finish calls agree (episode [2, 4)).
  // Observing on afterwards (k = 4 flagged, k = 5 not) extends the same episode to [2, 5): the
  // earlier Finish calls closed nothing.
  MetricsAccumulator metrics({"leak"}, {"leak"}, 1.0, 0.0);
  Feed(metrics, 1.0, {.faults = {"0011"}, .alarm = "0001", .isolated = "...0"});
  const nlohmann::json first = metrics.Finish().ToJson();
  const nlohmann::json second = metrics.Finish().ToJson();
  EXPECT_EQ(first, second);
  ASSERT_EQ(first["episodes"].size(), 1u);
  EXPECT_DOUBLE_EQ(first["episodes"][0]["end_s"].get<double>(), 4.0);

  Feed(metrics, 1.0, {.faults = {"10"}, .alarm = "00"}, 4);
  const MetricsSummary later = metrics.Finish();
  ASSERT_EQ(later.episodes.size(), 1u);
  EXPECT_DOUBLE_EQ(later.episodes[0].start_s, 2.0);
  EXPECT_DOUBLE_EQ(later.episodes[0].end_s, 5.0);
  EXPECT_EQ(later.episodes[0].isolated_as, "leak");
  EXPECT_EQ(later.samples, 6);
}

TEST(Metrics, AnEpisodeCountsTheTimeItsAlarmIsOn) {
  // Ts = 2. Fault a flagged at k = 1..8 ([2, 18)): the alarm rises at k = 3 (delay 4 s), drops
  // at k = 6 and is on again at k = 8: 4 alarmed samples, 8 s of the 12 s after detection.
  //   k:      0123456789
  //   a:      0111111110
  //   alarm:  0001110011
  MetricsAccumulator metrics({"a"}, {"x"}, 2.0, 0.0);
  Feed(metrics, 2.0,
       {.faults = {"0111111110"},
        .alarm = "0001110011",
        .isolated = "..........",
        .blind = "0000000000",
        .warmup = "0000000000"});
  const MetricsSummary m = metrics.Finish();
  ASSERT_EQ(m.episodes.size(), 1u);
  EXPECT_DOUBLE_EQ(m.episodes[0].delay_s, 4.0);
  EXPECT_DOUBLE_EQ(m.episodes[0].alarm_s, 8.0);
  EXPECT_DOUBLE_EQ(m.episodes[0].held_share(), 8.0 / 12.0);
  EXPECT_DOUBLE_EQ(MetricsSummary::FromJson(m.ToJson()).episodes[0].alarm_s, 8.0);
  EpisodeResult missed;
  missed.end_s = 10.0;
  EXPECT_EQ(missed.held_share(), 0.0);
}

TEST(Metrics, ToJsonKeysAndNullHandling) {
  // Ts = 1, labels x (0). Fault a flagged at k = 1, 2 (alarm at k = 2, isolated x there: delay 1),
  // fault b flagged at k = 4 (never alarmed).
  //   k:        012345
  //   a:        011000   [1, 3)
  //   b:        000010   [4, 5)
  //   alarm:    001000   one rising edge, in a's episode
  // Fault-free: k = 0, 3, 5 -> 3 s. 6 samples, 6 s.
  MetricsAccumulator metrics({"a", "b"}, {"x"}, 1.0, 0.0);
  Feed(metrics, 1.0,
       {.faults = {"011000", "000010"},
        .alarm = "001000",
        .isolated = "..0...",
        .blind = "100000",
        .warmup = "000000"});
  const nlohmann::json json = metrics.Finish().ToJson();
  std::set<std::string> keys;
  for (const auto& item : json.items()) keys.insert(item.key());
  EXPECT_EQ(keys, (std::set<std::string>{
                      "episodes", "ground_truth", "samples", "seconds_per_sample", "duration_s",
                      "alarms", "false_alarms", "false_alarms_per_hour", "fault_free_s",
                      "alarm_time_fault_free_s", "blind_time_s", "warmup_s", "residuals"}));
  EXPECT_EQ(json["residuals"], nlohmann::json::array());  // no residual given
  EXPECT_EQ(json["ground_truth"], true);
  EXPECT_EQ(json["samples"], 6);
  EXPECT_DOUBLE_EQ(json["seconds_per_sample"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(json["duration_s"].get<double>(), 6.0);
  EXPECT_EQ(json["alarms"], 1);
  EXPECT_EQ(json["false_alarms"], 0);
  EXPECT_DOUBLE_EQ(json["false_alarms_per_hour"].get<double>(), 0.0);
  EXPECT_DOUBLE_EQ(json["fault_free_s"].get<double>(), 3.0);
  EXPECT_DOUBLE_EQ(json["alarm_time_fault_free_s"].get<double>(), 0.0);
  EXPECT_DOUBLE_EQ(json["blind_time_s"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(json["warmup_s"].get<double>(), 0.0);

  ASSERT_TRUE(json["episodes"].is_array());
  ASSERT_EQ(json["episodes"].size(), 2u);
  const nlohmann::json& detected = json["episodes"][0];
  std::set<std::string> episode_keys;
  for (const auto& item : detected.items()) episode_keys.insert(item.key());
  EXPECT_EQ(episode_keys, (std::set<std::string>{"fault", "start_s", "end_s", "detected", "delay_s",
                                                 "alarm_s", "isolated_as"}));
  EXPECT_EQ(detected["fault"], "a");
  EXPECT_DOUBLE_EQ(detected["start_s"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(detected["end_s"].get<double>(), 3.0);
  EXPECT_EQ(detected["detected"], true);
  EXPECT_DOUBLE_EQ(detected["delay_s"].get<double>(), 1.0);
  EXPECT_EQ(detected["isolated_as"], "x");

  const nlohmann::json& missed = json["episodes"][1];
  EXPECT_EQ(missed["fault"], "b");
  EXPECT_EQ(missed["detected"], false);
  EXPECT_TRUE(missed.contains("delay_s"));
  EXPECT_TRUE(missed["delay_s"].is_null());
  EXPECT_TRUE(missed.contains("isolated_as"));
  EXPECT_TRUE(missed["isolated_as"].is_null());
}

TEST(Metrics, NoFaultChannelsMeansNoGroundTruth) {
  // No fault names: ground_truth false, no episodes, every sample fault-free (Ts = 1: 3 s).
  MetricsAccumulator metrics({}, {}, 1.0, 0.0);
  Feed(metrics, 1.0, {.alarm = "010"});
  const MetricsSummary summary = metrics.Finish();
  EXPECT_FALSE(summary.ground_truth);
  EXPECT_TRUE(summary.episodes.empty());
  EXPECT_DOUBLE_EQ(summary.fault_free_s, 3.0);
  EXPECT_EQ(summary.false_alarms, 1);
  EXPECT_TRUE(summary.ToJson()["episodes"].is_array());
  EXPECT_FALSE(summary.ToJson()["ground_truth"].get<bool>());
}

TEST(Metrics, WrongFlagCountAborts) {
  MetricsAccumulator metrics({"a", "b"}, {}, 1.0, 0.0);
  const std::vector<double> flags = {0.0};
  EXPECT_DEATH(metrics.Observe(0.0, flags, false, -1, false, false), "one fault flag per fault");
}

TEST(Metrics, IsolatedOutOfRangeAborts) {
  MetricsAccumulator metrics({"a"}, {"x"}, 1.0, 0.0);
  const std::vector<double> flags = {0.0};
  EXPECT_DEATH(metrics.Observe(0.0, flags, false, 1, false, false), "isolation index");
  EXPECT_DEATH(metrics.Observe(0.0, flags, false, -2, false, false), "isolation index");
}

}  // namespace
}  // namespace fdi
