#include "fdi/scenario.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <sstream>

#include "fdi/error.hpp"
#include "fdi/params.hpp"
#include "fdi/random.hpp"
#include "fdi/text.hpp"

namespace fdi::scenario {

namespace {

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
  if (range) value = UniformIn(rng, range->lo, range->hi);
  range.reset();
}

// The purposes of a run's generators (see StreamOf): the fault and drift draws here; a plant's
// noise and staircases use constants of their own.
constexpr std::uint64_t kFaultDraws = 0x2545f4914f6cdd1dULL;
constexpr std::uint64_t kDriftDraws = 0x632be59bd9b4e019ULL;

[[noreturn]] void Fail(const std::string& where, const std::string& what) {
  throw ConfigError(where + ": " + what);
}

std::pair<double, double> Pair(const std::string& value, const std::string& where,
                               const std::string& key, double min) {
  const auto words = parse::Words(value);
  const auto a = words.size() == 2 ? parse::Double(words[0]) : std::nullopt;
  const auto b = words.size() == 2 ? parse::Double(words[1]) : std::nullopt;
  if (!a || !b || *a > *b || *a < min) {
    Fail(where, "scenario key '" + key + "' = " + Quote(value) +
                    " is not two numbers 'lo hi' with " + parse::Format(min) + " <= lo <= hi.");
  }
  return {*a, *b};
}

Profile Steps(const std::string& value, const std::string& where, const std::string& key) {
  Profile p;
  p.given = true;
  if (parse::Trim(value) == "random") {
    p.random = true;
    return p;
  }
  if (parse::Trim(value).ends_with(',')) {
    Fail(where, "scenario key '" + key + "' = " + Quote(value) +
                    " ends in ','; write the steps 'time:value' separated by commas.");
  }
  std::stringstream items(value);
  std::string item;
  double last = -1.0;
  while (std::getline(items, item, ',')) {
    const std::string text = parse::Trim(item);
    const auto colon = text.find(':');
    const auto t = colon == std::string::npos ? std::nullopt : parse::Double(text.substr(0, colon));
    const auto v =
        colon == std::string::npos ? std::nullopt : parse::Double(text.substr(colon + 1));
    if (!t || !v) {
      Fail(where, "scenario key '" + key + "': " + Quote(text) +
                      " is not a step 'time:value' (write " + key + " = 600:0.9, 1500:0.6, or " +
                      key + " = random).");
    }
    if (*t < 0.0 || *t <= last) {
      Fail(where, "scenario key '" + key + "': step times must increase from 0 on; " + Quote(text) +
                      " does not.");
    }
    last = *t;
    p.steps.push_back({*t, *v});
  }
  if (p.steps.empty()) Fail(where, "scenario key '" + key + "' is empty.");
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
FaultSpec Fault(const std::string& value, const std::string& where, double duration,
                const std::vector<FaultKind>& kinds) {
  const auto words = parse::Words(value);
  FaultSpec f;
  f.origin = where;
  const auto usage = [&](const std::string& why) {
    Fail(where, "fault = " + Quote(value) + ": " + why +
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
  const auto kind = std::find_if(kinds.begin(), kinds.end(),
                                 [&](const FaultKind& k) { return k.name == f.name; });
  if (kind == kinds.end()) {
    std::string names;
    for (const auto& k : kinds) names += " " + k.name;
    usage("unknown fault " + Quote(f.name) + "; the faults are:" + names);
  }
  f.size = kind->size;
  for (const FaultOption& option : kind->options) f.options[option.key] = option.fallback;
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
    const std::string option_value = words[i].substr(eq + 1);
    if (std::find(keys.begin(), keys.end(), key) != keys.end()) {
      usage("'" + key + "' is given twice");
    }
    keys.push_back(key);
    const auto option = std::find_if(kind->options.begin(), kind->options.end(),
                                     [&](const FaultOption& o) { return o.key == key; });
    if (option != kind->options.end()) {
      if (!option->valid(option_value)) usage(option->rule);
      f.options[key] = option_value;
    } else if (key == "sign") {
      if (option_value != "random") usage("sign must be random (the size's sign drawn per run)");
      f.random_sign = true;
    } else {
      std::string takes;
      for (const FaultOption& o : kind->options) takes += o.key + "=" + o.usage + " and ";
      usage("fault " + f.name + " takes no key " + Quote(key) + " (it takes " + takes +
            "sign=random)");
    }
  }
  return f;
}

// One `drift =` line of a scenario lasting `duration` seconds.
DriftSpec Drift(const std::string& value, const std::string& where, double duration,
                const std::vector<std::pair<std::string, std::string>>& parameters) {
  const auto words = parse::Words(value);
  DriftSpec d;
  d.origin = where;
  const std::string example = parameters.front().first;
  const auto usage = [&](const std::string& why) {
    Fail(where, "drift = " + Quote(value) + ": " + why +
                    " (write drift = PARAMETER START DURATION CHANGE, CHANGE relative: drift = " +
                    example + " 0 36000 0.25 is " + example +
                    " up 25 % over 10 h; START, DURATION and CHANGE may be ranges lo..hi, drawn "
                    "per run).");
  };
  // Every value of a range obeys the rule: `valid` checks both ends.
  const auto field = [&](const char* label, const std::string& word, const std::string& what,
                         const auto& valid) {
    return RangeField(label, word, what, valid, true, usage);
  };
  if (words.size() != 4) usage(words.size() < 4 ? "too few fields" : "too many fields");
  d.parameter = words[0];
  if (std::none_of(parameters.begin(), parameters.end(),
                   [&](const auto& k) { return k.first == d.parameter; })) {
    std::string names;
    for (const auto& k : parameters) names += " " + k.first;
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

std::vector<Profile::Step> Profile::Draw(std::mt19937_64& rng, double duration) const {
  if (!random) return steps;
  std::vector<Step> drawn;
  for (double t = UniformIn(rng, dwell_min, dwell_max); t < duration;
       t += UniformIn(rng, dwell_min, dwell_max)) {
    drawn.push_back({t, UniformIn(rng, level_lo, level_hi)});
  }
  return drawn;
}

Schedule::Schedule(const std::vector<double>& initial,
                   const std::vector<std::vector<Profile::Step>>& steps)
    : signals_(initial.size()), values_(initial) {
  if (steps.size() != initial.size()) throw Error("a schedule needs a step list per signal.");
  std::vector<std::size_t> next(signals_, 0);
  std::vector<double> now = initial;
  for (;;) {
    double t = HUGE_VAL;
    for (std::size_t i = 0; i < signals_; ++i) {
      if (next[i] < steps[i].size()) t = std::min(t, steps[i][next[i]].t);
    }
    if (t == HUGE_VAL) break;
    for (std::size_t i = 0; i < signals_; ++i) {
      while (next[i] < steps[i].size() && steps[i][next[i]].t == t)
        now[i] = steps[i][next[i]++].value;
    }
    times_.push_back(t);
    values_.insert(values_.end(), now.begin(), now.end());
  }
  next_t_ = times_.empty() ? HUGE_VAL : times_.front();
}

void Schedule::Advance(double t) {
  while (now_ < times_.size() && times_[now_] <= t + 1e-9) ++now_;
  next_t_ = now_ < times_.size() ? times_[now_] : HUGE_VAL;
}

const std::string& FaultSpec::Option(const std::string& key) const {
  const auto it = options.find(key);
  if (it == options.end()) throw Error("fault " + name + " has no option '" + key + "'.");
  return it->second;
}

Reader::Reader(std::string_view text, const std::string& name, const Syntax& syntax) {
  std::vector<std::string> known = {"duration", "sample_period", "seed", "fault", "faults_per_run"};
  if (!syntax.drift_parameters.empty()) known.push_back("drift");
  known.insert(known.end(), syntax.keys.begin(), syntax.keys.end());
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
      scenario::Fail(where, "the line is longer than " + ByteSize(kMaxScenarioLineBytes) +
                                ", the longest line a scenario may have.");
    }
    if (const std::string problem = LineProblem(raw); !problem.empty()) {
      scenario::Fail(where, "the line " + problem + ".");
    }
    const std::string line = parse::Trim(std::string_view(raw).substr(0, raw.find('#')));
    if (line.empty()) continue;
    if (line.front() == '[') {
      const std::string section = parse::Trim(std::string_view(line).substr(1, line.size() - 2));
      if (line.back() != ']') scenario::Fail(where, Quote(line) + " is missing its ']'.");
      in_other_section = section != "scenario";
      continue;
    }
    if (in_other_section) continue;  // a chain config may hold the scenario in [scenario]
    const auto eq = line.find('=');
    if (eq == std::string::npos) {
      scenario::Fail(where, Quote(line) + " is not a 'key = value' line.");
    }
    const std::string key = parse::Trim(std::string_view(line).substr(0, eq));
    Line entry{parse::Trim(std::string_view(line).substr(eq + 1)), where};
    if (std::find(known.begin(), known.end(), key) == known.end()) {
      std::string best;
      std::size_t distance = 99;
      for (const std::string& k : known) {
        const std::size_t d = parse::EditDistance(key, k);
        if (d < distance) {
          distance = d;
          best = k;
        }
      }
      scenario::Fail(where, "unknown scenario key " + Quote(key) +
                                (distance * 3 <= std::max(key.size(), best.size()) + 1
                                     ? "; did you mean '" + best + "'?"
                                     : "."));
    }
    if (key == "fault" || key == "drift") {
      std::vector<Line>& list = key == "fault" ? faults : drifts;
      if (list.size() == kMaxFaultLines) {
        scenario::Fail(where, "a " + key + " = line beyond the " + std::to_string(kMaxFaultLines) +
                                  " a scenario may have.");
      }
      list.push_back(entry);
      continue;
    }
    if (lines_.contains(key)) {
      scenario::Fail(
          where, "scenario key '" + key + "' is set twice (first at " + lines_[key].where + ").");
    }
    lines_[key] = entry;
  }

  Common& s = common_;
  s.name = name;
  if (!Has("duration")) scenario::Fail(name, "the scenario needs 'duration = SECONDS'.");
  s.duration = Number("duration", 1e-9, 1e12, 0.0);
  s.sample_period = Number("sample_period", 1e-9, 1e6, 1.0);
  // A run has round(duration / sample_period) samples: at least one, and a count that fits.
  const double samples = s.duration / s.sample_period;
  if (samples < 1.0 || samples > kMaxSamples) {
    Fail("duration", "scenario key 'duration' = " + Quote(Value("duration")) + " makes " +
                         parse::Format(samples) + " samples of sample_period " +
                         parse::Format(s.sample_period) + " s; a run has from 1 to " +
                         parse::Format(kMaxSamples) + " samples.");
  }
  if (Has("seed")) {
    const auto seed = parse::Int(Value("seed"));
    if (!seed || *seed < 0) {
      Fail("seed", "scenario key 'seed' = " + Quote(Value("seed")) + " is not an integer >= 0.");
    }
    s.seed = static_cast<std::uint64_t>(*seed);
  }
  for (const Line& line : faults) {
    s.faults.push_back(Fault(line.value, line.where, s.duration, syntax.faults));
  }
  for (const Line& line : drifts) {
    s.drifts.push_back(Drift(line.value, line.where, s.duration, syntax.drift_parameters));
  }
  if (Has("faults_per_run")) {
    const std::string& value = Value("faults_per_run");
    const auto n = parse::Int(value);
    if (s.faults.empty()) {
      Fail("faults_per_run", "scenario key 'faults_per_run' = " + Quote(value) +
                                 " draws from the scenario's fault = lines, and it has none.");
    }
    if (!n || *n < 1 || static_cast<std::size_t>(*n) > s.faults.size()) {
      Fail("faults_per_run", "scenario key 'faults_per_run' = " + Quote(value) +
                                 " is not an integer in [1, " + std::to_string(s.faults.size()) +
                                 "] (the scenario has " + std::to_string(s.faults.size()) +
                                 " fault = lines).");
    }
    s.faults_per_run = static_cast<std::size_t>(*n);
  }
}

const Reader::Line& Reader::At(const std::string& key) const {
  const auto it = lines_.find(key);
  if (it == lines_.end()) throw Error("scenario key '" + key + "' is not set.");
  return it->second;
}

const std::string& Reader::Value(const std::string& key) const {
  return At(key).value;
}

void Reader::Fail(const std::string& key, const std::string& what) const {
  const auto it = lines_.find(key);
  scenario::Fail(it == lines_.end() ? common_.name : it->second.where, what);
}

double Reader::Number(const std::string& key, double min, double max, double fallback) const {
  if (!Has(key)) return fallback;
  const std::string& value = Value(key);
  const auto v = parse::Double(value);
  if (!v || *v < min || *v > max) {
    Fail(key, "scenario key '" + key + "' = " + Quote(value) + " is not a number in [" +
                  parse::Format(min) + ", " + parse::Format(max) + "].");
  }
  return *v;
}

double Reader::Required(const std::string& key, double min, double max,
                        const std::string& why) const {
  if (!Has(key)) Fail(key, why);
  return Number(key, min, max, 0.0);
}

std::string Reader::Choice(const std::string& key, const std::vector<std::string>& values,
                           const std::string& fallback) const {
  if (!Has(key)) return fallback;
  const std::string& value = Value(key);
  if (std::find(values.begin(), values.end(), value) == values.end()) {
    std::string list;
    for (std::size_t i = 0; i < values.size(); ++i) {
      list += (i == 0 ? "" : i + 1 == values.size() ? " or " : ", ") + values[i];
    }
    Fail(key, "scenario key '" + key + "' = " + Quote(value) + " is not " + list + ".");
  }
  return value;
}

Profile Reader::Staircase(const std::string& key, const std::string& levels,
                          const std::string& dwell, double min, double max) const {
  Profile p;
  if (!Has(key)) return p;
  const Line& line = At(key);
  p = Steps(line.value, line.where, key);
  for (const auto& step : p.steps) {
    // A step at or after the end is never reached.
    if (step.t >= common_.duration) {
      Fail(key, "scenario key '" + key + "': the step at " + parse::Format(step.t) +
                    " s is at or after the end of the scenario (duration " +
                    parse::Format(common_.duration) + " s), so it is never reached.");
    }
    if (step.value < min || step.value > max) {
      Fail(key, "scenario key '" + key + "': value " + parse::Format(step.value) + " is outside [" +
                    parse::Format(min) + ", " + parse::Format(max) + "].");
    }
  }
  if (!p.random) return p;
  if (!Has(levels) || !Has(dwell)) {
    Fail(key, key + " = random needs '" + levels + " = lo hi' and '" + dwell + " = min max'.");
  }
  std::tie(p.level_lo, p.level_hi) = Pair(Value(levels), At(levels).where, levels, min);
  if (p.level_hi > max) {
    Fail(levels, "scenario key '" + levels + "' reaches beyond " + parse::Format(max) + ".");
  }
  std::tie(p.dwell_min, p.dwell_max) = Pair(Value(dwell), At(dwell).where, dwell, 1e-9);
  // Draw holds every level of a run at once: bound how many there can be.
  if (common_.duration / p.dwell_min > kMaxLevels) {
    Fail(dwell, "scenario key '" + dwell + "' = " + Quote(Value(dwell)) + ": dwells from " +
                    parse::Format(p.dwell_min) + " s over the duration " +
                    parse::Format(common_.duration) + " s make up to " +
                    parse::Format(std::floor(common_.duration / p.dwell_min)) +
                    " levels, more than the " +
                    std::to_string(static_cast<std::int64_t>(kMaxLevels)) +
                    " a random staircase may have; raise the shortest dwell.");
  }
  return p;
}

void Reader::Stray(const std::string& key, bool used, const std::string& owner) const {
  if (Has(key) && !used) {
    Fail(key, "scenario key '" + key + "' is read only with " + owner +
                  " = random, which this scenario does not set.");
  }
}

void Reader::Refuse(const std::vector<std::string>& keys, const std::string& why) const {
  for (const std::string& key : keys) {
    if (Has(key)) Fail(key, "scenario key '" + key + "' " + why);
  }
}

std::vector<DriftSpec> Common::DriftsOfRun(std::uint64_t run_seed) const {
  std::mt19937_64 rng = StreamOf(RunSeed(seed, run_seed), kDriftDraws);
  std::vector<DriftSpec> drawn = drifts;
  for (DriftSpec& d : drawn) {
    Draw(rng, d.start_range, d.start);
    Draw(rng, d.duration_range, d.duration);
    Draw(rng, d.change_range, d.change);
  }
  return drawn;
}

std::vector<FaultSpec> Common::FaultsOfRun(std::uint64_t run_seed) const {
  const bool draws_values = std::any_of(faults.begin(), faults.end(), [](const FaultSpec& f) {
    return f.start_range || f.duration_range || f.size_range || f.random_sign;
  });
  const bool draws_lines = faults_per_run && *faults_per_run < faults.size();
  if (!draws_values && !draws_lines) return faults;
  // Its own generator: the noise streams and the staircases take theirs from the same run seed
  // with other constants, so none of them moves another's numbers.
  std::mt19937_64 rng = StreamOf(RunSeed(seed, run_seed), kFaultDraws);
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

int Common::TicksPerSample(double controller_period) const {
  constexpr double kMaxTicks = 1e6;
  const double ticks = sample_period / controller_period;
  if (ticks > kMaxTicks) {
    throw ConfigError(name + ": sample_period " + parse::Format(sample_period) + " s is " +
                      parse::Format(ticks) + " controller periods of " +
                      parse::Format(controller_period) + " s, more than the " +
                      std::to_string(static_cast<std::int64_t>(kMaxTicks)) + " a sample may have.");
  }
  const int whole = static_cast<int>(std::lround(ticks));
  if (whole < 1 || std::abs(whole * controller_period - sample_period) > 1e-9 * sample_period) {
    throw ConfigError(name + ": sample_period " + parse::Format(sample_period) +
                      " s is not a multiple of the controller period " +
                      parse::Format(controller_period) + " s.");
  }
  return whole;
}

std::vector<std::string> Common::FaultNames() const {
  std::vector<std::string> names;
  for (const FaultSpec& f : faults) {
    if (std::find(names.begin(), names.end(), f.name) == names.end()) names.push_back(f.name);
  }
  return names;
}

}  // namespace fdi::scenario
