#pragma once

// The Amira DTS200 three-tank system: three equal cylinders in series T1 -> T3 -> T2, pump 1
// filling T1, pump 2 filling T2, and the only nominal outlet at the bottom of T2. The levels obey
// mass balances with Torricelli flows through the connecting pipes and the outlet; two
// decentralised PI loops hold h1 and h2 with the pumps, and h3 follows. Leaks, clogs, pump and
// level-sensor faults enter the equations where the physical fault acts. Kept apart from any
// plugin class so tests reach the equations directly.

#include <Eigen/Core>

namespace fdi::three_tank {

/// The constants of the plant, its controllers and its sensors. The defaults are the preset
/// "dts200_ding": the DTS200 geometry with the outflow coefficients Ding's fault-diagnosis
/// textbook uses for it, operated at h1 = 0.50 m, h2 = 0.30 m (both pumps at 30 to 40 % of their
/// range, so that faults on either side show).
struct Parameters {
  double area = 0.0154;            // m^2, cross-section of each tank
  double pipe_area = 5e-5;         // m^2, cross-section of the two pipes and of T2's outlet
  double az13 = 0.46;              // 1, outflow coefficient of the pipe T1-T3
  double az32 = 0.45;              // 1, outflow coefficient of the pipe T3-T2
  double az20 = 0.60;              // 1, outflow coefficient of T2's outlet
  double gravity = 9.81;           // m/s^2
  double h_max = 0.62;             // m, height of the tanks: a fuller tank spills over
  double q_max = 1e-4;             // m^3/s, largest flow of each pump (the smallest is 0)
  double linear_zone = 1e-4;       // m, level difference below which a flow is taken as linear
  double h1_set = 0.50;            // m, operating point of T1: the feed-forward of pump 1
  double h2_set = 0.30;            // m, operating point of T2: the feed-forward of pump 2
  double k_p = 5e-4;               // m^2/s, proportional gain of both level loops
  double t_i = 60.0;               // s, integral time of both level loops
  double controller_period = 1.0;  // s, sample time of the level sensors and the controllers
};

/// The levels of T1, T2, T3, in m; or their rates of change, in m/s.
struct Levels {
  double h1 = 0.0;
  double h2 = 0.0;
  double h3 = 0.0;
};

/// The plant's state: the levels and what the two PI controllers hold.
struct State {
  Levels h;                // m
  double integral1 = 0.0;  // m s, level error of loop 1 summed over the ticks times the period
  double integral2 = 0.0;  // m s, the same for loop 2
};

/// Commanded pump flows, in m^3/s.
struct Pumps {
  double q1 = 0.0;
  double q2 = 0.0;
};

/// The levels the two loops hold, in m.
struct SetPoints {
  double h1 = 0.0;
  double h2 = 0.0;
};

/// The faults present, all zero when the plant is healthy. A leak is an extra Torricelli outflow
/// through an opening at the bottom of a tank, given by its effective area (outflow coefficient
/// times the opening's cross-section); a clog removes the fraction rho in [0, 1] of a pipe's
/// outflow coefficient (1 blocks it); a pump gain fault loses the fraction gamma in [0, 1] of
/// the commanded flow. Time profiles (steps, ramps) are the caller's, by changing these values
/// between calls. A level sensor's bias adds to what it reads.
struct Faults {
  double leak1 = 0.0;       // m^2, effective area of a leak in T1
  double leak2 = 0.0;       // m^2, in T2
  double leak3 = 0.0;       // m^2, in T3
  double clog13 = 0.0;      // 1, rho of the pipe T1-T3
  double clog32 = 0.0;      // 1, rho of the pipe T3-T2
  double clog20 = 0.0;      // 1, rho of T2's outlet
  double pump_loss1 = 0.0;  // 1, gamma of pump 1
  double pump_loss2 = 0.0;  // 1, gamma of pump 2
  double bias1 = 0.0;       // m, of the level sensor of T1
  double bias2 = 0.0;       // m, of T2
  double bias3 = 0.0;       // m, of T3
};

/// Every volume flow of the plant, in m^3/s: what the pumps deliver, the flows through the pipes
/// (positive in the direction T1 -> T3 -> T2, negative when they reverse), T2's outflow and the
/// leaks.
struct Flows {
  double pump1, pump2;
  double q13, q32, q20;
  double leak1, leak2, leak3;
};

/// The open-loop model linearised at some levels: d(dh/dt) = a dh + b dQ, with h = (h1, h2, h3)
/// and Q = (Q1, Q2) the commanded pump flows.
struct Jacobian {
  Eigen::Matrix3d a;              // 1/s
  Eigen::Matrix<double, 3, 2> b;  // 1/m^2
};

/// Where the plant rests with T1 and T2 held at given levels: the level of T3 and the pump
/// commands that hold the three levels.
struct Equilibrium {
  Levels h;
  Pumps q;
  bool reachable;  // both commands lie within [0, q_max]
};

class Model {
 public:
  /// Integrates with `substeps` RK4 steps per controller period. Throws std::invalid_argument
  /// when substeps < 1 or when the pumps cannot hold the operating point (h1_set, h2_set).
  explicit Model(const Parameters& p = {}, int substeps = 10);

  /// The flows at levels h with the pump commands q. Each command is limited to [0, q_max]
  /// before a pump gain fault scales it.
  Flows FlowsAt(const Levels& h, const Pumps& q, const Faults& f) const;
  /// dh/dt. A level at h_max does not rise: the tank spills over.
  Levels Derivative(const Levels& h, const Pumps& q, const Faults& f) const;
  /// One RK4 step of length step() with q and f held, the levels then kept in [0, h_max].
  void Step(Levels& h, const Pumps& q, const Faults& f) const;
  double step() const { return h_; }

  /// The Jacobian of the open-loop model at h in closed form: that of the balance equations
  /// without the limits, for commands between the pump limits.
  Jacobian Linearise(const Levels& h, const Faults& f = {}) const;

  /// The equilibrium with T1 at h1 and T2 at h2 (true levels, so sensor faults play no part):
  /// the level of T3 where the flows into and out of it balance, and the pump commands that
  /// replace what leaves T1 and T2. Throws std::invalid_argument when h1 or h2 lies outside
  /// [0, h_max].
  Equilibrium EquilibriumAt(double h1, double h2, const Faults& f = {}) const;

  /// One tick of the two PI loops on the measured levels y: Q_i = Q_i0 + k_p (e_i + I_i / t_i)
  /// with e_i = r_i - y_i and I_i the error summed over the ticks times the period, limited to
  /// [0, q_max]. Q_i0 is the equilibrium command at the operating point, so that the loops start
  /// without a bump there. The sum stops (conditional integration) when the new sum would put
  /// the command beyond a limit that the error drives it towards. Updates x's integrals.
  Pumps Control(State& x, const Levels& y, const SetPoints& r) const;

  /// What the level sensors read, without noise: the levels plus the sensors' biases.
  static Levels Sense(const Levels& h, const Faults& f) {
    return {h.h1 + f.bias1, h.h2 + f.bias2, h.h3 + f.bias3};
  }

  const Parameters& parameters() const { return p_; }
  /// The commands at the operating point, the feed-forward of the loops.
  const Pumps& feedforward() const { return feedforward_; }

 private:
  // sgn(d) sqrt(|d|), linear for |d| < linear_zone with the same value at its edges: the square
  // root's slope is infinite at 0, which makes fixed-step integrators and linearising observers
  // chatter when a level difference passes through zero.
  double Root(double d) const;
  // The slope of Root at d.
  double RootSlope(double d) const;

  Parameters p_;
  double h_, half_, sixth_;  // the RK4 step, half and a sixth of it
  double root_2g_;           // sqrt(2 g), m^0.5/s
  // The flows per Root of the level difference: outflow coefficient times pipe area times
  // sqrt(2 g), m^2.5/s.
  double k13_, k32_, k20_;
  double inverse_area_;       // 1/m^2
  double inverse_root_zone_;  // 1/sqrt(linear_zone), the slope of Root inside the zone
  Pumps feedforward_;
};

}  // namespace fdi::three_tank
