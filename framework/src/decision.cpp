#include "fdi/decision.hpp"

#include <algorithm>
#include <bit>
#include <map>

#include "fdi/error.hpp"
#include "fdi/events.hpp"

namespace fdi {

std::vector<std::string> SignedFaults(const TestSpec& spec) {
  std::vector<std::string> written;
  for (std::size_t f = 0; f < spec.faults.size(); ++f) {
    const int sign = f < spec.signs.size() ? spec.signs[f] : 0;
    written.push_back(spec.faults[f] + (sign > 0 ? "+" : sign < 0 ? "-" : ""));
  }
  return written;
}

Decision::Decision(std::vector<JudgedTest> tests, int blind_channel, std::int64_t isolation_window,
                   const std::vector<std::string>& either_sign)
    : tests_(std::move(tests)),
      blind_channel_(blind_channel),
      window_(isolation_window),
      state_(tests_.size()) {
  FDI_DEMAND(tests_.size() <= 64, "a decision judges at most 64 tests");
  // Each fault's signature: the tests that list it, with the direction each expects.
  std::vector<std::string> faults;
  std::map<std::string, Signature> of;
  for (std::size_t i = 0; i < tests_.size(); ++i) {
    const TestSpec& spec = tests_[i].spec;
    for (std::size_t f = 0; f < spec.faults.size(); ++f) {
      const std::string& name = spec.faults[f];
      if (!of.contains(name)) faults.push_back(name);
      Signature& s = of[name];
      const std::uint64_t bit = std::uint64_t{1} << i;
      const int sign = f < spec.signs.size() ? spec.signs[f] : 0;
      s.tests |= bit;
      if (sign > 0) s.up |= bit;
      if (sign < 0) s.down |= bit;
    }
  }
  for (const auto& name : either_sign) {
    if (of.contains(name)) of[name].either = true;
  }
  std::map<Signature, std::vector<std::string>> by_signature;
  for (const auto& f : faults) by_signature[of[f]].push_back(f);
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

int Decision::Isolate(std::uint64_t pattern, std::uint64_t up, std::uint64_t down) const {
  if (pattern == 0) return -1;
  int best = unknown_;
  int best_size = 65;
  for (const auto& [signature, label] : signatures_) {
    if ((pattern & ~signature.tests) != 0) continue;
    const bool as_written = (up & signature.down) == 0 && (down & signature.up) == 0;
    const bool flipped =
        signature.either && (up & signature.up) == 0 && (down & signature.down) == 0;
    if (!as_written && !flipped) continue;
    const int size = std::popcount(signature.tests);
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
  last_pattern_ = {};
  last_isolated_ = -1;
  window_open_ = false;
  seen_ = {};
}

const Decision::Signature& Decision::Windowed(std::int64_t k, const Signature& now) {
  static const Signature kNone;
  if (window_ == 0) return now;
  if (now.tests != 0) {
    if (!window_open_) {
      window_open_ = true;
      opened_at_ = k;
      seen_ = {};
    }
    last_alarm_ = k;
    seen_.tests |= now.tests;
    seen_.up |= now.up;
    seen_.down |= now.down;
  } else if (window_open_ && k - last_alarm_ > window_) {
    window_open_ = false;
  }
  return window_open_ && k - opened_at_ >= window_ ? seen_ : kNone;
}

std::pair<bool, int> Decision::Cause(std::size_t i, std::span<const double> bus,
                                     std::span<const char> evaluated, bool judging) {
  const auto at = [&](int channel) { return bus[static_cast<std::size_t>(channel)]; };
  const JudgedTest& test = tests_[i];
  State& state = state_[i];
  if (test.threshold >= 0) {
    // A threshold judges at its evaluations; between them its verdict holds.
    if (evaluated[static_cast<std::size_t>(test.threshold)]) {
      const double r = at(test.residual);
      const int direction = r > at(test.hi) ? 1 : r < at(test.lo) ? -1 : 0;
      state.cause = state.open_since_evaluation && direction != 0;
      if (state.cause) state.direction = direction;
      state.open_since_evaluation = true;
    }
    state.cause = state.cause && judging;
    return {state.cause, state.direction};
  }
  const bool active = judging && at(test.detector) != 0.0;
  if (!active) return {false, state.direction};
  const double d = test.direction >= 0 ? at(test.direction) : 0.0;
  return {true, d > 0.0 ? 1 : d < 0.0 ? -1 : 0};
}

Decision::Verdict Decision::Judge(std::int64_t k, double t, std::span<double> bus,
                                  std::span<const char> evaluated, bool warmup,
                                  EventWriter* events) {
  Verdict verdict;
  Signature pattern;
  for (std::size_t i = 0; i < tests_.size(); ++i) {
    const JudgedTest& test = tests_[i];
    State& state = state_[i];
    bool gate_open = true;
    for (const int g : test.gates) gate_open = gate_open && bus[static_cast<std::size_t>(g)] == 0.0;
    verdict.blind = verdict.blind || !gate_open;
    // Nothing alarms while a gate is closed or during the warm-up; a threshold judges only when
    // the gates were open at every sample since its previous evaluation.
    const bool judging = gate_open && !warmup;
    state.open_since_evaluation = state.open_since_evaluation && judging;
    const auto [cause, direction] = Cause(i, bus, evaluated, judging);
    if (cause) {
      state.direction = direction;
      state.held_until = k + 1 + test.hold_samples;
    }
    const bool alarm = cause || (judging && k < state.held_until);
    if (alarm != state.alarm && events != nullptr) {
      const char* detail = !alarm                ? ""
                           : state.direction > 0 ? "up"
                           : state.direction < 0 ? "down"
                                                 : "";
      events->Write(k, t, alarm ? "alarm_on" : "alarm_off", test.spec.section, detail);
    }
    if (!alarm) state.held_until = 0;
    state.alarm = alarm;
    bus[static_cast<std::size_t>(test.alarm_channel)] = alarm ? 1.0 : 0.0;
    if (alarm) {
      const std::uint64_t bit = std::uint64_t{1} << i;
      pattern.tests |= bit;
      if (state.direction > 0) pattern.up |= bit;
      if (state.direction < 0) pattern.down |= bit;
    }
  }
  const Signature& judged = Windowed(k, pattern);
  if (judged != last_pattern_) {
    last_pattern_ = judged;
    last_isolated_ = Isolate(judged.tests, judged.up, judged.down);
  }
  verdict.alarm = pattern.tests != 0;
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
