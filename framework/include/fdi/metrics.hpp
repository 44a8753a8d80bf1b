#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "fdi/export.hpp"
#include "fdi/running_stats.hpp"

namespace fdi {

/// One fault episode: a maximal run of samples with the ground-truth flag `fault_<fault>` set.
struct EpisodeResult {
  std::string fault;
  double start_s = 0.0;     // time of the first flagged sample
  double end_s = 0.0;       // time of the last flagged sample plus one sample period
  bool detected = false;    // an alarm was on at some sample of the episode
  double delay_s = 0.0;     // time of the first alarmed sample of the episode minus start_s
  std::string isolated_as;  // isolation label at/after detection within the episode, "" if none
  double alarm_s = 0.0;     // time with the alarm on within the episode
  /// The share of the episode from its first alarm to its end with the alarm on (0 when not
  /// detected): near 1 when the alarm holds, lower when it drops out, as it does when an
  /// adapting model learns the fault away.
  double held_share() const {
    const double rest = end_s - start_s - delay_s;
    return detected && rest > 0.0 ? alarm_s / rest : 0.0;
  }
};

/// The values of one judged residual over a run, outside warm-up: at fault-free samples, and at
/// the samples inside each fault's episodes (samples with a gate closed included).
struct ResidualMoments {
  std::string residual;     // its channel
  RunningStats fault_free;  // fault-free as the metrics count it (no grace period, no episode)
  std::vector<std::pair<std::string, RunningStats>> faults;  // per fault, in the plant's order
};

/// What a run's detection achieved, against ground truth (framework-owned, used by run and bench).
struct FDI_EXPORT MetricsSummary {
  std::vector<EpisodeResult> episodes;
  bool ground_truth = false;  // the plant gave at least one fault flag channel
  std::int64_t samples = 0;
  double seconds_per_sample = 0.0;     // the sample period
  double duration_s = 0.0;             // samples * sample period
  std::int64_t alarms = 0;             // rising edges of the alarm, anywhere
  std::int64_t false_alarms = 0;       // rising edges at fault-free samples
  double fault_free_s = 0.0;           // time outside episodes, their grace periods and warm-up
  double false_alarms_per_hour = 0.0;  // false_alarms / fault-free hours (0 when no such time)
  double alarm_time_fault_free_s = 0.0;
  double blind_time_s = 0.0;               // time with a gate closed
  double warmup_s = 0.0;                   // time before decisions start (delay taps filling)
  std::vector<ResidualMoments> residuals;  // per judged residual, in test order, each once

  nlohmann::json ToJson() const;
  /// Reads what ToJson wrote; a missing field, one of another type or a count or time below zero
  /// is a DataError naming it, after `path` ("jobs[3].metrics").
  static MetricsSummary FromJson(const nlohmann::json& json, const std::string& path = "");
};

/// Accumulates the metrics sample by sample, in constant memory per episode.
///
/// Each sample stands for one sample period of time. A sample is fault-free when no fault flag is
/// set, it is not in warm-up, and it is not within `grace_s` after the end of an episode
/// (t < end_s + grace_s). A false alarm is a rising edge of the alarm (on now, off at the previous
/// sample or at the first sample) at a fault-free sample.
class FDI_EXPORT MetricsAccumulator {
 public:
  /// `faults`: fault names (without the `fault_` prefix), in the order of the flags given to
  /// Observe. `labels`: the isolation labels that `isolated` indexes.
  /// `residuals`: the channels of the judged residuals, in the order of the values given to
  /// Observe.
  MetricsAccumulator(std::vector<std::string> faults, std::vector<std::string> labels,
                     double sample_period, double grace_s, std::vector<std::string> residuals = {});

  /// One sample: `fault_flags[i]` != 0 while fault i is active; `alarm` true while any test is in
  /// alarm; `isolated` an index into labels or -1; `blind` true while a gate is closed; `warmup`
  /// true before decisions start; `residuals[j]` the value of residual j.
  void Observe(double t, std::span<const double> fault_flags, bool alarm, int isolated, bool blind,
               bool warmup, std::span<const double> residuals = {});
  MetricsSummary Finish() const;

 private:
  struct Open {
    bool active = false;
    EpisodeResult result;
    bool isolated = false;
  };
  std::vector<std::string> faults_;
  std::vector<std::string> labels_;
  double sample_period_;
  double grace_s_;
  std::vector<Open> open_;
  std::vector<double> last_end_;  // end time of each fault's last episode (-inf if none)
  MetricsSummary summary_;
  std::vector<RunningStats> in_fault_;       // [fault * residuals + residual]
  std::vector<std::size_t> finished_fault_;  // fault index of each of summary_.episodes
  std::int64_t fault_free_samples_ = 0;
  std::int64_t alarm_fault_free_samples_ = 0;
  std::int64_t blind_samples_ = 0;
  std::int64_t warmup_samples_ = 0;
  bool previous_alarm_ = false;
  double last_t_ = 0.0;
};

}  // namespace fdi
