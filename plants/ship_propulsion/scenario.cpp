#include "scenario.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <sstream>

#include "fdi/error.hpp"
#include "fdi/params.hpp"
#include "fdi/text.hpp"
#include "random.hpp"

namespace fdi::ship {

namespace {

// Uniform in [lo, hi) from the top 53 bits of one draw. mt19937_64's bits are the same
// everywhere; std::uniform_real_distribution's are not.
double Uniform(std::mt19937_64& rng, double lo, double hi) {
  return lo + (hi - lo) * (static_cast<double>(rng() >> 11) * 0x1.0p-53);
}

// Uniform in {0, ..., m - 1}, m > 0, without the bias of a plain modulo: the lowest 2^64 mod m
// values are drawn again, so every residue has the same number of draws behind it.
std::uint64_t Below(std::mt19937_64& rng, std::uint64_t m) {
  const std::uint64_t rejected = (0 - m) % m;
  for (;;) {
    const std::uint64_t r = rng();
    if (r >= rejected) return r % m;
  }
}

// A field's value for one run: drawn uniformly from its range, if it has one (which is then
// cleared).
void Draw(std::mt19937_64& rng, std::optional<Range>& range, double& value) {
  if (range) value = Uniform(rng, range->lo, range->hi);
  range.reset();
}

}  // namespace

const std::vector<std::pair<std::string, double>>& KnownFaults() {
  static const std::vector<std::pair<std::string, double>> faults = {{"shaft_speed_high", 0.25},
                                                                     {"shaft_speed_low", -0.25},
                                                                     {"engine_gain", -0.20},
                                                                     {"pitch_sensor", 0.1},
                                                                     {"pitch_leak", 0.01}};
  return faults;
}

const std::vector<std::pair<std::string, std::string>>& DriftParameters() {
  static const std::vector<std::pair<std::string, std::string>> parameters = {
      {"k_r", "hull resistance coefficient k_R (fouling: up)"},
      {"k_t", "propeller thrust coefficient K_T (blade roughness: down)"},
      {"k_q", "propeller torque coefficient K_Q (blade roughness: up)"},
      {"k_y", "engine torque per fuel index K_y (wear: down)"}};
  return parameters;
}

std::vector<Profile::Step> Profile::Draw(std::mt19937_64& rng, double duration) const {
  if (!random) return steps;
  const auto uniform = [&](double lo, double hi) { return Uniform(rng, lo, hi); };
  // The plant starts in the steady state of its initial setting and holds it for a first
  // dwell; then a new level after each dwell.
  std::vector<Step> drawn;
  for (double t = uniform(dwell_min, dwell_max); t < duration; t += uniform(dwell_min, dwell_max)) {
    drawn.push_back({t, uniform(level_lo, level_hi)});
  }
  return drawn;
}

namespace {

const char* const kKeys[] = {"duration",
                             "sample_period",
                             "seed",
                             "mode",
                             "initial_lever",
                             "initial_pitch",
                             "initial_shaft_speed",
                             "lever",
                             "lever_levels",
                             "lever_dwell",
                             "pitch",
                             "pitch_levels",
                             "shaft_speed",
                             "shaft_speed_levels",
                             "dwell",
                             "fault",
                             "faults_per_run",
                             "drift"};

struct Line {
  std::string value;
  std::string where;
};

[[noreturn]] void Fail(const std::string& where, const std::string& what) {
  throw ConfigError(where + ": " + what);
}

double Number(const Line& line, const std::string& key, double min, double max) {
  const auto v = parse::Double(line.value);
  if (!v || *v < min || *v > max) {
    Fail(line.where, "scenario key '" + key + "' = " + Quote(line.value) + " is not a number in [" +
                         parse::Format(min) + ", " + parse::Format(max) + "].");
  }
  return *v;
}

std::pair<double, double> Pair(const Line& line, const std::string& key, double min) {
  const auto words = parse::Words(line.value);
  const auto a = words.size() == 2 ? parse::Double(words[0]) : std::nullopt;
  const auto b = words.size() == 2 ? parse::Double(words[1]) : std::nullopt;
  if (!a || !b || *a > *b || *a < min) {
    Fail(line.where, "scenario key '" + key + "' = " + Quote(line.value) +
                         " is not two numbers 'lo hi' with " + parse::Format(min) +
                         " <= lo <= hi.");
  }
  return {*a, *b};
}

Profile Steps(const Line& line, const std::string& key) {
  Profile p;
  p.given = true;
  if (parse::Trim(line.value) == "random") {
    p.random = true;
    return p;
  }
  if (parse::Trim(line.value).ends_with(',')) {
    Fail(line.where, "scenario key '" + key + "' = " + Quote(line.value) +
                         " ends in ','; write the steps 'time:value' separated by commas.");
  }
  std::stringstream items(line.value);
  std::string item;
  double last = -1.0;
  while (std::getline(items, item, ',')) {
    const std::string text = parse::Trim(item);
    const auto colon = text.find(':');
    const auto t = colon == std::string::npos ? std::nullopt : parse::Double(text.substr(0, colon));
    const auto v =
        colon == std::string::npos ? std::nullopt : parse::Double(text.substr(colon + 1));
    if (!t || !v) {
      Fail(line.where, "scenario key '" + key + "': " + Quote(text) +
                           " is not a step 'time:value' (write " + key +
                           " = 600:0.9, 1500:0.6, or " + key + " = random).");
    }
    if (*t < 0.0 || *t <= last) {
      Fail(line.where, "scenario key '" + key + "': step times must increase from 0 on; " +
                           Quote(text) + " does not.");
    }
    last = *t;
    p.steps.push_back({*t, *v});
  }
  if (p.steps.empty()) Fail(line.where, "scenario key '" + key + "' is empty.");
  return p;
}

// A field of a fault line: a number, or a range `lo..hi` of two numbers (its value is lo).
struct Field {
  double value = 0.0;
  std::optional<Range> range;
};

std::optional<Field> ReadField(const std::string& word) {
  const auto dots = word.find("..");
  if (dots == std::string::npos) {
    const auto v = parse::Double(word);
    if (!v) return std::nullopt;
    return Field{*v, std::nullopt};
  }
  // Exactly one "..": "1...2" could be read as 1..0.2 or as 1...2 and is refused.
  if (word.find("..", dots + 1) != std::string::npos) return std::nullopt;
  const auto lo = parse::Double(word.substr(0, dots));
  const auto hi = parse::Double(word.substr(dots + 2));
  if (!lo || !hi) return std::nullopt;
  return Field{*lo, Range{*lo, *hi}};
}

// A field of a fault or drift line read by ReadField, or `usage` called with what is wrong:
// `what` says which numbers it takes, `valid` checks the lowest (and the highest, with
// `both_ends`).
template <class Valid, class Usage>
Field RangeField(const char* label, const std::string& word, const std::string& what,
                 const Valid& valid, bool both_ends, const Usage& usage) {
  const auto read = ReadField(word);
  if (!read || !valid(read->value) || (both_ends && read->range && !valid(read->range->hi))) {
    usage(std::string(label) + " " + Quote(word) + " is not " + what +
          " or a range 'lo..hi' of them");
  }
  if (read->range && read->range->lo > read->range->hi) {
    usage(std::string(label) + " " + Quote(word) +
          " is a range with lo > hi; write it as 'lo..hi'");
  }
  // A run draws lo + (hi - lo) u, which is not a number when hi - lo overflows.
  if (read->range && !std::isfinite(read->range->hi - read->range->lo)) {
    usage(std::string(label) + " '" + word +
          "' is a range wider than the largest number; its draws would not be finite");
  }
  return *read;
}

// One `fault =` line of a scenario lasting `duration` seconds.
FaultSpec Fault(const Line& line, double duration) {
  const auto words = parse::Words(line.value);
  FaultSpec f;
  f.origin = line.where;
  const auto usage = [&](const std::string& why) {
    Fail(line.where, "fault = " + Quote(line.value) + ": " + why +
                         " (write fault = NAME START DURATION [SIZE] [key=value ...]; START, "
                         "DURATION and SIZE may be ranges lo..hi, drawn per run).");
  };
  // START, DURATION or SIZE: `what` says which numbers it takes, `valid` checks the lowest.
  const auto field = [&](const char* label, const std::string& word, const std::string& what,
                         const auto& valid) {
    return RangeField(label, word, what, valid, false, usage);
  };
  if (words.size() < 3) usage("too few fields");
  f.name = words[0];
  const auto& known = KnownFaults();
  const auto it =
      std::find_if(known.begin(), known.end(), [&](const auto& k) { return k.first == f.name; });
  if (it == known.end()) {
    std::string names;
    for (const auto& k : known) names += " " + k.first;
    usage("unknown fault " + Quote(f.name) + "; the faults are:" + names);
  }
  f.size = it->second;
  const Field start = field("START", words[1], "a time >= 0", [](double v) { return v >= 0.0; });
  const Field length = field("DURATION", words[2], "a time > 0", [](double v) { return v > 0.0; });
  // A start drawn at or after the end of the run would leave that run without its fault.
  if (start.range && start.range->hi >= duration) {
    usage("START " + Quote(words[1]) + " reaches the end of the scenario (duration " +
          parse::Format(duration) + " s), so a run drawing a start from there on would have no " +
          "fault; keep hi below the duration");
  }
  // A fault that starts at or after the end never happens: the run would miss it silently.
  if (!start.range && start.value >= duration) {
    usage("START " + Quote(words[1]) + " is at or after the end of the scenario (duration " +
          parse::Format(duration) + " s), so the fault would never start; keep START below the " +
          "duration");
  }
  f.start = start.value;
  f.start_range = start.range;
  f.duration = length.value;
  f.duration_range = length.range;
  std::size_t i = 3;
  if (i < words.size() && words[i].find('=') == std::string::npos) {
    const Field size = field("SIZE", words[i], "a number", [](double) { return true; });
    f.size = size.value;
    f.size_range = size.range;
    ++i;
  }
  std::vector<std::string> keys;
  for (; i < words.size(); ++i) {
    const auto eq = words[i].find('=');
    if (eq == std::string::npos) usage(Quote(words[i]) + " is not key=value");
    const std::string key = words[i].substr(0, eq);
    const std::string value = words[i].substr(eq + 1);
    if (std::find(keys.begin(), keys.end(), key) != keys.end()) {
      usage("'" + key + "' is given twice");
    }
    keys.push_back(key);
    if (key == "kind" && f.name == "shaft_speed_low") {
      if (value != "offset" && value != "loss") usage("kind must be offset or loss");
      f.kind = value;
    } else if (key == "rise" && f.name == "pitch_leak") {
      const auto rise = parse::Double(value);
      if (!rise || *rise < 0.0) usage("rise must be a time >= 0");
      f.rise = *rise;
    } else if (key == "sign") {
      if (value != "random") usage("sign must be random (the size's sign drawn per run)");
      f.random_sign = true;
    } else {
      usage("fault " + f.name + " takes no key " + Quote(key) + " (it takes " +
            (f.name == "shaft_speed_low" ? "kind=offset|loss and "
             : f.name == "pitch_leak"    ? "rise=SECONDS and "
                                         : "") +
            "sign=random)");
    }
  }
  return f;
}

// One `drift =` line of a scenario lasting `duration` seconds.
DriftSpec Drift(const Line& line, double duration) {
  const auto words = parse::Words(line.value);
  DriftSpec d;
  d.origin = line.where;
  const auto usage = [&](const std::string& why) {
    Fail(line.where, "drift = " + Quote(line.value) + ": " + why +
                         " (write drift = PARAMETER START DURATION CHANGE, CHANGE relative: "
                         "drift = k_r 0 36000 0.25 is the hull resistance up 25 % over 10 h; "
                         "START, DURATION and CHANGE may be ranges lo..hi, drawn per run).");
  };
  // Every value of a range obeys the rule: `valid` checks both ends.
  const auto field = [&](const char* label, const std::string& word, const std::string& what,
                         const auto& valid) {
    return RangeField(label, word, what, valid, true, usage);
  };
  if (words.size() != 4) usage(words.size() < 4 ? "too few fields" : "too many fields");
  d.parameter = words[0];
  const auto& known = DriftParameters();
  if (std::none_of(known.begin(), known.end(),
                   [&](const auto& k) { return k.first == d.parameter; })) {
    std::string names;
    for (const auto& k : known) names += " " + k.first;
    usage("unknown parameter " + Quote(d.parameter) + "; a drift changes one of:" + names);
  }
  const Field start =
      field("START", words[1], "a time >= 0", [&](double v) { return v >= 0.0 && v < duration; });
  const Field length = field("DURATION", words[2], "a time > 0",
                             [](double v) { return v > 0.0 && std::isfinite(v); });
  // The parameter must stay positive: a change of -100 % or less would stop the plant.
  const Field change = field("CHANGE", words[3], "a relative change > -1 (-0.05 is -5 %)",
                             [](double v) { return v > -1.0 && v <= 100.0; });
  d.start = start.value;
  d.start_range = start.range;
  d.duration = length.value;
  d.duration_range = length.range;
  d.change = change.value;
  d.change_range = change.range;
  return d;
}

}  // namespace

Scenario ParseScenario(std::string_view text, const std::string& name) {
  std::map<std::string, Line> lines;
  std::vector<Line> faults, drifts;
  std::istringstream in{std::string(StripBom(text))};
  std::string raw;
  int number = 0;
  bool in_other_section = false;
  while (std::getline(in, raw)) {
    ++number;
    const std::string where = name + ":" + std::to_string(number);
    if (raw.ends_with('\r')) raw.pop_back();
    if (raw.size() > kMaxScenarioLineBytes) {
      Fail(where, "the line is longer than " + ByteSize(kMaxScenarioLineBytes) +
                      ", the longest line a scenario may have.");
    }
    if (const std::string problem = LineProblem(raw); !problem.empty()) {
      Fail(where, "the line " + problem + ".");
    }
    const std::string line = parse::Trim(std::string_view(raw).substr(0, raw.find('#')));
    if (line.empty()) continue;
    if (line.front() == '[') {
      const std::string section = parse::Trim(std::string_view(line).substr(1, line.size() - 2));
      if (line.back() != ']') Fail(where, Quote(line) + " is missing its ']'.");
      in_other_section = section != "scenario";
      continue;
    }
    if (in_other_section) continue;  // a chain config may hold the scenario in [scenario]
    const auto eq = line.find('=');
    if (eq == std::string::npos) Fail(where, Quote(line) + " is not a 'key = value' line.");
    const std::string key = parse::Trim(std::string_view(line).substr(0, eq));
    Line entry{parse::Trim(std::string_view(line).substr(eq + 1)), where};
    if (std::find(std::begin(kKeys), std::end(kKeys), key) == std::end(kKeys)) {
      std::string best;
      std::size_t distance = 99;
      for (const char* k : kKeys) {
        const std::size_t d = parse::EditDistance(key, k);
        if (d < distance) {
          distance = d;
          best = k;
        }
      }
      Fail(where, "unknown scenario key " + Quote(key) +
                      (distance * 3 <= std::max(key.size(), best.size()) + 1
                           ? "; did you mean '" + best + "'?"
                           : "."));
    }
    if (key == "fault") {
      if (faults.size() == kMaxFaultLines) {
        Fail(where, "a fault = line beyond the " + std::to_string(kMaxFaultLines) +
                        " a scenario may have.");
      }
      faults.push_back(entry);
      continue;
    }
    if (key == "drift") {
      if (drifts.size() == kMaxFaultLines) {
        Fail(where, "a drift = line beyond the " + std::to_string(kMaxFaultLines) +
                        " a scenario may have.");
      }
      drifts.push_back(entry);
      continue;
    }
    if (lines.contains(key)) {
      Fail(where, "scenario key '" + key + "' is set twice (first at " + lines[key].where + ").");
    }
    lines[key] = entry;
  }

  Scenario s;
  s.name = name;
  const auto has = [&](const std::string& key) { return lines.contains(key); };
  if (!has("duration")) Fail(name, "the scenario needs 'duration = SECONDS'.");
  s.duration = Number(lines["duration"], "duration", 1e-9, 1e12);
  if (has("sample_period"))
    s.sample_period = Number(lines["sample_period"], "sample_period", 1e-9, 1e6);
  // A run has round(duration / sample_period) samples: at least one, and a count that fits.
  const double samples = s.duration / s.sample_period;
  if (samples < 1.0 || samples > kMaxSamples) {
    Fail(lines["duration"].where, "scenario key 'duration' = " + Quote(lines["duration"].value) +
                                      " makes " + parse::Format(samples) +
                                      " samples of sample_period " +
                                      parse::Format(s.sample_period) + " s; a run has from 1 to " +
                                      parse::Format(kMaxSamples) + " samples.");
  }
  if (has("seed")) {
    const auto seed = parse::Int(lines["seed"].value);
    if (!seed || *seed < 0)
      Fail(lines["seed"].where,
           "scenario key 'seed' = " + Quote(lines["seed"].value) + " is not an integer >= 0.");
    s.seed = static_cast<std::uint64_t>(*seed);
  }
  if (has("mode")) {
    const std::string mode = lines["mode"].value;
    if (mode != "combinator" && mode != "separate") {
      Fail(lines["mode"].where,
           "scenario key 'mode' = " + Quote(mode) + " is not combinator or separate.");
    }
    s.separate = mode == "separate";
  }
  const std::vector<std::string> combinator_keys = {"initial_lever", "lever", "lever_levels",
                                                    "lever_dwell"};
  const std::vector<std::string> separate_keys = {
      "initial_pitch", "initial_shaft_speed", "pitch", "pitch_levels",
      "shaft_speed",   "shaft_speed_levels",  "dwell"};
  for (const std::string& key : s.separate ? combinator_keys : separate_keys) {
    if (has(key)) {
      Fail(lines[key].where, "scenario key '" + std::string(key) +
                                 "' belongs to mode = " + (s.separate ? "combinator" : "separate") +
                                 ", and this scenario is in mode = " +
                                 (s.separate ? "separate" : "combinator") + ".");
    }
  }
  const auto profile = [&](const char* key, const char* levels, const char* dwell, double min_level,
                           double max_level) {
    Profile p;
    if (!has(key)) return p;
    p = Steps(lines[key], key);
    for (const auto& step : p.steps) {
      // A step at or after the end is never reached.
      if (step.t >= s.duration) {
        Fail(lines[key].where, "scenario key '" + std::string(key) + "': the step at " +
                                   parse::Format(step.t) +
                                   " s is at or after the end of the scenario (duration " +
                                   parse::Format(s.duration) + " s), so it is never reached.");
      }
      if (step.value < min_level || step.value > max_level) {
        Fail(lines[key].where, "scenario key '" + std::string(key) + "': value " +
                                   parse::Format(step.value) + " is outside [" +
                                   parse::Format(min_level) + ", " + parse::Format(max_level) +
                                   "].");
      }
    }
    if (p.random) {
      if (!has(levels) || !has(dwell)) {
        Fail(lines[key].where, std::string(key) + " = random needs '" + levels + " = lo hi' and '" +
                                   dwell + " = min max'.");
      }
      std::tie(p.level_lo, p.level_hi) = Pair(lines[levels], levels, min_level);
      if (p.level_hi > max_level) {
        Fail(lines[levels].where, "scenario key '" + std::string(levels) + "' reaches beyond " +
                                      parse::Format(max_level) + ".");
      }
      std::tie(p.dwell_min, p.dwell_max) = Pair(lines[dwell], dwell, 1e-9);
      // Draw holds every level of a run at once: bound how many there can be.
      if (s.duration / p.dwell_min > kMaxLevels) {
        Fail(lines[dwell].where,
             "scenario key '" + std::string(dwell) + "' = " + Quote(lines[dwell].value) +
                 ": dwells from " + parse::Format(p.dwell_min) + " s over the duration " +
                 parse::Format(s.duration) + " s make up to " +
                 parse::Format(std::floor(s.duration / p.dwell_min)) + " levels, more than the " +
                 std::to_string(static_cast<std::int64_t>(kMaxLevels)) +
                 " a random staircase may have; raise the shortest dwell.");
      }
    }
    return p;
  };
  if (s.separate) {
    s.pitch = profile("pitch", "pitch_levels", "dwell", -10.0, 10.0);
    s.shaft_speed = profile("shaft_speed", "shaft_speed_levels", "dwell", 0.0, 100.0);
    if (!has("initial_pitch") || !has("initial_shaft_speed")) {
      Fail(name,
           "mode = separate needs 'initial_pitch' and 'initial_shaft_speed' (the steady "
           "state the plant starts in).");
    }
    s.initial_pitch = Number(lines["initial_pitch"], "initial_pitch", -10.0, 10.0);
    s.initial_shaft_speed =
        Number(lines["initial_shaft_speed"], "initial_shaft_speed", 1e-6, 100.0);
  } else {
    s.lever = profile("lever", "lever_levels", "lever_dwell", 0.0, 1.0);
    if (!has("initial_lever")) {
      Fail(name,
           "mode = combinator needs 'initial_lever' (the lever whose steady state the plant "
           "starts in).");
    }
    s.initial_lever = Number(lines["initial_lever"], "initial_lever", 0.0, 1.0);
  }
  // Levels and dwells belong to random staircases: anywhere else they are a mistake.
  const auto stray = [&](const char* key, bool used, const char* owner) {
    if (has(key) && !used) {
      Fail(lines[key].where, "scenario key '" + std::string(key) + "' is read only with " + owner +
                                 " = random, which this scenario does not set.");
    }
  };
  if (s.separate) {
    stray("pitch_levels", s.pitch.random, "pitch");
    stray("shaft_speed_levels", s.shaft_speed.random, "shaft_speed");
    stray("dwell", s.pitch.random || s.shaft_speed.random, "pitch or shaft_speed");
  } else {
    stray("lever_levels", s.lever.random, "lever");
    stray("lever_dwell", s.lever.random, "lever");
  }
  for (const auto& line : faults) s.faults.push_back(Fault(line, s.duration));
  for (const auto& line : drifts) s.drifts.push_back(Drift(line, s.duration));
  if (has("faults_per_run")) {
    const Line& line = lines["faults_per_run"];
    const auto n = parse::Int(line.value);
    if (s.faults.empty()) {
      Fail(line.where, "scenario key 'faults_per_run' = " + Quote(line.value) +
                           " draws from the scenario's fault = lines, and it has none.");
    }
    if (!n || *n < 1 || static_cast<std::size_t>(*n) > s.faults.size()) {
      Fail(line.where, "scenario key 'faults_per_run' = " + Quote(line.value) +
                           " is not an integer in [1, " + std::to_string(s.faults.size()) +
                           "] (the scenario has " + std::to_string(s.faults.size()) +
                           " fault = lines).");
    }
    s.faults_per_run = static_cast<std::size_t>(*n);
  }
  return s;
}

std::vector<DriftSpec> Scenario::DriftsOfRun(std::uint64_t run_seed) const {
  std::uint64_t draw_seed = RunSeed(seed, run_seed) ^ 0x632be59bd9b4e019ULL;
  std::mt19937_64 rng(SplitMix(draw_seed));
  std::vector<DriftSpec> drawn = drifts;
  for (DriftSpec& d : drawn) {
    Draw(rng, d.start_range, d.start);
    Draw(rng, d.duration_range, d.duration);
    Draw(rng, d.change_range, d.change);
  }
  return drawn;
}

std::vector<FaultSpec> Scenario::FaultsOfRun(std::uint64_t run_seed) const {
  const bool draws_values = std::any_of(faults.begin(), faults.end(), [](const FaultSpec& f) {
    return f.start_range || f.duration_range || f.size_range || f.random_sign;
  });
  const bool draws_lines = faults_per_run && *faults_per_run < faults.size();
  if (!draws_values && !draws_lines) return faults;
  // Its own generator: the noise streams and the staircases take theirs from the same run seed
  // with other constants, so none of them moves another's numbers.
  std::uint64_t draw_seed = RunSeed(seed, run_seed) ^ 0x2545f4914f6cdd1dULL;
  std::mt19937_64 rng(SplitMix(draw_seed));
  std::vector<FaultSpec> drawn = faults;
  for (FaultSpec& f : drawn) {
    Draw(rng, f.start_range, f.start);
    Draw(rng, f.duration_range, f.duration);
    Draw(rng, f.size_range, f.size);
    if (f.random_sign && (rng() >> 63) != 0) f.size = -f.size;
    f.random_sign = false;
  }
  if (!draws_lines) return drawn;
  // The first faults_per_run places of a partial Fisher-Yates shuffle: every subset of that
  // size alike; then back into the order of the lines.
  std::vector<std::size_t> order(drawn.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  for (std::size_t i = 0; i < *faults_per_run; ++i) {
    std::swap(order[i], order[i + Below(rng, order.size() - i)]);
  }
  order.resize(*faults_per_run);
  std::sort(order.begin(), order.end());
  std::vector<FaultSpec> chosen;
  chosen.reserve(order.size());
  for (const std::size_t i : order) chosen.push_back(std::move(drawn[i]));
  return chosen;
}

}  // namespace fdi::ship
