#include "sections.hpp"

#include <algorithm>
#include <string>

#include "fdi/error.hpp"

namespace fdi::chain {

namespace {

bool Known(const ConfigSection& section) {
  const std::string& name = section.name;
  const auto dot = name.find('.');
  const std::string_view prefix = std::string_view(name).substr(0, dot);
  return std::any_of(std::begin(kSectionKinds), std::end(kSectionKinds), [&](const SectionKind& k) {
    return k.named ? dot != std::string::npos && prefix == k.prefix : name == k.prefix;
  });
}

// "[plant], [run], ..., and [model.NAME], ...": the unnamed kinds, then the named ones.
std::string KindList() {
  std::string unnamed, named;
  for (const auto& kind : kSectionKinds) {
    std::string& list = kind.named ? named : unnamed;
    if (!list.empty()) list += ", ";
    list += "[" + std::string(kind.prefix) + (kind.named ? ".NAME]" : "]");
  }
  return unnamed + ", and " + named;
}

template <class F>
const ParamSchema& Schema(F declare) {
  static const ParamSchema schema = [&] {
    ParamSchema s;
    declare(s);
    return s;
  }();
  return schema;
}

}  // namespace

std::string ChannelOrigin(const Config& config, std::string_view section,
                          std::string_view channel) {
  if (const ConfigSection* s = config.Find(section)) {
    for (const auto& entry : s->entries) {
      for (const auto& word : parse::Words(entry.value)) {
        if (std::string_view(word).substr(0, word.find('[')) == channel) return entry.origin;
      }
    }
  }
  return config.Origin(section);
}

void CheckSections(const Config& config) {
  for (const auto& section : config.sections()) {
    if (Known(section)) continue;
    const std::string& name = section.name;
    const auto dot = name.find('.');
    const std::string prefix = name.substr(0, dot);
    std::string suggestion;
    std::size_t best = 99;
    for (const auto& kind : kSectionKinds) {
      const std::size_t d = parse::EditDistance(prefix, kind.prefix);
      if (d < best) {
        best = d;
        suggestion = kind.prefix;
      }
    }
    throw ConfigError(section.origin + ": unknown section [" + name + "]. Sections are " +
                      KindList() +
                      (best <= 2 ? "; did you mean [" + suggestion +
                                       (dot == std::string::npos ? "" : name.substr(dot)) + "]?"
                                 : "."));
  }
}

const ParamSchema& RunSchema() {
  return Schema([](ParamSchema& s) {
    s.Add("seed", 1, "", "Seed of the plant's random generators for `fdi run`").Min(0);
    s.Add("grace", 30.0, "s",
          "After each fault episode, alarms within this time are not counted as false")
        .Min(0);
    s.Add("restart_after_warmup", true, "",
          "Reset every stage once the delayed taps hold real samples (the warm-up), so nothing "
          "computed from the repeated first sample carries over (false: the stages run on from "
          "the first sample, their windows aligned on it)");
  });
}

const ParamSchema& TrainSchema() {
  return Schema([](ParamSchema& s) {
    s.Add("data", ParamType::kList, "", "",
          "Sections [data.NAME] of fault-free plants (simulated or recorded) to train and "
          "calibrate on");
    s.Add("calibrate_on", ParamType::kList, "", "",
          "Sections [data.NAME] that stages calibrate on instead (data no model trains on, so "
          "every row counts as held out): long fault-free runs for rare-event figures such as "
          "a false-alarm rate; default: the held-out rows of `data`");
    s.Add("validation_fraction", 0.2, "1",
          "Share of each data source, taken from its end, held out for validation")
        .Min(0.0)
        .Max(0.9);
    s.Add("seed", 1, "", "Seed of the data plants' noise and of training").Min(0);
  });
}

const ParamSchema& TestSchema() {
  return Schema([](ParamSchema& s) {
    s.Required("residual", ParamType::kString, "", "The residual channel this test judges");
    s.Optional("threshold", ParamType::kString, "",
               "A [threshold.NAME] section whose limits judge the residual");
    s.Optional("detector", ParamType::kString, "",
               "A [detector.NAME] section run on the residual whose state is the alarm");
    s.Add("gates", ParamType::kList, "", "",
          "[detector.NAME] sections on the inputs: the test is suspended while any is active");
    s.Add("faults", ParamType::kList, "", "",
          "The faults this test indicates (its signature); `name+` or `name-` when the fault "
          "sets the alarm off upwards (above the limits, a detector's rise) or downwards only");
    s.Add("hold", 0.0, "s",
          "The alarm stays on this long after its cause has gone, so one excursion is one alarm")
        .Min(0.0);
  });
}

const ParamSchema& DecisionSchema() {
  return Schema([](ParamSchema& s) {
    s.Add("isolation_window", 0.0, "s",
          "Isolate this long after the first alarm, on every alarm and direction seen since; "
          "the window closes after as long without an alarm (0: isolate each sample's alarms)")
        .Min(0.0);
    s.Add("either_sign", ParamType::kList, "", "",
          "Faults whose size may take either sign (a sensor bias): each signature holds as the "
          "tests write it and with every direction flipped");
  });
}

}  // namespace fdi::chain
