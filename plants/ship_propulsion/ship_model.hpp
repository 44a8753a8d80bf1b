#pragma once

// The ship propulsion benchmark's torque-thrust loop (SHIP_BENCHMARK.md): pitch servo, diesel
// engine, shaft, controllable-pitch propeller, hull; the combinator, the shaft-speed governor and
// the pitch controller; sensors and the five faults. Kept apart from the plugin class so tests
// reach the equations directly.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

namespace fdi::ship {

/// Propeller open-water coefficients K_T = a + b J, K_Q = c + d J, linear in theta = P/D between
/// the rows, for theta >= 0. Negative pitch mirrors them: a(-x) = -0.6 a(x), c(-x) = 0.8 c(x),
/// b and d even. Look-ups use index arithmetic: a uniform bucket grid finer than the smallest
/// row spacing maps theta to its row in O(1).
class PropellerTable {
 public:
  struct Row {
    double theta, a, b, c, d;
  };
  /// The Wageningen B4-70 fit of SHIP_BENCHMARK.md.
  static PropellerTable Default();
  /// Rows with strictly increasing theta starting at 0; throws std::invalid_argument otherwise.
  explicit PropellerTable(std::vector<Row> rows);

  struct Coefficients {
    double a, b, c, d;
  };
  Coefficients At(double theta) const;
  const std::vector<Row>& rows() const { return rows_; }

 private:
  // Each segment from its first row, with the slopes to the next: value = v0 + (theta - t0) dv.
  struct Segment {
    double theta, a, da, b, db, c, dc, d, dd;
  };
  std::vector<Row> rows_;
  std::vector<Segment> segments_;
  double bucket_width_ = 0.0;
  double inverse_width_ = 0.0;
  std::vector<int> bucket_;  // bucket k -> the row whose segment holds k * bucket_width_
};

/// Every constant of SHIP_BENCHMARK.md, with its default there.
struct Parameters {
  double rho = 1025.0;             // kg/m^3
  double diameter = 5.0;           // m
  double theta_min = -0.8;         // P/D
  double theta_max = 1.2;          // P/D
  double theta_nom = 1.0;          // P/D
  double r_theta = 0.05;           // (P/D)/s, pitch rate limit
  double k_theta = 0.5;            // 1/s, pitch controller gain
  double tau_c = 0.5;              // s, engine time constant
  double k_y = 1.0e6;              // N m per unit fuel index
  double i_m = 1.5e5;              // kg m^2, shaft inertia
  double wake = 0.20;              // wake fraction w
  double thrust_deduction = 0.15;  // thrust deduction t
  double mass = 1.8e7;             // kg, incl. added mass
  double k_r = 1.372e4;            // N s^2/m^2, hull resistance
  double n_nom = 2.5;              // rev/s
  double n_min = 1.6;              // rev/s
  double n_ref_rate = 0.05;        // rev/s per s, n_ref rate limit
  double k_p = 1.5;                // governor gain per rev/s
  double t_i = 3.0;                // s, governor integral time
  double controller_period = 0.1;  // s
  double sigma_theta = 0.005;      // P/D
  double sigma_n = 0.01;           // rev/s
  double sigma_u = 0.05;           // m/s
  double sigma_y = 0.002;          // fuel index
  double t_ext_sigma = 0.0;        // N, Gauss-Markov external force (0 = off)
  double t_ext_tau = 200.0;        // s, its correlation time
};

/// The continuous states.
struct State {
  double theta = 0.0;  // pitch ratio P/D
  double n = 0.0;      // shaft speed, rev/s
  double q_e = 0.0;    // engine torque, N m
  double u = 0.0;      // ship speed, m/s
};

/// What the controllers hold between ticks, and the faults' continuous effects.
struct Inputs {
  double pitch_rate = 0.0;  // sat(k_theta (theta_ref - theta_m), +-r_theta), (P/D)/s
  double leak = 0.0;        // pitch leak, (P/D)/s
  double y = 0.0;           // fuel index
  double gain = 1.0;        // 1 + Delta K_y
  double t_ext = 0.0;       // N
};

/// Thrust and propeller torque.
struct Propeller {
  double thrust;
  double torque;
};

class Model {
 public:
  Model(const Parameters& p, PropellerTable table);

  Propeller Forces(double theta, double n, double u) const;
  /// dx/dt.
  State Derivative(const State& x, const Inputs& in) const;
  /// One RK4 step of length h, with theta kept in [theta_min, theta_max]. The plant's hot path
  /// (40 steps' worth of right-hand sides per 1-second sample), inline below.
  void Step(State& x, const Inputs& in, double h) const;

  /// The noise-free steady state at pitch theta and shaft speed n (no faults, T_ext = 0): the
  /// speed where thrust meets resistance, then the fuel index that holds n. When that index
  /// exceeds 1, the fuel saturates and n is the speed the full engine torque can hold.
  struct Steady {
    State x;
    double y;
  };
  Steady SteadyState(double theta, double n) const;

  const Parameters& parameters() const { return p_; }

 private:
  // dx/dt with the propeller coefficients at x.theta and the held inputs reduced to what the
  // equations use (d_theta already stopped at the pitch limits).
  State Rates(const State& x, const PropellerTable::Coefficients& k, double torque_command,
              double d_theta, double t_ext) const;
  double PitchRate(double theta, double rate) const;
  static Propeller Forces(const PropellerTable::Coefficients& k, double n, double u);

  Parameters p_;
  PropellerTable table_;
  PropellerTable forces_;  // rows scaled to give thrust and torque directly
  double inv_tau_c_, inv_2pi_i_m_, inv_mass_, thrust_factor_;
};

/// The combinator: set-points of pitch and shaft speed from the lever L in [0, 1].
inline double CombinatorPitch(const Parameters& p, double lever) {
  return p.theta_nom * std::min(1.0, lever / 0.8);
}
inline double CombinatorShaftSpeed(const Parameters& p, double lever) {
  return p.n_min + (p.n_nom - p.n_min) * std::max(0.0, (lever - 0.3) / 0.7);
}

// The hot path, inline so the RK4 step compiles into one function.

inline PropellerTable::Coefficients PropellerTable::At(double theta) const {
  const double x = std::abs(theta);
  const auto k = std::min(static_cast<std::size_t>(x * inverse_width_), bucket_.size() - 1);
  auto i = static_cast<std::size_t>(bucket_[k]);
  if (i + 2 < rows_.size() && x >= rows_[i + 1].theta) ++i;
  // Beyond the last row the last segment extends linearly.
  const Segment& g = segments_[i];
  const double dx = x - g.theta;
  Coefficients c{g.a + dx * g.da, g.b + dx * g.db, g.c + dx * g.dc, g.d + dx * g.dd};
  if (theta < 0.0) {
    c.a *= -0.6;
    c.c *= 0.8;
  }
  return c;
}

inline Propeller Model::Forces(const PropellerTable::Coefficients& k, double n, double u) {
  // T = rho D^4 a |n| n + rho D^3 b |n| V_a, Q = rho D^5 c |n| n + rho D^4 d |n| V_a, with the
  // advance speed V_a = (1 - w) U: written so n and U may pass through zero. The constant factors
  // are folded into `forces_`, a copy of the table (the negative-pitch rules are linear, so they
  // hold for the scaled rows too).
  const double an = std::abs(n);
  return {an * (k.a * n + k.b * u), an * (k.c * n + k.d * u)};
}

inline Propeller Model::Forces(double theta, double n, double u) const {
  return Forces(forces_.At(theta), n, u);
}

inline double Model::PitchRate(double theta, double rate) const {
  // The pitch stops at its limits.
  return (theta >= p_.theta_max && rate > 0.0) || (theta <= p_.theta_min && rate < 0.0) ? 0.0
                                                                                        : rate;
}

inline State Model::Rates(const State& x, const PropellerTable::Coefficients& k,
                          double torque_command, double d_theta, double t_ext) const {
  const Propeller f = Forces(k, x.n, x.u);
  return State{d_theta, (x.q_e - f.torque) * inv_2pi_i_m_, (torque_command - x.q_e) * inv_tau_c_,
               (thrust_factor_ * f.thrust - p_.k_r * x.u * std::abs(x.u) + t_ext) * inv_mass_};
}

inline State Model::Derivative(const State& x, const Inputs& in) const {
  return Rates(x, forces_.At(x.theta), in.gain * p_.k_y * in.y,
               PitchRate(x.theta, in.pitch_rate - in.leak), in.t_ext);
}

inline void Model::Step(State& x, const Inputs& in, double h) const {
  const double torque_command = in.gain * p_.k_y * in.y;
  const double rate = in.pitch_rate - in.leak;
  const double half = 0.5 * h;
  // The pitch rate is held over the step, so the four stages' pitches are known before the
  // other states: the propeller look-ups leave the chain of dependent stages (and the two middle
  // stages usually share one).
  const double theta1 = x.theta;
  const double r1 = PitchRate(theta1, rate);
  const double theta2 = theta1 + half * r1;
  const double r2 = PitchRate(theta2, rate);
  const double theta3 = theta1 + half * r2;
  const double r3 = PitchRate(theta3, rate);
  const double theta4 = theta1 + h * r3;
  const double r4 = PitchRate(theta4, rate);
  const PropellerTable::Coefficients c1 = forces_.At(theta1);
  const PropellerTable::Coefficients c2 = forces_.At(theta2);
  const PropellerTable::Coefficients c3 = theta3 == theta2 ? c2 : forces_.At(theta3);
  const PropellerTable::Coefficients c4 = forces_.At(theta4);
  const State k1 = Rates(x, c1, torque_command, r1, in.t_ext);
  const State k2 = Rates({theta2, x.n + half * k1.n, x.q_e + half * k1.q_e, x.u + half * k1.u}, c2,
                         torque_command, r2, in.t_ext);
  const State k3 = Rates({theta3, x.n + half * k2.n, x.q_e + half * k2.q_e, x.u + half * k2.u}, c3,
                         torque_command, r3, in.t_ext);
  const State k4 = Rates({theta4, x.n + h * k3.n, x.q_e + h * k3.q_e, x.u + h * k3.u}, c4,
                         torque_command, r4, in.t_ext);
  const double w = h / 6.0;
  x.theta += w * (k1.theta + 2.0 * (k2.theta + k3.theta) + k4.theta);
  x.n += w * (k1.n + 2.0 * (k2.n + k3.n) + k4.n);
  x.q_e += w * (k1.q_e + 2.0 * (k2.q_e + k3.q_e) + k4.q_e);
  x.u += w * (k1.u + 2.0 * (k2.u + k3.u) + k4.u);
  x.theta = std::clamp(x.theta, p_.theta_min, p_.theta_max);
}

}  // namespace fdi::ship
