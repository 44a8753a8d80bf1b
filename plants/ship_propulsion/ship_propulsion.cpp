// ship_propulsion: the closed-loop ship propulsion benchmark of docs/ship-benchmark.md as a plant.
//
// Continuous plant (pitch servo, diesel engine, shaft, propeller, hull) integrated with fixed-step
// RK4, `substeps` steps per controller tick; discrete controllers (combinator or separate
// set-points, n_ref rate limit, PI governor with anti-windup, pitch P controller) every
// `controller_period` with zero-order hold; sensors with seeded white noise; the five faults of the
// scenario, their ranges and `faults_per_run` drawn at each Start. See README.md here for the
// equations and every parameter.

#include <algorithm>
#include <cmath>
#include <numbers>

#include "fdi/csv.hpp"
#include "fdi/io.hpp"
#include "fdi/plugin.hpp"
#include "fdi/random.hpp"
#include "scenario.hpp"
#include "ship_model.hpp"

namespace fdi::plugins {

namespace {

ship::PropellerTable ReadTable(const std::filesystem::path& file) {
  CsvReader csv(file);
  const int cols[] = {
      csv.RequireColumn("theta", "propeller_table"), csv.RequireColumn("a", "propeller_table"),
      csv.RequireColumn("b", "propeller_table"), csv.RequireColumn("c", "propeller_table"),
      csv.RequireColumn("d", "propeller_table")};
  std::vector<double> row(csv.header().size());
  std::vector<ship::PropellerTable::Row> rows;
  while (csv.Next(row)) {
    const auto v = [&](int i) { return row[static_cast<std::size_t>(cols[i])]; };
    rows.push_back({v(0), v(1), v(2), v(3), v(4)});
  }
  try {
    return ship::PropellerTable(std::move(rows));
  } catch (const std::invalid_argument& e) {
    throw DataError("'" + file.string() + "': " + e.what() + ".");
  }
}

}  // namespace

class ShipPropulsion final : public Plant {
 public:
  static void DeclareParams(ParamSchema& s) {
    s.Required("scenario", ParamType::kPath, "",
               "Scenario file (duration, sample_period, seed, mode, references, faults)");
    s.Add("noise", true, "", "Sensor noise on (off: noise-free, for regression tests)");
    s.Add("substeps", 1, "", "RK4 steps per controller period (1 meets 1e-4 of a 1 ms reference)")
        .Min(1)
        .Max(10000);
    s.Optional("propeller_table", ParamType::kPath, "",
               "CSV with columns theta,a,b,c,d replacing the default B4-70 fit [W]");
    const ship::Parameters d;
    s.Add("rho", d.rho, "kg/m^3", "Sea water density [S]").Min(1);
    s.Add("diameter", d.diameter, "m", "Propeller diameter D [P]").Min(0.1);
    s.Add("theta_min", d.theta_min, "P/D", "Lowest pitch ratio [P]");
    s.Add("theta_max", d.theta_max, "P/D", "Highest pitch ratio [P]");
    s.Add("theta_nom", d.theta_nom, "P/D", "Nominal pitch of the combinator [P]");
    s.Add("r_theta", d.r_theta, "(P/D)/s", "Pitch rate limit [P]").Min(1e-9);
    s.Add("k_theta", d.k_theta, "1/s", "Pitch controller gain [P]").Min(1e-9);
    s.Add("tau_c", d.tau_c, "s", "Diesel engine time constant [P]").Min(1e-6);
    s.Add("k_y", d.k_y, "N m", "Engine torque per unit fuel index K_y [P]").Min(1e-9);
    s.Add("i_m", d.i_m, "kg m^2", "Shaft and engine inertia I_m [P]").Min(1e-9);
    s.Add("wake", d.wake, "1", "Wake fraction w [P]").Min(0).Max(0.99);
    s.Add("thrust_deduction", d.thrust_deduction, "1", "Thrust deduction t [P]").Min(0).Max(0.99);
    s.Add("mass", d.mass, "kg", "Ship mass incl. added mass m [P]").Min(1e-9);
    s.Add("k_r", d.k_r, "N s^2/m^2", "Hull resistance coefficient k_R [P]").Min(1e-9);
    s.Add("n_nom", d.n_nom, "rev/s", "Nominal shaft speed of the combinator [P]").Min(1e-9);
    s.Add("n_min", d.n_min, "rev/s", "Lowest shaft speed of the combinator [P]").Min(0);
    s.Add("n_ref_rate", d.n_ref_rate, "rev/s^2", "Rate limit of n_ref [P]").Min(1e-9);
    s.Add("k_p", d.k_p, "1 per rev/s", "Governor proportional gain K_p [P]").Min(0);
    s.Add("t_i", d.t_i, "s", "Governor integral time T_i [P]").Min(1e-9);
    s.Add("controller_period", d.controller_period, "s", "Controller tick T_c [P]").Min(1e-6);
    s.Add("sigma_theta", d.sigma_theta, "P/D", "Pitch sensor noise [P]").Min(0);
    s.Add("sigma_n", d.sigma_n, "rev/s", "Shaft speed sensor noise [P]").Min(0);
    s.Add("sigma_u", d.sigma_u, "m/s", "Ship speed sensor noise [P]").Min(0);
    s.Add("sigma_y", d.sigma_y, "1", "Fuel index measurement noise [P]").Min(0);
    s.Add("t_ext_sigma", d.t_ext_sigma, "N",
          "External force, Gauss-Markov standard deviation (0: off; 18000 suggested) [P]")
        .Min(0);
    s.Add("t_ext_tau", d.t_ext_tau, "s", "External force correlation time [P]").Min(1e-6);
  }

  explicit ShipPropulsion(const Params& params)
      : Plant(params),
        p_(ReadParameters(params)),
        model_(p_,
               params.Has("propeller_table") ? ReadTable(params.GetPath("propeller_table"))
                                             : ship::PropellerTable::Default(),
               static_cast<int>(params.GetInt("substeps"))),
        noise_(params.GetBool("noise")),
        substeps_(static_cast<int>(params.GetInt("substeps"))) {
    const auto file = params.GetPath("scenario");
    scenario_ = ship::ParseScenario(ReadTextFile(file, ship::kMaxScenarioBytes), file.string());
    ticks_ = scenario_.TicksPerSample(p_.controller_period);
    samples_ = scenario_.samples();
    n_ref_step_ = p_.n_ref_rate * p_.controller_period;
    integral_gain_ = p_.k_p * p_.controller_period / p_.t_i;
    t_ext_phi_ = std::exp(-p_.controller_period / p_.t_ext_tau);  // exact Gauss-Markov update
    t_ext_scale_ = p_.t_ext_sigma * std::sqrt(1.0 - t_ext_phi_ * t_ext_phi_);
    if (p_.theta_min >= p_.theta_max) {
      throw ConfigError("[" + section() + "]: theta_min must be below theta_max.");
    }
    const bool on = noise_;
    DeclareOutput("theta_m", ChannelKind::kMeasured, on ? p_.sigma_theta : 0.0);
    DeclareOutput("n_m", ChannelKind::kMeasured, on ? p_.sigma_n : 0.0);
    DeclareOutput("U_m", ChannelKind::kMeasured, on ? p_.sigma_u : 0.0);
    DeclareOutput("Y_m", ChannelKind::kMeasured, on ? p_.sigma_y : 0.0);
    if (!scenario_.separate) DeclareOutput("lever", ChannelKind::kReference);
    DeclareOutput("theta_ref", ChannelKind::kReference);
    DeclareOutput("n_ref", ChannelKind::kReference);
    for (const char* name : {"theta", "n", "Q_eng", "Q_prop", "T_prop", "U", "Y"}) {
      DeclareOutput(name, ChannelKind::kTruth);
    }
    // The factor of each drifting parameter on its nominal value, `drift_<parameter>` (ground
    // truth), one per parameter the file's drift = lines name.
    for (const auto& [name, what] : ship::DriftParameters()) {
      if (std::any_of(scenario_.drifts.begin(), scenario_.drifts.end(),
                      [&](const ship::DriftSpec& d) { return d.parameter == name; })) {
        drift_names_.push_back(name);
        DeclareOutput("drift_" + name, ChannelKind::kTruth);
      }
    }
    for (int p = 0; p < 4; ++p) {
      const char* const names[] = {"k_r", "k_t", "k_q", "k_y"};
      const auto it = std::find(drift_names_.begin(), drift_names_.end(), names[p]);
      drift_of_[p] = it == drift_names_.end() ? -1 : static_cast<int>(it - drift_names_.begin());
    }
    // One flag per fault name of the file, whether or not a run draws it: the channels are the
    // same for every seed.
    fault_names_ = scenario_.FaultNames();
    for (const std::string& name : fault_names_) {
      DeclareOutput(std::string(kFaultFlagPrefix) + name, ChannelKind::kFaultFlag);
    }
    faults_.reserve(scenario_.faults.size());
    const double theta0 = scenario_.separate ? *scenario_.initial_pitch
                                             : ship::CombinatorPitch(p_, *scenario_.initial_lever);
    if (theta0 < p_.theta_min || theta0 > p_.theta_max) {
      throw ConfigError(file.string() + ": the initial pitch " + parse::Format(theta0) +
                        " is outside [theta_min, theta_max].");
    }
  }

 private:
  // A scenario fault as the hot path reads it.
  enum class Kind { kShaftOffset, kShaftLoss, kEngineGain, kPitchSensor, kPitchLeak };
  struct Fault {
    Kind kind;
    std::size_t flag;  // index of its fault_<name> channel
    double start, end, size, rise;
  };

  // A fault of a run (its ranges drawn) as the hot path reads it.
  Fault Compile(const ship::FaultSpec& f) const {
    const auto flag = static_cast<std::size_t>(
        std::find(fault_names_.begin(), fault_names_.end(), f.name) - fault_names_.begin());
    Kind kind = Kind::kPitchLeak;
    if (f.name == "shaft_speed_high" || f.name == "shaft_speed_low") {
      kind = f.name == "shaft_speed_low" && f.Option("kind") == "loss" ? Kind::kShaftLoss
                                                                       : Kind::kShaftOffset;
    } else if (f.name == "engine_gain") {
      kind = Kind::kEngineGain;
    } else if (f.name == "pitch_sensor") {
      kind = Kind::kPitchSensor;
    }
    const double rise = kind == Kind::kPitchLeak ? *parse::Double(f.Option("rise")) : 0.0;
    return {kind, flag, f.start, f.end(), f.size, rise};
  }

  static ship::Parameters ReadParameters(const Params& p) {
    ship::Parameters d;
    d.rho = p.GetDouble("rho");
    d.diameter = p.GetDouble("diameter");
    d.theta_min = p.GetDouble("theta_min");
    d.theta_max = p.GetDouble("theta_max");
    d.theta_nom = p.GetDouble("theta_nom");
    d.r_theta = p.GetDouble("r_theta");
    d.k_theta = p.GetDouble("k_theta");
    d.tau_c = p.GetDouble("tau_c");
    d.k_y = p.GetDouble("k_y");
    d.i_m = p.GetDouble("i_m");
    d.wake = p.GetDouble("wake");
    d.thrust_deduction = p.GetDouble("thrust_deduction");
    d.mass = p.GetDouble("mass");
    d.k_r = p.GetDouble("k_r");
    d.n_nom = p.GetDouble("n_nom");
    d.n_min = p.GetDouble("n_min");
    d.n_ref_rate = p.GetDouble("n_ref_rate");
    d.k_p = p.GetDouble("k_p");
    d.t_i = p.GetDouble("t_i");
    d.controller_period = p.GetDouble("controller_period");
    d.sigma_theta = p.GetDouble("sigma_theta");
    d.sigma_n = p.GetDouble("sigma_n");
    d.sigma_u = p.GetDouble("sigma_u");
    d.sigma_y = p.GetDouble("sigma_y");
    d.t_ext_sigma = p.GetDouble("t_ext_sigma");
    d.t_ext_tau = p.GetDouble("t_ext_tau");
    return d;
  }

  void DoStart(std::uint64_t seed) override {
    // The run's seed mixed with the scenario's: the same pair gives the same bytes, and a bench
    // over run seeds draws new noise, new random profiles and new faults from one scenario file.
    const std::uint64_t base = RunSeed(scenario_.seed, seed);
    for (std::size_t c = 0; c < std::size(streams_); ++c)
      streams_[c].Seed(base + 1000003 * (c + 1));
    std::mt19937_64 profile_rng = StreamOf(base, 0x5bd1e995ULL);
    const auto& s = scenario_;
    // The faults of this run (their own generator from the same seed): the others stay off.
    faults_.clear();
    for (const ship::FaultSpec& f : s.FaultsOfRun(seed)) faults_.push_back(Compile(f));
    drifts_.clear();
    for (const ship::DriftSpec& d : s.DriftsOfRun(seed)) {
      const auto index = static_cast<std::size_t>(
          std::find(drift_names_.begin(), drift_names_.end(), d.parameter) - drift_names_.begin());
      drifts_.push_back({d, index});
    }
    drift_factors_.assign(drift_names_.size(), 1.0);
    double theta0, n0;
    // The set-points lever, pitch and shaft speed: the combinator's are steps wherever the
    // lever's are.
    if (s.separate) {
      theta0 = *s.initial_pitch;
      n0 = *s.initial_shaft_speed;
      set_points_ = scenario::Schedule(
          {0.0, theta0, n0},
          {{}, s.pitch.Draw(profile_rng, s.duration), s.shaft_speed.Draw(profile_rng, s.duration)});
    } else {
      std::vector<scenario::Profile::Step> lever = s.lever.Draw(profile_rng, s.duration), pitch,
                                           shaft;
      for (const auto& step : lever) {
        pitch.push_back({step.t, ship::CombinatorPitch(p_, step.value)});
        shaft.push_back({step.t, ship::CombinatorShaftSpeed(p_, step.value)});
      }
      const double lever0 = *s.initial_lever;
      theta0 = ship::CombinatorPitch(p_, lever0);
      n0 = ship::CombinatorShaftSpeed(p_, lever0);
      set_points_ = scenario::Schedule({lever0, theta0, n0}, {lever, pitch, shaft});
    }
    const ship::Model::Steady steady = model_.SteadyState(theta0, n0);
    x_ = steady.x;
    n_ref_ = n0;
    integral_ = steady.y;  // zero error at the start: Y = I
    in_ = ship::Inputs{};
    in_.y = steady.y;
    t_ext_ = 0.0;
    k_ = 0;
  }

  // One controller tick at time t: measure, set references, run the governor and the pitch
  // controller; the outputs are held until the next tick.
  void Tick(double t) {
    // Faults active now.
    double dn = 0.0, dtheta = 0.0, gain = 1.0, leak = 0.0;
    bool loss = false;
    for (const Fault& f : faults_) {
      if (t < f.start || t >= f.end) continue;
      switch (f.kind) {
        case Kind::kShaftOffset: dn += f.size; break;
        case Kind::kShaftLoss: loss = true; break;
        case Kind::kEngineGain: gain *= 1.0 + f.size; break;
        case Kind::kPitchSensor: dtheta += f.size; break;
        case Kind::kPitchLeak:  // ramps up over its rise time
          leak += f.size * (f.rise > 0.0 ? std::min(1.0, (t - f.start) / f.rise) : 1.0);
          break;
      }
    }
    const double v_theta = noise_ ? p_.sigma_theta * streams_[0]() : 0.0;
    const double v_n = noise_ ? p_.sigma_n * streams_[1]() : 0.0;
    theta_m_ = x_.theta + dtheta + v_theta;
    n_m_ = loss ? 0.0 : x_.n + dn + v_n;

    const std::span<const double> set = set_points_.At(t);  // lever, pitch, shaft speed
    lever_now_ = set[0];
    theta_ref_ = set[1];
    const double n_set = set[2];
    n_ref_ += std::clamp(n_set - n_ref_, -n_ref_step_, n_ref_step_);

    // PI governor with anti-windup: integrate only while the fuel index is not saturated.
    const double e = n_ref_ - n_m_;
    const double unclamped = p_.k_p * e + integral_;
    in_.y = std::clamp(unclamped, 0.0, 1.0);
    if (unclamped == in_.y) integral_ += integral_gain_ * e;

    in_.pitch_rate = std::clamp(p_.k_theta * (theta_ref_ - theta_m_), -p_.r_theta, p_.r_theta);
    // Drifts now: each parameter's factors multiply.
    if (!drifts_.empty()) {
      std::fill(drift_factors_.begin(), drift_factors_.end(), 1.0);
      for (const Drift& d : drifts_) drift_factors_[d.factor] *= d.spec.FactorAt(t);
      const auto factor = [&](int p) {
        return drift_of_[p] < 0 ? 1.0 : drift_factors_[static_cast<std::size_t>(drift_of_[p])];
      };
      gain *= factor(kKy);
      in_.resistance = factor(kKr);
      in_.thrust = factor(kKt);
      in_.torque = factor(kKq);
    }
    in_.leak = leak;
    in_.gain = gain;
    if (p_.t_ext_sigma > 0.0) t_ext_ = t_ext_phi_ * t_ext_ + t_ext_scale_ * streams_[4]();
    in_.t_ext = t_ext_;
  }

  bool DoStep(std::span<double> out) override {
    if (k_ >= samples_) return false;
    const double t0 = static_cast<double>(k_) * scenario_.sample_period;
    Tick(t0);
    const ship::Propeller f = model_.Forces(x_.theta, x_.n, x_.u, in_.thrust, in_.torque);
    std::size_t i = 0;
    out[i++] = theta_m_;
    out[i++] = n_m_;
    out[i++] = x_.u + (noise_ ? p_.sigma_u * streams_[2]() : 0.0);
    out[i++] = in_.y + (noise_ ? p_.sigma_y * streams_[3]() : 0.0);
    if (!scenario_.separate) out[i++] = lever_now_;
    out[i++] = theta_ref_;
    out[i++] = n_ref_;
    out[i++] = x_.theta;
    out[i++] = x_.n;
    out[i++] = x_.q_e;
    out[i++] = f.torque;
    out[i++] = f.thrust;
    out[i++] = x_.u;
    out[i++] = in_.y;
    for (const double factor : drift_factors_) out[i++] = factor;
    const std::size_t flags = i;
    for (std::size_t c = 0; c < fault_names_.size(); ++c) out[i++] = 0.0;
    for (const Fault& fault : faults_) {
      if (t0 >= fault.start && t0 < fault.end) out[flags + fault.flag] = 1.0;
    }

    for (int tick = 0; tick < ticks_; ++tick) {
      if (tick > 0) Tick(t0 + tick * p_.controller_period);
      for (int s = 0; s < substeps_; ++s) model_.Step(x_, in_);
    }
    ++k_;
    return true;
  }

  double DoSamplePeriod() const override { return scenario_.sample_period; }
  std::int64_t DoExpectedSamples() const override { return samples_; }

  ship::Parameters p_;
  ship::Model model_;
  bool noise_;
  int substeps_;
  ship::Scenario scenario_;
  int ticks_ = 1;
  std::int64_t samples_ = 0;
  double n_ref_step_ = 0.0, integral_gain_ = 0.0, t_ext_phi_ = 0.0, t_ext_scale_ = 0.0;
  std::vector<std::string> fault_names_;
  std::vector<Fault> faults_;
  // A drift of a run (its ranges drawn), and the index of its parameter in drift_names_.
  struct Drift {
    ship::DriftSpec spec;
    std::size_t factor;
  };
  std::vector<std::string> drift_names_;
  std::vector<Drift> drifts_;
  enum { kKr, kKt, kKq, kKy };
  int drift_of_[4] = {-1, -1, -1, -1};  // index in drift_names_ of k_r, k_t, k_q, k_y, or -1
  std::vector<double> drift_factors_;   // per parameter of drift_names_, at the last tick
  // run state
  NormalStream streams_[5];  // theta, n, U, Y, T_ext
  scenario::Schedule set_points_;
  ship::State x_;
  ship::Inputs in_;
  double n_ref_ = 0.0;
  double integral_ = 0.0;
  double theta_m_ = 0.0, n_m_ = 0.0, theta_ref_ = 0.0, lever_now_ = 0.0;
  double t_ext_ = 0.0;
  std::int64_t k_ = 0;
};

}  // namespace fdi::plugins

FDI_PLUGIN(fdi::plugins::ShipPropulsion, "1.0.0",
           "Ship propulsion benchmark: pitch servo, diesel engine, shaft, CPP propeller, hull, "
           "combinator, governor, sensors and five faults")
