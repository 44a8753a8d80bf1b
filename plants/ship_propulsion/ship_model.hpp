#pragma once

// The ship propulsion benchmark's torque-thrust loop (SHIP_BENCHMARK.md): pitch servo, diesel
// engine, shaft, controllable-pitch propeller, hull; the combinator, the shaft-speed governor and
// the pitch controller; sensors and the five faults. Kept apart from the plugin class so tests
// reach the equations directly.

#include <array>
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
  std::vector<Row> rows_;
  double bucket_width_ = 0.0;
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
  /// One RK4 step of length h, with theta kept in [theta_min, theta_max].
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
  Parameters p_;
  PropellerTable table_;
  double rho_d3_, rho_d4_, rho_d5_;
};

/// The combinator: set-points of pitch and shaft speed from the lever L in [0, 1].
double CombinatorPitch(const Parameters& p, double lever);
double CombinatorShaftSpeed(const Parameters& p, double lever);

}  // namespace fdi::ship
