// three_tank: the Amira DTS200 three-tank system of docs/three-tank.md as a plant.
//
// The levels of three tanks in series (tank_model.hpp) integrated with fixed-step RK4,
// `substeps` steps per controller period; two PI loops hold h1 and h2 with the pumps every
// `controller_period`, with zero-order hold; the level sensors add seeded white noise, the pumps
// a delivery noise held for `pump_hold` seconds; the leaks, clogs, pump losses and sensor faults
// of the scenario, their ranges and `faults_per_run` drawn at each Start. See README.md here for
// the equations and every parameter.

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "fdi/io.hpp"
#include "fdi/plugin.hpp"
#include "fdi/random.hpp"
#include "fdi/scenario.hpp"
#include "tank_model.hpp"

namespace fdi::plugins {

namespace {

namespace tt = three_tank;

bool NonNegativeTime(const std::string& v) {
  const auto t = parse::Double(v);
  return t && *t >= 0.0 && std::isfinite(*t);
}

// The faults of the plant: leaks (effective area, m^2), clogs and pump losses (fraction lost),
// level-sensor faults (bias, m; or a reading stuck at its value at the onset). Each may rise to
// its size over `rise` seconds (0: a step).
const scenario::Syntax& Syntax() {
  static const scenario::Syntax syntax = [] {
    const scenario::FaultOption rise{"rise", "0", "SECONDS", NonNegativeTime,
                                     "rise must be a time >= 0 (0: a step)"};
    const scenario::FaultOption kind{
        "kind", "bias", "bias|stuck",
        [](const std::string& v) { return v == "bias" || v == "stuck"; },
        "kind must be bias or stuck"};
    scenario::Syntax s;
    s.keys = {"h1", "h2", "h1_levels", "h2_levels", "dwell", "initial_h1", "initial_h2"};
    s.faults = {{"leak1", 5e-6, {rise}},         {"leak2", 5e-6, {rise}},
                {"leak3", 5e-6, {rise}},         {"clog13", 0.3, {rise}},
                {"clog32", 0.3, {rise}},         {"clog20", 0.2, {rise}},
                {"pump1", 0.2, {rise}},          {"pump2", 0.2, {rise}},
                {"sensor1", 0.01, {kind, rise}}, {"sensor2", 0.01, {kind, rise}},
                {"sensor3", 0.01, {kind, rise}}};
    return s;
  }();
  return syntax;
}

// The file of a three-tank scenario: the common part and the set-points of the two loops.
struct Scenario {
  scenario::Common common;
  std::optional<double> initial_h1, initial_h2;  // unset: the operating point
  scenario::Profile h1, h2;
};

Scenario ParseScenario(std::string_view text, const std::string& name) {
  const scenario::Reader r(text, name, Syntax());
  Scenario s;
  s.common = r.common();
  s.h1 = r.Staircase("h1", "h1_levels", "dwell", 0.0, 100.0);
  s.h2 = r.Staircase("h2", "h2_levels", "dwell", 0.0, 100.0);
  if (r.Has("initial_h1")) s.initial_h1 = r.Number("initial_h1", 0.0, 100.0, 0.0);
  if (r.Has("initial_h2")) s.initial_h2 = r.Number("initial_h2", 0.0, 100.0, 0.0);
  r.Stray("h1_levels", s.h1.random, "h1");
  r.Stray("h2_levels", s.h2.random, "h2");
  r.Stray("dwell", s.h1.random || s.h2.random, "h1 or h2");
  return s;
}

}  // namespace

class ThreeTank final : public Plant {
 public:
  static constexpr double kMaxLeak = 1e-3;  // m^2, the effective area of the largest leak

  static void DeclareParams(ParamSchema& s) {
    s.Required("scenario", ParamType::kPath, "",
               "Scenario file (duration, sample_period, seed, set-points, faults)");
    s.Add("noise", true, "", "Sensor and pump noise on (off: noise-free, for regression tests)");
    s.Add("substeps", 1, "",
          "RK4 steps per controller period (1 meets 1.2e-6 m of a 100 times finer step)")
        .Min(1)
        .Max(10000);
    const tt::Parameters d;
    s.Add("area", d.area, "m^2", "Cross-section A of each tank [F]").Min(1e-9);
    s.Add("pipe_area", d.pipe_area, "m^2", "Cross-section Sn of the pipes and the outlet [F]")
        .Min(1e-12);
    s.Add("az13", d.az13, "1", "Outflow coefficient of the pipe T1-T3 [F]").Min(0).Max(1);
    s.Add("az32", d.az32, "1", "Outflow coefficient of the pipe T3-T2 [F]").Min(0).Max(1);
    s.Add("az20", d.az20, "1", "Outflow coefficient of the outlet of T2 [F]").Min(0).Max(1);
    s.Add("gravity", d.gravity, "m/s^2", "Gravity g [F]").Min(1e-6);
    s.Add("h_max", d.h_max, "m", "Height of the tanks: a fuller tank spills over [F]").Min(1e-6);
    s.Add("q_max", d.q_max, "m^3/s", "Largest flow of each pump [F]").Min(1e-12);
    s.Add("linear_zone", d.linear_zone, "m",
          "Level difference below which a flow is linear in it [P]")
        .Min(1e-12);
    s.Add("h1_set", d.h1_set, "m", "Operating point of T1, where loop 1's feed-forward holds [P]")
        .Min(0);
    s.Add("h2_set", d.h2_set, "m", "Operating point of T2 [P]").Min(0);
    s.Add("k_p", d.k_p, "m^2/s", "Proportional gain of both level loops [P]").Min(0);
    s.Add("t_i", d.t_i, "s", "Integral time of both level loops [P]").Min(1e-9);
    s.Add("controller_period", d.controller_period, "s", "Controller and sensor tick [P]")
        .Min(1e-6);
    s.Add("sigma_level", 1e-3, "m", "White noise on each level measurement [P]").Min(0);
    s.Add("sigma_pump", 2e-7, "m^3/s", "Delivery noise of each pump [P]").Min(0);
    s.Add("pump_hold", 15.0, "s", "How long a pump's delivery noise holds its value [P]").Min(1e-9);
  }

  explicit ThreeTank(const Params& params)
      : Plant(params),
        p_(ReadParameters(params)),
        model_(MakeModel(p_, static_cast<int>(params.GetInt("substeps")))),
        noise_(params.GetBool("noise")),
        substeps_(static_cast<int>(params.GetInt("substeps"))),
        sigma_level_(params.GetDouble("sigma_level")),
        sigma_pump_(params.GetDouble("sigma_pump")) {
    const auto file = params.GetPath("scenario");
    scenario_ = ParseScenario(ReadTextFile(file, scenario::kMaxScenarioBytes), file.string());
    const scenario::Common& c = scenario_.common;
    ticks_ = c.TicksPerSample(p_.controller_period);
    hold_ticks_ = std::max<std::int64_t>(
        1, std::llround(params.GetDouble("pump_hold") / p_.controller_period));
    samples_ = c.samples();
    CheckLevels(file.string());
    for (const scenario::FaultSpec& f : c.faults) CheckSize(f);

    const double level_noise = noise_ ? sigma_level_ : 0.0;
    DeclareOutput("h1_m", ChannelKind::kMeasured, level_noise);
    DeclareOutput("h2_m", ChannelKind::kMeasured, level_noise);
    DeclareOutput("h3_m", ChannelKind::kMeasured, level_noise);
    DeclareOutput("q1", ChannelKind::kMeasured, 0.0);
    DeclareOutput("q2", ChannelKind::kMeasured, 0.0);
    DeclareOutput("h1_ref", ChannelKind::kReference);
    DeclareOutput("h2_ref", ChannelKind::kReference);
    for (const char* name :
         {"h1", "h2", "h3", "q1_delivered", "q2_delivered", "q13", "q32", "q20", "q_leak"}) {
      DeclareOutput(name, ChannelKind::kTruth);
    }
    // One flag per fault name of the file, whether or not a run draws it: the channels are the
    // same for every seed.
    fault_names_ = c.FaultNames();
    for (const std::string& name : fault_names_) {
      DeclareOutput(std::string(kFaultFlagPrefix) + name, ChannelKind::kFaultFlag);
    }
    faults_.reserve(c.faults.size());
  }

 private:
  enum class Kind { kLeak, kClog, kPump, kBias, kStuck };
  // A fault of a run (its ranges drawn) as the hot path reads it.
  struct Fault {
    Kind kind;
    int where;         // the tank (0, 1, 2 for T1, T2, T3), or the pipe (0: 13, 1: 32, 2: 20)
    std::size_t flag;  // index of its fault_<name> channel
    double start, end, size, rise;
  };

  static tt::Parameters ReadParameters(const Params& p) {
    tt::Parameters d;
    d.area = p.GetDouble("area");
    d.pipe_area = p.GetDouble("pipe_area");
    d.az13 = p.GetDouble("az13");
    d.az32 = p.GetDouble("az32");
    d.az20 = p.GetDouble("az20");
    d.gravity = p.GetDouble("gravity");
    d.h_max = p.GetDouble("h_max");
    d.q_max = p.GetDouble("q_max");
    d.linear_zone = p.GetDouble("linear_zone");
    d.h1_set = p.GetDouble("h1_set");
    d.h2_set = p.GetDouble("h2_set");
    d.k_p = p.GetDouble("k_p");
    d.t_i = p.GetDouble("t_i");
    d.controller_period = p.GetDouble("controller_period");
    return d;
  }

  tt::Model MakeModel(const tt::Parameters& p, int substeps) const {
    if (p.h1_set > p.h_max || p.h2_set > p.h_max) {
      throw ConfigError(who() + ": the operating point h1_set = " + parse::Format(p.h1_set) +
                        " m, h2_set = " + parse::Format(p.h2_set) +
                        " m is not within the tanks (h_max = " + parse::Format(p.h_max) + " m).");
    }
    try {
      return tt::Model(p, substeps);
    } catch (const std::invalid_argument& e) {
      throw ConfigError(who() + ": " + e.what() + ".");
    }
  }

  // The set-points and initial levels of the file within the tanks, and an initial state the
  // pumps can hold.
  void CheckLevels(const std::string& file) const {
    const auto within = [&](double level, const std::string& what) {
      if (level > p_.h_max) {
        throw ConfigError(file + ": " + what + " " + parse::Format(level) +
                          " m is above the tanks' height h_max = " + parse::Format(p_.h_max) +
                          " m.");
      }
    };
    for (const auto* profile : {&scenario_.h1, &scenario_.h2}) {
      const std::string name = profile == &scenario_.h1 ? "h1" : "h2";
      for (const auto& step : profile->steps) within(step.value, "the " + name + " set-point");
      if (profile->random) within(profile->level_hi, name + "_levels");
    }
    const double h1 = scenario_.initial_h1.value_or(p_.h1_set);
    const double h2 = scenario_.initial_h2.value_or(p_.h2_set);
    within(h1, "initial_h1");
    within(h2, "initial_h2");
    if (!model_.EquilibriumAt(h1, h2).reachable) {
      throw ConfigError(
          file + ": the pumps cannot hold the initial levels h1 = " + parse::Format(h1) +
          " m, h2 = " + parse::Format(h2) + " m (the flows they need are outside [0, q_max]).");
    }
  }

  // A fault line's size (every value its range and sign can draw) within what the fault takes.
  static void CheckSize(const scenario::FaultSpec& f) {
    const bool sensor = f.name.starts_with("sensor");
    if (sensor) return;  // a bias of either sign; a stuck sensor has no size
    const double lo = f.size_range ? f.size_range->lo : f.size;
    const double hi = f.size_range ? f.size_range->hi : f.size;
    const bool leak = f.name.starts_with("leak");
    const double top = leak ? kMaxLeak : 1.0;
    if (f.random_sign || lo < 0.0 || hi > top) {
      throw ConfigError(f.origin + ": fault " + f.name + " takes a size in [0, " +
                        parse::Format(top) +
                        (leak ? "] (the leak's effective area, m^2)" : "] (the fraction lost)") +
                        (f.random_sign ? ", not sign=random." : "."));
    }
  }

  // The value of a tank or pipe `where` (0, 1, 2) among three.
  static double& Of(int where, double& a, double& b, double& c) {
    return where == 0 ? a : where == 1 ? b : c;
  }

  Fault Compile(const scenario::FaultSpec& f) const {
    const auto flag = static_cast<std::size_t>(
        std::find(fault_names_.begin(), fault_names_.end(), f.name) - fault_names_.begin());
    const char last = f.name.back();
    Kind kind = Kind::kLeak;
    int where = last - '1';
    if (f.name.starts_with("clog")) {
      kind = Kind::kClog;
      where = f.name == "clog13" ? 0 : f.name == "clog32" ? 1 : 2;
    } else if (f.name.starts_with("pump")) {
      kind = Kind::kPump;
    } else if (f.name.starts_with("sensor")) {
      kind = f.Option("kind") == "stuck" ? Kind::kStuck : Kind::kBias;
    }
    return {kind, where, flag, f.start, f.end(), f.size, *parse::Double(f.Option("rise"))};
  }

  void DoStart(std::uint64_t seed) override {
    const scenario::Common& c = scenario_.common;
    const std::uint64_t base = RunSeed(c.seed, seed);
    for (std::size_t i = 0; i < std::size(streams_); ++i)
      streams_[i].Seed(base + 1000003 * (i + 1));
    std::mt19937_64 profile_rng = StreamOf(base, 0x5bd1e995ULL);
    faults_.clear();
    for (const scenario::FaultSpec& f : c.FaultsOfRun(seed)) faults_.push_back(Compile(f));
    const double h1 = scenario_.initial_h1.value_or(p_.h1_set);
    const double h2 = scenario_.initial_h2.value_or(p_.h2_set);
    // The first set-points are the initial levels; h1's staircase is drawn before h2's.
    auto h1_steps = scenario_.h1.Draw(profile_rng, c.duration);
    auto h2_steps = scenario_.h2.Draw(profile_rng, c.duration);
    set_points_ = scenario::Schedule({h1, h2}, {h1_steps, h2_steps});
    // At rest at the initial levels, the integrators holding the commands that keep them there.
    const tt::Equilibrium e = model_.EquilibriumAt(h1, h2);
    x_ = tt::State{e.h};
    if (p_.k_p > 0.0) {
      x_.integral1 = (e.q.q1 - model_.feedforward().q1) * p_.t_i / p_.k_p;
      x_.integral2 = (e.q.q2 - model_.feedforward().q2) * p_.t_i / p_.k_p;
    }
    command_ = e.q;
    pump_noise_ = {0.0, 0.0};
    stuck_[0] = stuck_[1] = stuck_[2] = NAN;
    tick_ = 0;
    k_ = 0;
  }

  // One controller tick at time t: the faults now, the measured levels, the loops; their
  // commands and the faults are held until the next tick.
  void Tick(double t) {
    f_ = tt::Faults{};
    bool stuck[3] = {false, false, false};
    for (const Fault& fault : faults_) {
      if (t < fault.start || t >= fault.end) continue;
      const double size =
          fault.size * (fault.rise > 0.0 ? std::min(1.0, (t - fault.start) / fault.rise) : 1.0);
      switch (fault.kind) {
        case Kind::kLeak: Of(fault.where, f_.leak1, f_.leak2, f_.leak3) += size; break;
        case Kind::kClog: {
          double& rho = Of(fault.where, f_.clog13, f_.clog32, f_.clog20);
          rho = 1.0 - (1.0 - rho) * (1.0 - size);  // two clogs of one pipe leave their product
          break;
        }
        case Kind::kPump: {
          double& gamma = Of(fault.where, f_.pump_loss1, f_.pump_loss2, f_.pump_loss2);
          gamma = 1.0 - (1.0 - gamma) * (1.0 - size);
          break;
        }
        case Kind::kBias: Of(fault.where, f_.bias1, f_.bias2, f_.bias3) += size; break;
        case Kind::kStuck: stuck[fault.where] = true; break;
      }
    }
    tt::Levels y = tt::Model::Sense(x_.h, f_);
    if (noise_ && sigma_level_ > 0.0) {
      y.h1 += sigma_level_ * streams_[0]();
      y.h2 += sigma_level_ * streams_[1]();
      y.h3 += sigma_level_ * streams_[2]();
    }
    // A stuck sensor repeats what it read at the first tick of its fault.
    double* reading[3] = {&y.h1, &y.h2, &y.h3};
    for (int i = 0; i < 3; ++i) {
      if (!stuck[i]) {
        stuck_[i] = NAN;
      } else if (std::isnan(stuck_[i])) {
        stuck_[i] = *reading[i];
      } else {
        *reading[i] = stuck_[i];
      }
    }
    y_ = y;
    const std::span<const double> r = set_points_.At(t);
    h_ref_ = {r[0], r[1]};
    command_ = model_.Control(x_, y_, h_ref_);
    if (noise_ && sigma_pump_ > 0.0 && tick_ % hold_ticks_ == 0) {
      pump_noise_ = {sigma_pump_ * streams_[3](), sigma_pump_ * streams_[4]()};
    }
    ++tick_;
    drive_ = {command_.q1 + pump_noise_.q1, command_.q2 + pump_noise_.q2};
  }

  bool DoStep(std::span<double> out) override {
    if (k_ >= samples_) return false;
    const double t0 = static_cast<double>(k_) * scenario_.common.sample_period;
    Tick(t0);
    const tt::Flows w = model_.FlowsAt(x_.h, drive_, f_);
    std::size_t i = 0;
    out[i++] = y_.h1;
    out[i++] = y_.h2;
    out[i++] = y_.h3;
    out[i++] = command_.q1;
    out[i++] = command_.q2;
    out[i++] = h_ref_.h1;
    out[i++] = h_ref_.h2;
    out[i++] = x_.h.h1;
    out[i++] = x_.h.h2;
    out[i++] = x_.h.h3;
    out[i++] = w.pump1;
    out[i++] = w.pump2;
    out[i++] = w.q13;
    out[i++] = w.q32;
    out[i++] = w.q20;
    out[i++] = w.leak1 + w.leak2 + w.leak3;
    const std::size_t flags = i;
    for (std::size_t c = 0; c < fault_names_.size(); ++c) out[i++] = 0.0;
    for (const Fault& fault : faults_) {
      if (t0 >= fault.start && t0 < fault.end) out[flags + fault.flag] = 1.0;
    }
    for (int tick = 0; tick < ticks_; ++tick) {
      if (tick > 0) Tick(t0 + tick * p_.controller_period);
      for (int s = 0; s < substeps_; ++s) model_.Step(x_.h, drive_, f_);
    }
    ++k_;
    return true;
  }

  double DoSamplePeriod() const override { return scenario_.common.sample_period; }
  std::int64_t DoExpectedSamples() const override { return samples_; }

  tt::Parameters p_;
  tt::Model model_;
  bool noise_;
  int substeps_;
  double sigma_level_, sigma_pump_;
  Scenario scenario_;
  int ticks_ = 1;
  std::int64_t hold_ticks_ = 1;
  std::int64_t samples_ = 0;
  std::vector<std::string> fault_names_;
  std::vector<Fault> faults_;
  // run state
  NormalStream streams_[5];  // the levels h1, h2, h3; the pumps 1, 2
  scenario::Schedule set_points_;
  tt::State x_;
  tt::Faults f_;
  tt::Levels y_;
  tt::SetPoints h_ref_;
  tt::Pumps command_, pump_noise_, drive_;
  double stuck_[3] = {NAN, NAN, NAN};
  std::int64_t tick_ = 0;
  std::int64_t k_ = 0;
};

}  // namespace fdi::plugins

FDI_PLUGIN(fdi::plugins::ThreeTank, "1.0.0",
           "Three-tank system (Amira DTS200): three tanks in series, two PI level loops, leaks, "
           "clogs, pump losses and level-sensor faults")
