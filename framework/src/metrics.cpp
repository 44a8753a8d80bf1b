#include "fdi/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <utility>

#include "fdi/error.hpp"
#include "fdi/json.hpp"

namespace fdi {

namespace {

nlohmann::json StatsJson(const RunningStats& stats) {
  return {{"count", stats.count()}, {"mean", stats.mean()}, {"m2", stats.m2()}};
}

// The value at `key` of `object` (which `path` names), read by `read` with the key's path.
template <class Read>
decltype(auto) Field(const nlohmann::json& object, const std::string& path, const char* key,
                     Read read) {
  return read(JsonAt(object, path, key), JsonPath(path, key));
}

// Typed readers with a lower bound, for Field.
auto NumberFrom(double min) {
  return [min](const nlohmann::json& v, const std::string& key) { return JsonNumber(v, key, min); };
}
auto Number(const nlohmann::json& v, const std::string& key) {
  return JsonNumber(v, key);
}
auto Count(const nlohmann::json& v, const std::string& key) {
  return JsonInt(v, key, 0);
}

RunningStats StatsFromJson(const nlohmann::json& json, const std::string& path) {
  return RunningStats(Field(json, path, "count", Count), Field(json, path, "mean", Number),
                      Field(json, path, "m2", NumberFrom(0.0)));
}

}  // namespace

nlohmann::json MetricsSummary::ToJson() const {
  nlohmann::json episode_array = nlohmann::json::array();
  for (const EpisodeResult& episode : episodes) {
    nlohmann::json item = nlohmann::json::object();
    item["fault"] = episode.fault;
    item["start_s"] = episode.start_s;
    item["end_s"] = episode.end_s;
    item["detected"] = episode.detected;
    item["delay_s"] = episode.detected ? nlohmann::json(episode.delay_s) : nlohmann::json(nullptr);
    item["isolated_as"] =
        episode.isolated_as.empty() ? nlohmann::json(nullptr) : nlohmann::json(episode.isolated_as);
    item["alarm_s"] = episode.alarm_s;
    episode_array.push_back(std::move(item));
  }
  nlohmann::json out = nlohmann::json::object();
  out["episodes"] = std::move(episode_array);
  out["ground_truth"] = ground_truth;
  out["samples"] = samples;
  out["seconds_per_sample"] = seconds_per_sample;
  out["duration_s"] = duration_s;
  out["alarms"] = alarms;
  out["false_alarms"] = false_alarms;
  out["false_alarms_per_hour"] = false_alarms_per_hour;
  out["fault_free_s"] = fault_free_s;
  out["alarm_time_fault_free_s"] = alarm_time_fault_free_s;
  out["blind_time_s"] = blind_time_s;
  out["warmup_s"] = warmup_s;
  nlohmann::json residual_array = nlohmann::json::array();
  for (const ResidualMoments& r : residuals) {
    nlohmann::json faults = nlohmann::json::array();
    for (const auto& [fault, stats] : r.faults) faults.push_back({fault, StatsJson(stats)});
    residual_array.push_back(
        {{"residual", r.residual}, {"fault_free", StatsJson(r.fault_free)}, {"faults", faults}});
  }
  out["residuals"] = std::move(residual_array);
  return out;
}

MetricsSummary MetricsSummary::FromJson(const nlohmann::json& json, const std::string& path) {
  MetricsSummary m;
  const nlohmann::json& episodes = Field(json, path, "episodes", JsonArray);
  for (std::size_t i = 0; i < episodes.size(); ++i) {
    const nlohmann::json& item = episodes[i];
    const std::string where = JsonPath(path, "episodes[" + std::to_string(i) + "]");
    EpisodeResult e;
    e.fault = Field(item, where, "fault", JsonString);
    e.start_s = Field(item, where, "start_s", Number);
    e.end_s = Field(item, where, "end_s", Number);
    e.detected = Field(item, where, "detected", JsonBool);
    e.delay_s = e.detected ? Field(item, where, "delay_s", Number) : 0.0;
    e.isolated_as =
        Field(item, where, "isolated_as", [](const nlohmann::json& v, const std::string& key) {
          return v.is_null() ? std::string() : JsonString(v, key);
        });
    e.alarm_s = Field(item, where, "alarm_s", NumberFrom(0.0));
    m.episodes.push_back(std::move(e));
  }
  m.ground_truth = Field(json, path, "ground_truth", JsonBool);
  m.samples = Field(json, path, "samples", Count);
  m.seconds_per_sample = Field(json, path, "seconds_per_sample", NumberFrom(0.0));
  m.duration_s = Field(json, path, "duration_s", NumberFrom(0.0));
  m.alarms = Field(json, path, "alarms", Count);
  m.false_alarms = Field(json, path, "false_alarms", Count);
  m.false_alarms_per_hour = Field(json, path, "false_alarms_per_hour", NumberFrom(0.0));
  m.fault_free_s = Field(json, path, "fault_free_s", NumberFrom(0.0));
  m.alarm_time_fault_free_s = Field(json, path, "alarm_time_fault_free_s", NumberFrom(0.0));
  m.blind_time_s = Field(json, path, "blind_time_s", NumberFrom(0.0));
  m.warmup_s = Field(json, path, "warmup_s", NumberFrom(0.0));
  const nlohmann::json& residuals = Field(json, path, "residuals", JsonArray);
  for (std::size_t i = 0; i < residuals.size(); ++i) {
    const nlohmann::json& item = residuals[i];
    const std::string where = JsonPath(path, "residuals[" + std::to_string(i) + "]");
    ResidualMoments r;
    r.residual = Field(item, where, "residual", JsonString);
    r.fault_free = Field(item, where, "fault_free", StatsFromJson);
    const nlohmann::json& faults = Field(item, where, "faults", JsonArray);
    for (std::size_t k = 0; k < faults.size(); ++k) {
      const std::string key = JsonPath(where, "faults[" + std::to_string(k) + "]");
      const nlohmann::json& pair = JsonArray(faults[k], key);
      if (pair.size() != 2) {
        throw DataError("'" + key + "' holds " + JsonShown(pair) + ", not [fault, moments]");
      }
      r.faults.emplace_back(JsonString(pair[0], key + "[0]"), StatsFromJson(pair[1], key + "[1]"));
    }
    m.residuals.push_back(std::move(r));
  }
  return m;
}

MetricsAccumulator::MetricsAccumulator(std::vector<std::string> faults,
                                       std::vector<std::string> labels, double sample_period,
                                       double grace_s, std::vector<std::string> residuals)
    : faults_(std::move(faults)),
      labels_(std::move(labels)),
      sample_period_(sample_period),
      grace_s_(grace_s),
      open_(faults_.size()),
      last_end_(faults_.size(), -std::numeric_limits<double>::infinity()) {
  FDI_DEMAND(std::isfinite(sample_period_) && sample_period_ > 0.0,
             "the metrics sample period must be positive");
  FDI_DEMAND(std::isfinite(grace_s_) && grace_s_ >= 0.0,
             "the metrics grace period must be non-negative");
  summary_.ground_truth = !faults_.empty();
  summary_.seconds_per_sample = sample_period_;
  for (std::string& residual : residuals) {
    ResidualMoments r;
    r.residual = std::move(residual);
    for (const std::string& fault : faults_) r.faults.emplace_back(fault, RunningStats());
    summary_.residuals.push_back(std::move(r));
  }
  in_fault_.resize(faults_.size() * summary_.residuals.size());
}

void MetricsAccumulator::Observe(double t, std::span<const double> fault_flags, bool alarm,
                                 int isolated, bool blind, bool warmup,
                                 std::span<const double> residuals) {
  FDI_DEMAND(std::isfinite(t), "the metrics sample time must be finite");
  FDI_DEMAND(fault_flags.size() == faults_.size(),
             "one fault flag per fault must be given to the metrics");
  FDI_DEMAND(
      isolated >= -1 && (isolated < 0 || static_cast<std::size_t>(isolated) < labels_.size()),
      "the isolation index must be -1 or index an isolation label");
  FDI_DEMAND(residuals.size() == summary_.residuals.size(),
             "one value per judged residual must be given to the metrics");

  ++summary_.samples;
  if (warmup) ++warmup_samples_;
  if (blind) ++blind_samples_;
  const bool rising = alarm && !previous_alarm_;
  if (rising) ++summary_.alarms;

  // Episodes first: one that ends at this sample sets the fault's last_end_ used below.
  bool any_flag = false;
  for (std::size_t i = 0; i < faults_.size(); ++i) {
    Open& open = open_[i];
    const bool flag = fault_flags[i] != 0.0;
    if (flag) {
      any_flag = true;
      if (!open.active) {
        open.active = true;
        open.isolated = false;
        open.result = EpisodeResult{};
        open.result.fault = faults_[i];
        open.result.start_s = t;
      }
      open.result.end_s = t + sample_period_;
      if (!warmup) {
        RunningStats* stats = in_fault_.data() + i * residuals.size();
        for (std::size_t j = 0; j < residuals.size(); ++j) stats[j].Add(residuals[j]);
      }
      if (alarm) open.result.alarm_s += sample_period_;
      if (alarm && !open.result.detected) {
        open.result.detected = true;
        open.result.delay_s = t - open.result.start_s;
      }
      if (open.result.detected && !open.isolated && isolated >= 0) {
        open.isolated = true;
        open.result.isolated_as = labels_[static_cast<std::size_t>(isolated)];
      }
    } else if (open.active) {
      open.active = false;
      last_end_[i] = open.result.end_s;
      summary_.episodes.push_back(std::move(open.result));
      finished_fault_.push_back(i);
      open.result = EpisodeResult{};
    }
  }

  bool fault_free = !warmup && !any_flag;
  for (std::size_t i = 0; fault_free && i < faults_.size(); ++i) {
    if (t < last_end_[i] + grace_s_) fault_free = false;
  }
  if (fault_free) {
    ++fault_free_samples_;
    if (alarm) ++alarm_fault_free_samples_;
    if (rising) ++summary_.false_alarms;
    for (std::size_t j = 0; j < residuals.size(); ++j) {
      summary_.residuals[j].fault_free.Add(residuals[j]);
    }
  }

  previous_alarm_ = alarm;
  last_t_ = t;
}

MetricsSummary MetricsAccumulator::Finish() const {
  MetricsSummary out = summary_;
  for (std::size_t j = 0; j < out.residuals.size(); ++j) {
    for (std::size_t i = 0; i < faults_.size(); ++i) {
      out.residuals[j].faults[i].second = in_fault_[i * out.residuals.size() + j];
    }
  }
  std::vector<std::size_t> fault_of = finished_fault_;
  for (std::size_t i = 0; i < open_.size(); ++i) {
    if (!open_[i].active) continue;
    EpisodeResult episode = open_[i].result;
    episode.end_s = last_t_ + sample_period_;
    out.episodes.push_back(std::move(episode));
    fault_of.push_back(i);
  }

  // Finished episodes are stored in the order they ended; list them by start, ties by fault.
  std::vector<std::size_t> order(out.episodes.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    const double start_a = out.episodes[a].start_s;
    const double start_b = out.episodes[b].start_s;
    if (start_a != start_b) return start_a < start_b;
    return fault_of[a] < fault_of[b];
  });
  std::vector<EpisodeResult> sorted;
  sorted.reserve(order.size());
  for (std::size_t index : order) sorted.push_back(std::move(out.episodes[index]));
  out.episodes = std::move(sorted);

  const double ts = sample_period_;
  out.duration_s = static_cast<double>(out.samples) * ts;
  out.fault_free_s = static_cast<double>(fault_free_samples_) * ts;
  out.alarm_time_fault_free_s = static_cast<double>(alarm_fault_free_samples_) * ts;
  out.blind_time_s = static_cast<double>(blind_samples_) * ts;
  out.warmup_s = static_cast<double>(warmup_samples_) * ts;
  out.false_alarms_per_hour =
      out.fault_free_s > 0.0 ? static_cast<double>(out.false_alarms) / (out.fault_free_s / 3600.0)
                             : 0.0;
  return out;
}

}  // namespace fdi
