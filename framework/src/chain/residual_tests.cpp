#include "residual_tests.hpp"

#include <algorithm>
#include <cmath>

#include "fdi/error.hpp"
#include "sections.hpp"

namespace fdi::chain {

namespace {

std::string Join(const std::vector<std::string>& words) {
  std::string text;
  for (std::size_t i = 0; i < words.size(); ++i) text += (i > 0 ? ", " : "") + words[i];
  return text;
}

// The slot index of `section`, which must be a stage of `role`; `who` names the test.
int SlotOf(const std::vector<Slot>& slots, const std::string& section, Role role,
           const std::string& who) {
  for (std::size_t s = 0; s < slots.size(); ++s) {
    const Stage& stage = *slots[s].stage;
    if (stage.section() != section) continue;
    if (stage.role() != role) {
      throw ConfigError(who + " names [" + section + "], which is a " + RoleName(stage.role()) +
                        ", not a " + RoleName(role) + ".");
    }
    return static_cast<int>(s);
  }
  throw ConfigError(who + " names [" + section + "], which is not a section of this config.");
}

// `faults = a+ b- c`: names and the direction each expects (+1, -1, 0 for either).
void ReadFaults(const Params& params, const std::string& who, TestSpec& spec) {
  for (std::string token : params.GetList("faults")) {
    const char last = token.back();
    const int sign = last == '+' ? 1 : last == '-' ? -1 : 0;
    if (sign != 0) token.pop_back();
    if (token.empty() || token.back() == '+' || token.back() == '-') {
      throw ConfigError(who + " faults: '" + token + std::string(1, last) +
                        "' is not a fault name, optionally followed by one + or -.");
    }
    if (std::find(spec.faults.begin(), spec.faults.end(), token) != spec.faults.end()) {
      throw ConfigError(who + " lists fault '" + token + "' twice.");
    }
    spec.faults.push_back(token);
    spec.signs.push_back(sign);
  }
}

JudgedTest ResolveTest(const Params& params, const std::string& section, const std::string& who,
                       const std::vector<Slot>& slots, const Wiring& w, double sample_period) {
  JudgedTest t;
  t.spec.section = section;
  t.spec.residual = params.GetString("residual");
  t.spec.threshold = params.Has("threshold") ? params.GetString("threshold") : "";
  t.spec.detector = params.Has("detector") ? params.GetString("detector") : "";
  t.spec.gates = params.GetList("gates");
  ReadFaults(params, who, t.spec);
  t.spec.hold = params.GetDouble("hold");
  t.hold_samples = static_cast<std::int64_t>(std::llround(t.spec.hold / sample_period));
  t.residual = w.channels.Find(t.spec.residual);
  if (t.residual < 0) {
    throw ConfigError(who + " judges residual channel '" + t.spec.residual +
                      "', which nothing in the chain writes. The channels are: " +
                      Join(w.channels.names()) + ".");
  }
  if (t.spec.threshold.empty() == t.spec.detector.empty()) {
    throw ConfigError(who +
                      " needs exactly one of 'threshold = [threshold.NAME]' and "
                      "'detector = [detector.NAME]'.");
  }
  if (!t.spec.threshold.empty()) {
    t.threshold = SlotOf(slots, t.spec.threshold, Role::kThreshold, who);
    t.lo = w.out_begin[static_cast<std::size_t>(t.threshold)];
    t.hi = t.lo + 1;
  } else {
    const int s = SlotOf(slots, t.spec.detector, Role::kChangeDetector, who);
    t.detector = w.out_begin[static_cast<std::size_t>(s)];
    t.direction = w.channels.Find(t.spec.detector + std::string(kDirectionSuffix));
  }
  for (const auto& gate : t.spec.gates) {
    const int s = SlotOf(slots, gate, Role::kChangeDetector, who);
    t.gates.push_back(w.out_begin[static_cast<std::size_t>(s)]);
  }
  return t;
}

}  // namespace

Decision MakeDecision(const Config& config, const std::vector<Slot>& slots, Wiring& w,
                      double sample_period, std::vector<Params>& resolved) {
  const auto sections = config.SectionsWithPrefix("test");
  if (sections.size() > 64) throw ConfigError(config.name() + ": more than 64 tests.");
  std::vector<JudgedTest> tests;
  for (const auto& section : sections) {
    Params params = Resolve(config, section, TestSchema(), "", {});
    resolved.push_back(params);
    tests.push_back(ResolveTest(params, section, config.Origin(section) + ": [" + section + "]",
                                slots, w, sample_period));
  }
  // A test judges what the plant and the stages write, never another test's alarm.
  for (auto& t : tests) {
    t.alarm_channel = w.AddDecisionChannel(t.spec.section + ".alarm", "[" + t.spec.section + "]");
  }
  const int blind = w.AddDecisionChannel("blind", "the decision");
  const Params decision = Resolve(config, "decision", DecisionSchema(), "", {});
  if (config.Find("decision") != nullptr) resolved.push_back(decision);
  const auto window = static_cast<std::int64_t>(
      std::llround(decision.GetDouble("isolation_window") / sample_period));
  // Either sign only means something for a fault a test lists.
  const std::vector<std::string> either = decision.GetList("either_sign");
  for (const std::string& fault : either) {
    const bool listed = std::any_of(tests.begin(), tests.end(), [&](const JudgedTest& t) {
      return std::find(t.spec.faults.begin(), t.spec.faults.end(), fault) != t.spec.faults.end();
    });
    if (!listed) {
      throw ConfigError(config.Origin("decision") + ": [decision] either_sign names '" + fault +
                        "', which no [test.NAME] lists in its faults.");
    }
  }
  return Decision(std::move(tests), blind, window, either);
}

}  // namespace fdi::chain
