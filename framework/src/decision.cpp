#include "fdi/decision.hpp"

#include <algorithm>
#include <bit>
#include <map>

#include "fdi/error.hpp"
#include "fdi/events.hpp"

namespace fdi {

namespace {

bool Lists(const TestSpec& spec, const std::string& fault) {
  return std::find(spec.faults.begin(), spec.faults.end(), fault) != spec.faults.end();
}

}  // namespace

Decision::Decision(std::vector<JudgedTest> tests, int blind_channel)
    : tests_(std::move(tests)), blind_channel_(blind_channel), state_(tests_.size()) {
  FDI_DEMAND(tests_.size() <= 64, "a decision judges at most 64 tests");
  std::vector<std::string> faults;
  for (const auto& t : tests_) {
    for (const auto& f : t.spec.faults) {
      if (std::find(faults.begin(), faults.end(), f) == faults.end()) faults.push_back(f);
    }
  }
  // Each fault's signature is the set of tests that list it.
  std::map<std::uint64_t, std::vector<std::string>> by_signature;
  for (const auto& f : faults) {
    std::uint64_t signature = 0;
    for (std::size_t i = 0; i < tests_.size(); ++i) {
      if (Lists(tests_[i].spec, f)) signature |= std::uint64_t{1} << i;
    }
    by_signature[signature].push_back(f);
  }
  for (const auto& [signature, names] : by_signature) {
    std::string label;
    for (const auto& name : names) label += (label.empty() ? "" : "|") + name;
    signatures_.emplace_back(signature, static_cast<int>(labels_.size()));
    labels_.push_back(std::move(label));
  }
  unknown_ = static_cast<int>(labels_.size());
  labels_.push_back("unknown");
  ambiguous_ = static_cast<int>(labels_.size());
  labels_.push_back("ambiguous");
}

int Decision::Isolate(std::uint64_t pattern) const {
  if (pattern == 0) return -1;
  int best = unknown_;
  int best_size = 65;
  for (const auto& [signature, label] : signatures_) {
    if ((pattern & ~signature) != 0) continue;
    const int size = std::popcount(signature);
    if (size < best_size) {
      best = label;
      best_size = size;
    } else if (size == best_size) {
      best = ambiguous_;
    }
  }
  return best;
}

void Decision::Reset() {
  std::fill(state_.begin(), state_.end(), State{});
  was_blind_ = false;
  was_isolated_ = -1;
  last_pattern_ = 0;
  last_isolated_ = -1;
}

Decision::Verdict Decision::Judge(std::int64_t k, double t, std::span<double> bus,
                                  std::span<const char> evaluated, bool warmup,
                                  EventWriter* events) {
  const auto at = [&](int channel) { return bus[static_cast<std::size_t>(channel)]; };
  Verdict verdict;
  std::uint64_t pattern = 0;
  for (std::size_t i = 0; i < tests_.size(); ++i) {
    const JudgedTest& test = tests_[i];
    State& state = state_[i];
    bool gate_open = true;
    for (const int g : test.gates) gate_open = gate_open && at(g) == 0.0;
    verdict.blind = verdict.blind || !gate_open;
    const bool judging = gate_open && !warmup;
    state.open_since_evaluation = state.open_since_evaluation && judging;
    bool alarm = state.alarm;
    if (test.threshold >= 0) {
      if (evaluated[static_cast<std::size_t>(test.threshold)]) {
        const double r = at(test.residual);
        alarm = state.open_since_evaluation && (r < at(test.lo) || r > at(test.hi));
        state.open_since_evaluation = true;
      }
      alarm = alarm && judging;
    } else {
      alarm = judging && at(test.detector) != 0.0;
    }
    if (alarm != state.alarm && events != nullptr) {
      events->Write(k, t, alarm ? "alarm_on" : "alarm_off", test.spec.section, "");
    }
    state.alarm = alarm;
    bus[static_cast<std::size_t>(test.alarm_channel)] = alarm ? 1.0 : 0.0;
    if (alarm) pattern |= std::uint64_t{1} << i;
  }
  if (pattern != last_pattern_) {
    last_pattern_ = pattern;
    last_isolated_ = Isolate(pattern);
  }
  verdict.alarm = pattern != 0;
  verdict.isolated = last_isolated_;
  if (events != nullptr) {
    if (verdict.blind != was_blind_) {
      events->Write(k, t, verdict.blind ? "gate_closed" : "gate_open", "decision", "");
    }
    if (verdict.isolated != was_isolated_ && verdict.isolated >= 0) {
      events->Write(k, t, "isolated", "decision",
                    labels_[static_cast<std::size_t>(verdict.isolated)]);
    }
  }
  was_blind_ = verdict.blind;
  was_isolated_ = verdict.isolated;
  bus[static_cast<std::size_t>(blind_channel_)] = verdict.blind ? 1.0 : 0.0;
  return verdict;
}

}  // namespace fdi
