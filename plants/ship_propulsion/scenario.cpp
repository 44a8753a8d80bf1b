#include "scenario.hpp"

#include "fdi/params.hpp"

namespace fdi::ship {

const scenario::Syntax& ScenarioSyntax() {
  static const scenario::Syntax syntax = [] {
    scenario::Syntax s;
    s.keys = {"mode",         "initial_lever", "initial_pitch",      "initial_shaft_speed",
              "lever",        "lever_levels",  "lever_dwell",        "pitch",
              "pitch_levels", "shaft_speed",   "shaft_speed_levels", "dwell"};
    const scenario::FaultOption kind{
        "kind", "offset", "offset|loss",
        [](const std::string& v) { return v == "offset" || v == "loss"; },
        "kind must be offset or loss"};
    const scenario::FaultOption rise{"rise", "100", "SECONDS",
                                     [](const std::string& v) {
                                       const auto t = parse::Double(v);
                                       return t && *t >= 0.0;
                                     },
                                     "rise must be a time >= 0"};
    s.faults = {{"shaft_speed_high", 0.25, {}},
                {"shaft_speed_low", -0.25, {kind}},
                {"engine_gain", -0.20, {}},
                {"pitch_sensor", 0.1, {}},
                {"pitch_leak", 0.01, {rise}}};
    s.drift_parameters = {{"k_r", "hull resistance coefficient k_R (fouling: up)"},
                          {"k_t", "propeller thrust coefficient K_T (blade roughness: down)"},
                          {"k_q", "propeller torque coefficient K_Q (blade roughness: up)"},
                          {"k_y", "engine torque per fuel index K_y (wear: down)"}};
    return s;
  }();
  return syntax;
}

std::vector<std::pair<std::string, double>> KnownFaults() {
  std::vector<std::pair<std::string, double>> faults;
  for (const auto& kind : ScenarioSyntax().faults) faults.emplace_back(kind.name, kind.size);
  return faults;
}

const std::vector<std::pair<std::string, std::string>>& DriftParameters() {
  return ScenarioSyntax().drift_parameters;
}

Scenario ParseScenario(std::string_view text, const std::string& name) {
  const scenario::Reader r(text, name, ScenarioSyntax());
  Scenario s;
  static_cast<scenario::Common&>(s) = r.common();
  s.separate = r.Choice("mode", {"combinator", "separate"}, "combinator") == "separate";
  const std::vector<std::string> combinator_keys = {"initial_lever", "lever", "lever_levels",
                                                    "lever_dwell"};
  const std::vector<std::string> separate_keys = {
      "initial_pitch", "initial_shaft_speed", "pitch", "pitch_levels",
      "shaft_speed",   "shaft_speed_levels",  "dwell"};
  r.Refuse(s.separate ? combinator_keys : separate_keys,
           std::string("belongs to mode = ") + (s.separate ? "combinator" : "separate") +
               ", and this scenario is in mode = " + (s.separate ? "separate" : "combinator") +
               ".");
  if (s.separate) {
    s.pitch = r.Staircase("pitch", "pitch_levels", "dwell", -10.0, 10.0);
    s.shaft_speed = r.Staircase("shaft_speed", "shaft_speed_levels", "dwell", 0.0, 100.0);
    if (!r.Has("initial_pitch") || !r.Has("initial_shaft_speed")) {
      r.Fail("",
             "mode = separate needs 'initial_pitch' and 'initial_shaft_speed' (the steady "
             "state the plant starts in).");
    }
    s.initial_pitch = r.Number("initial_pitch", -10.0, 10.0, 0.0);
    s.initial_shaft_speed = r.Number("initial_shaft_speed", 1e-6, 100.0, 0.0);
  } else {
    s.lever = r.Staircase("lever", "lever_levels", "lever_dwell", 0.0, 1.0);
    s.initial_lever = r.Required("initial_lever", 0.0, 1.0,
                                 "mode = combinator needs 'initial_lever' (the lever whose steady "
                                 "state the plant starts in).");
  }
  // Levels and dwells belong to random staircases: anywhere else they are a mistake.
  if (s.separate) {
    r.Stray("pitch_levels", s.pitch.random, "pitch");
    r.Stray("shaft_speed_levels", s.shaft_speed.random, "shaft_speed");
    r.Stray("dwell", s.pitch.random || s.shaft_speed.random, "pitch or shaft_speed");
  } else {
    r.Stray("lever_levels", s.lever.random, "lever");
    r.Stray("lever_dwell", s.lever.random, "lever");
  }
  return s;
}

}  // namespace fdi::ship
