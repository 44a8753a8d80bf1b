// Tests of the three-tank model (tank_model.hpp) against computations made independently of it:
// the mass balances written out again, the equilibria in closed form or by Newton's method, the
// Jacobian by central differences, the RK4 step against an integration with a hundred times
// smaller step; and against numbers from outside: the linearised DTS200 model of Ding
// (Model-Based Fault Diagnosis Techniques, Springer 2008), and a separate closed-loop simulation
// of the same plant, controllers and faults, whose results are typed in below.

#include "tank_model.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

namespace fdi::three_tank {
namespace {

using ::testing::HasSubstr;

constexpr int kSubsteps = 10;

// The flow through an opening of effective area c under the head d, signed with d:
// c sqrt(2 g |d|), and below |d| = linear_zone the straight line that meets it there.
double HandTorricelli(const Parameters& p, double c, double d) {
  const double speed = std::abs(d) < p.linear_zone
                           ? std::sqrt(2.0 * p.gravity / p.linear_zone) * std::abs(d)
                           : std::sqrt(2.0 * p.gravity * std::abs(d));
  return d < 0.0 ? -c * speed : c * speed;
}

// The three mass balances written out for the test, for levels in (0, h_max) and commands
// within the pump limits.
Levels HandDerivative(const Parameters& p, const Levels& h, const Pumps& q, const Faults& f) {
  const double s = p.pipe_area;
  const double q13 = HandTorricelli(p, (1.0 - f.clog13) * p.az13 * s, h.h1 - h.h3);
  const double q32 = HandTorricelli(p, (1.0 - f.clog32) * p.az32 * s, h.h3 - h.h2);
  const double q20 = HandTorricelli(p, (1.0 - f.clog20) * p.az20 * s, h.h2);
  const double leak1 = HandTorricelli(p, f.leak1, h.h1);
  const double leak2 = HandTorricelli(p, f.leak2, h.h2);
  const double leak3 = HandTorricelli(p, f.leak3, h.h3);
  return {((1.0 - f.pump_loss1) * q.q1 - q13 - leak1) / p.area,
          ((1.0 - f.pump_loss2) * q.q2 + q32 - q20 - leak2) / p.area, (q13 - q32 - leak3) / p.area};
}

void ExpectLevelsNear(const Levels& got, const Levels& want, double tolerance) {
  EXPECT_NEAR(got.h1, want.h1, tolerance);
  EXPECT_NEAR(got.h2, want.h2, tolerance);
  EXPECT_NEAR(got.h3, want.h3, tolerance);
}

// Faults of every kind at once, away from round numbers.
Faults MixedFaults() {
  Faults f;
  f.leak1 = 3e-6;
  f.leak2 = 4e-6;
  f.leak3 = 2e-6;
  f.clog13 = 0.15;
  f.clog32 = 0.25;
  f.clog20 = 0.1;
  f.pump_loss1 = 0.2;
  f.pump_loss2 = 0.05;
  return f;
}

TEST(TankModel, DerivativeEvaluatesTheMassBalancesByHand) {
  const Parameters p;
  const Model model(p, kSubsteps);
  const Pumps q{3e-5, 4e-5};
  // Normal flow, flow reversed in both pipes, and a level difference inside the linear zone.
  for (const Levels& h :
       {Levels{0.5, 0.3, 0.4}, Levels{0.2, 0.1, 0.35}, Levels{0.4, 0.2, 0.39996}}) {
    for (const Faults& f : {Faults{}, MixedFaults()}) {
      const Levels want = HandDerivative(p, h, q, f);
      ExpectLevelsNear(model.Derivative(h, q, f), want, 1e-14);
    }
  }
}

TEST(TankModel, DerivativeConservesVolume) {
  // What the three tanks gain together is what the pumps bring minus what the outlet and the
  // leaks lose: the pipes only move water between tanks.
  const Parameters p;
  const Model model(p, kSubsteps);
  const Faults f = MixedFaults();
  for (const Levels& h : {Levels{0.5, 0.3, 0.4}, Levels{0.1, 0.25, 0.6}}) {
    const Pumps q{6e-5, 2e-5};
    const Levels d = model.Derivative(h, q, f);
    const Flows w = model.FlowsAt(h, q, f);
    const double gain = p.area * (d.h1 + d.h2 + d.h3);
    EXPECT_NEAR(gain, w.pump1 + w.pump2 - w.q20 - w.leak1 - w.leak2 - w.leak3, 1e-15 * p.q_max);
    EXPECT_NEAR(w.pump1, 0.8 * 6e-5, 1e-20);
    EXPECT_NEAR(w.pump2, 0.95 * 2e-5, 1e-20);
  }
}

TEST(TankModel, PumpsDeliverWithinTheirLimits) {
  const Parameters p;
  const Model model(p, kSubsteps);
  Faults f;
  f.pump_loss2 = 0.5;
  const Flows w = model.FlowsAt({0.5, 0.3, 0.4}, {-1e-5, 3e-4}, f);
  EXPECT_EQ(w.pump1, 0.0);
  EXPECT_EQ(w.pump2, 0.5 * p.q_max);
}

TEST(TankModel, AFullTankSpillsInsteadOfRising) {
  const Parameters p;
  const Model model(p, kSubsteps);
  const Levels d = model.Derivative({p.h_max, 0.3, 0.4}, {p.q_max, 0.0}, {});
  EXPECT_EQ(d.h1, 0.0);
  EXPECT_GT(d.h3, 0.0);  // T3 still fills from the full tank
  // Falling from the rim is not limited.
  EXPECT_LT(model.Derivative({p.h_max, 0.3, 0.4}, {0.0, 0.0}, {}).h1, 0.0);
}

// The equilibrium without a leak in T3, in closed form: Q13 = Q32 gives
// a13^2 (h1 - h3) = a32^2 (h3 - h2), so h3 = (a13^2 h1 + a32^2 h2) / (a13^2 + a32^2); pump 1
// replaces Q13 and T1's leak, pump 2 the outflow and T2's leak less Q32.
Equilibrium HandEquilibrium(const Parameters& p, double h1, double h2, const Faults& f) {
  const double a13 = (1.0 - f.clog13) * p.az13;
  const double a32 = (1.0 - f.clog32) * p.az32;
  const double a20 = (1.0 - f.clog20) * p.az20;
  const double h3 = (a13 * a13 * h1 + a32 * a32 * h2) / (a13 * a13 + a32 * a32);
  const double v = std::sqrt(2.0 * p.gravity);
  const double q13 = a13 * p.pipe_area * v * std::sqrt(h1 - h3);
  const double q1 = q13 + f.leak1 * v * std::sqrt(h1);
  const double q2 = a20 * p.pipe_area * v * std::sqrt(h2) + f.leak2 * v * std::sqrt(h2) - q13;
  return {{h1, h2, h3}, {q1 / (1.0 - f.pump_loss1), q2 / (1.0 - f.pump_loss2)}, true};
}

TEST(TankModel, EquilibriumMatchesTheClosedFormOfTheMassBalances) {
  const Parameters p;
  const Model model(p, kSubsteps);
  Faults faults = MixedFaults();
  faults.leak3 = 0.0;  // the closed form needs Q13 = Q32
  for (const Faults& f : {Faults{}, faults}) {
    for (double h1 : {0.2, 0.35, 0.5, 0.6}) {
      for (double h2 : {0.05, 0.15, 0.3}) {
        if (h1 < h2 + 0.05) continue;
        SCOPED_TRACE("h1 = " + std::to_string(h1) + ", h2 = " + std::to_string(h2));
        const Equilibrium want = HandEquilibrium(p, h1, h2, f);
        const Equilibrium e = model.EquilibriumAt(h1, h2, f);
        ExpectLevelsNear(e.h, want.h, 1e-14);
        EXPECT_NEAR(e.q.q1, want.q.q1, 1e-14 * p.q_max);
        EXPECT_NEAR(e.q.q2, want.q.q2, 1e-14 * p.q_max);
      }
    }
  }
}

TEST(TankModel, EquilibriumMatchesTheTabulatedOperatingPoints) {
  // The operating point of the preset and the point of Ding's linear model, as tabulated with
  // the preset to four digits for h3 and three or four for the flows: the tolerance is half a
  // unit in the last digit given.
  const Model model(Parameters{}, kSubsteps);
  const Equilibrium e = model.EquilibriumAt(0.50, 0.30);
  EXPECT_NEAR(e.h.h3, 0.4022, 0.5e-4);
  EXPECT_NEAR(e.q.q1, 3.186e-5, 0.5e-8);
  EXPECT_NEAR(e.q.q2, 4.092e-5, 0.5e-8);
  EXPECT_TRUE(e.reachable);
  const Equilibrium ding = model.EquilibriumAt(0.45, 0.15);
  EXPECT_NEAR(ding.h.h3, 0.3033, 0.5e-4);
  EXPECT_NEAR(ding.q.q1, 3.90e-5, 0.5e-7);
  EXPECT_NEAR(ding.q.q2, 1.24e-5, 0.5e-7);
  // The loops' feed-forward is the preset's operating point.
  EXPECT_EQ(model.feedforward().q1, e.q.q1);
  EXPECT_EQ(model.feedforward().q2, e.q.q2);
}

// The level of T3 where Q13 = Q32 + leak, by Newton's method on the balance of T3 kept inside a
// shrinking bracket (a bisection step whenever Newton would leave it). Levels differ by more
// than the linear zone at the root in the cases used.
double HandLevelOfT3(const Parameters& p, double h1, double h2, double leak3) {
  const double v = std::sqrt(2.0 * p.gravity);
  const double c13 = p.az13 * p.pipe_area * v, c32 = p.az32 * p.pipe_area * v;
  const auto root = [](double d) { return std::copysign(std::sqrt(std::abs(d)), d); };
  const auto balance = [&](double h3) {
    return c13 * root(h1 - h3) - c32 * root(h3 - h2) - leak3 * v * std::sqrt(h3);
  };
  const auto slope = [&](double h3) {
    return -0.5 * c13 / std::sqrt(std::abs(h1 - h3)) - 0.5 * c32 / std::sqrt(std::abs(h3 - h2)) -
           0.5 * leak3 * v / std::sqrt(h3);
  };
  double lo = 1e-9, hi = h1, h3 = 0.5 * (h1 + h2);
  for (int i = 0; i < 100; ++i) {
    (balance(h3) > 0.0 ? lo : hi) = h3;
    const double next = h3 - balance(h3) / slope(h3);
    h3 = next > lo && next < hi ? next : 0.5 * (lo + hi);
  }
  return h3;
}

TEST(TankModel, EquilibriumWithALeakInT3SolvesTheBalanceOfT3) {
  const Parameters p;
  const Model model(p, kSubsteps);
  const double v = std::sqrt(2.0 * p.gravity);
  // A small leak, and one larger than what the pipe from T1 brings: then T2 feeds T3 through the
  // reversed pipe and h3 < h2.
  for (double leak : {5e-6, 4e-5}) {
    Faults f;
    f.leak3 = leak;
    const double h1 = 0.5, h2 = 0.2;
    const double h3 = HandLevelOfT3(p, h1, h2, leak);
    const Equilibrium e = model.EquilibriumAt(h1, h2, f);
    EXPECT_NEAR(e.h.h3, h3, 1e-13);
    const double q13 = p.az13 * p.pipe_area * v * std::sqrt(h1 - h3);
    const double q32 =
        std::copysign(p.az32 * p.pipe_area * v * std::sqrt(std::abs(h3 - h2)), h3 - h2);
    EXPECT_NEAR(e.q.q1, q13, 1e-14 * p.q_max);
    EXPECT_NEAR(e.q.q2, p.az20 * p.pipe_area * v * std::sqrt(h2) - q32, 1e-14 * p.q_max);
    if (leak > 1e-5) {
      EXPECT_LT(e.h.h3, h2);
    }
  }
}

TEST(TankModel, EquilibriumIsStationary) {
  const Parameters p;
  const Model model(p, kSubsteps);
  for (const Faults& f : {Faults{}, MixedFaults()}) {
    const Equilibrium e = model.EquilibriumAt(0.45, 0.25, f);
    ASSERT_TRUE(e.reachable);
    // Against the rate one pump would give: 1e-4 / 0.0154 = 6.5e-3 m/s.
    ExpectLevelsNear(model.Derivative(e.h, e.q, f), {}, 1e-13 * p.q_max / p.area);
  }
}

TEST(TankModel, EquilibriumSaysWhenThePumpsCannotHoldIt) {
  const Parameters p;
  const Model model(p, kSubsteps);
  // T1 below T2: T3 would feed T1, so pump 1 would have to pump out.
  const Equilibrium low = model.EquilibriumAt(0.2, 0.4);
  EXPECT_FALSE(low.reachable);
  EXPECT_LT(low.q.q1, 0.0);
  // A leak in T1 larger than one pump replaces.
  Faults leak;
  leak.leak1 = 4e-5;  // 4e-5 sqrt(2 g 0.5) = 1.25e-4 m^3/s
  EXPECT_FALSE(model.EquilibriumAt(0.5, 0.3, leak).reachable);
  // A dead pump that must deliver.
  Faults dead;
  dead.pump_loss2 = 1.0;
  const Equilibrium none = model.EquilibriumAt(0.5, 0.3, dead);
  EXPECT_FALSE(none.reachable);
  EXPECT_TRUE(std::isinf(none.q.q2));
}

TEST(TankModel, EquilibriumRejectsLevelsOutsideTheTanks) {
  const Model model(Parameters{}, kSubsteps);
  try {
    model.EquilibriumAt(0.7, 0.3);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("levels h1 = 0.7 m and h2 = 0.3 m within [0, 0.62]"));
  }
  EXPECT_THROW(model.EquilibriumAt(0.5, -0.01), std::invalid_argument);
}

TEST(TankModel, ConstructorRejectsAnOperatingPointThePumpsCannotHold) {
  Parameters p;
  p.h1_set = 0.2;
  p.h2_set = 0.4;
  try {
    const Model model(p, kSubsteps);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("the pumps cannot hold the operating point h1_set = 0.2 m"));
  }
  EXPECT_THROW(Model(Parameters{}, 0), std::invalid_argument);
}

// The Jacobian by central differences of the derivative.
Jacobian Differences(const Model& model, const Levels& h, const Pumps& q, const Faults& f) {
  const auto rates = [&](const Eigen::Vector3d& x, const Eigen::Vector2d& u) {
    const Levels d = model.Derivative({x(0), x(1), x(2)}, {u(0), u(1)}, f);
    return Eigen::Vector3d(d.h1, d.h2, d.h3);
  };
  const Eigen::Vector3d x(h.h1, h.h2, h.h3);
  const Eigen::Vector2d u(q.q1, q.q2);
  constexpr double dh = 1e-6, dq = 1e-9;
  Jacobian j;
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector3d step = dh * Eigen::Vector3d::Unit(i);
    j.a.col(i) = (rates(x + step, u) - rates(x - step, u)) / (2.0 * dh);
  }
  for (int i = 0; i < 2; ++i) {
    const Eigen::Vector2d step = dq * Eigen::Vector2d::Unit(i);
    j.b.col(i) = (rates(x, u + step) - rates(x, u - step)) / (2.0 * dq);
  }
  return j;
}

TEST(TankModel, LinearisationMatchesCentralDifferences) {
  const Model model(Parameters{}, kSubsteps);
  const Pumps q{3e-5, 4e-5};
  // The operating point, Ding's point, both pipes reversed, and T1-T3 inside the linear zone
  // (the differences stay inside it).
  for (const Levels& h : {Levels{0.5, 0.3, 0.4022}, Levels{0.45, 0.15, 0.30},
                          Levels{0.2, 0.1, 0.35}, Levels{0.40003, 0.3, 0.4}}) {
    for (const Faults& f : {Faults{}, MixedFaults()}) {
      SCOPED_TRACE("h = (" + std::to_string(h.h1) + ", " + std::to_string(h.h2) + ", " +
                   std::to_string(h.h3) + ")");
      const Jacobian j = model.Linearise(h, f);
      const Jacobian want = Differences(model, h, q, f);
      const double scale = want.a.cwiseAbs().maxCoeff();
      for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) EXPECT_NEAR(j.a(r, c), want.a(r, c), 1e-8 * scale);
        for (int c = 0; c < 2; ++c) EXPECT_NEAR(j.b(r, c), want.b(r, c), 1e-8 * want.b.maxCoeff());
      }
    }
  }
}

TEST(TankModel, LinearisationReproducesDingsTextbookModel) {
  // Ding's A at (0.45, 0.15, 0.30) m, to the four decimals printed (1/s); his B is 1/154 cm^-2
  // = 0.0065 on the pump entries, in cm because his model works in cm and cm^3/s.
  const Model model(Parameters{}, kSubsteps);
  const Levels h{0.45, 0.15, 0.30};
  const Jacobian j = model.Linearise(h);
  Eigen::Matrix3d a;
  a << -0.0085, 0.0, 0.0085,  //
      0.0, -0.0195, 0.0084,   //
      0.0085, 0.0084, -0.0169;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(j.a(r, c), a(r, c), 0.5e-4) << r << ", " << c;
  }
  EXPECT_NEAR(j.b(0, 0) * 1e-4, 0.0065, 0.5e-4);
  EXPECT_NEAR(j.b(1, 1) * 1e-4, 0.0065, 0.5e-4);
  EXPECT_EQ(j.b(0, 1), 0.0);
  EXPECT_EQ(j.b(2, 0), 0.0);
  // His fault directions: a leak of 1 cm^2 effective area adds -0.0214, -0.0371, -0.0262 to the
  // diagonal of T1, T2, T3; the outflow coefficient of T2 changed by the fraction theta adds
  // theta times -0.0111 to T2's (a clog is theta = -rho). These hold to one unit in the last
  // digit: the third is sqrt(2 g) / (2 A sqrt(h3)) = -0.02626 cut, not rounded, to four places.
  const double cm2 = 1e-4;
  Faults leak1, leak2, leak3, clog;
  leak1.leak1 = cm2;
  leak2.leak2 = cm2;
  leak3.leak3 = cm2;
  clog.clog20 = 0.2;
  EXPECT_NEAR(model.Linearise(h, leak1).a(0, 0) - j.a(0, 0), -0.0214, 1e-4);
  EXPECT_NEAR(model.Linearise(h, leak2).a(1, 1) - j.a(1, 1), -0.0371, 1e-4);
  EXPECT_NEAR(model.Linearise(h, leak3).a(2, 2) - j.a(2, 2), -0.0262, 1e-4);
  EXPECT_NEAR((model.Linearise(h, clog).a(1, 1) - j.a(1, 1)) / -0.2, -0.0111, 1e-4);
}

TEST(TankModel, StepMatchesAnIntegrationWithAHundredTimesSmallerStep) {
  // 300 s with the pumps changed every 100 s, from levels where T3 fills T1 through the reversed
  // pipe: with pump 1 off, h1 rises to meet h3, which T2 keeps draining, so the difference passes
  // through zero and the linear zone at about 65 s; then pump 1 nearly full, then moderate.
  // Against the mass balances written out above, integrated by RK4 at 1 ms.
  const Parameters p;
  const Model model(p, kSubsteps);
  ASSERT_EQ(model.step(), 0.1);
  const Faults f = MixedFaults();
  const Pumps phases[] = {{0.0, 2e-5}, {9e-5, 0.0}, {3e-5, 5e-5}};
  Levels x{0.10, 0.25, 0.40};
  Levels fine = x;
  constexpr double dt = 1e-3;
  const auto moved = [](const Levels& h, const Levels& d, double s) {
    return Levels{h.h1 + s * d.h1, h.h2 + s * d.h2, h.h3 + s * d.h3};
  };
  double worst = 0.0, before_crossing = 0.0;
  bool reversed = false, forward = false;
  for (int second = 0; second < 300; ++second) {
    const Pumps q = phases[second / 100];
    for (int s = 0; s < kSubsteps; ++s) model.Step(x, q, f);
    for (int s = 0; s < 1000; ++s) {
      const Levels k1 = HandDerivative(p, fine, q, f);
      const Levels k2 = HandDerivative(p, moved(fine, k1, dt / 2), q, f);
      const Levels k3 = HandDerivative(p, moved(fine, k2, dt / 2), q, f);
      const Levels k4 = HandDerivative(p, moved(fine, k3, dt), q, f);
      fine.h1 += dt / 6 * (k1.h1 + 2 * k2.h1 + 2 * k3.h1 + k4.h1);
      fine.h2 += dt / 6 * (k1.h2 + 2 * k2.h2 + 2 * k3.h2 + k4.h2);
      fine.h3 += dt / 6 * (k1.h3 + 2 * k2.h3 + 2 * k3.h3 + k4.h3);
    }
    ASSERT_GT(std::min({fine.h1, fine.h2, fine.h3}), 0.0);  // the hand balances hold inside
    ASSERT_LT(std::max({fine.h1, fine.h2, fine.h3}), p.h_max);
    reversed |= fine.h3 > fine.h1;
    forward |= fine.h1 > fine.h3;
    worst = std::max(
        {worst, std::abs(x.h1 - fine.h1), std::abs(x.h2 - fine.h2), std::abs(x.h3 - fine.h3)});
    if (!forward) before_crossing = worst;
  }
  EXPECT_TRUE(reversed && forward);
  // On smooth flows RK4's error at 0.1 s, against time constants of 30 s and more, is of the
  // order of rounding. Where a flow's level difference crosses zero, its slope jumps by a factor
  // of 2 at the edges of the linear zone, and RK4 loses its order for the steps across them: the
  // difference grows to some 5e-8 m there (some 3e-7 m without the zone) and stays.
  EXPECT_LT(before_crossing, 1e-10);
  EXPECT_LT(worst, 1e-7);
}

TEST(TankModel, LevelsStayWithinTheTanks) {
  const Parameters p;
  const Model model(p, kSubsteps);
  const auto inside = [&](const Levels& h) {
    return h.h1 >= 0.0 && h.h1 <= p.h_max && h.h2 >= 0.0 && h.h2 <= p.h_max && h.h3 >= 0.0 &&
           h.h3 <= p.h_max;
  };
  // Both pumps full with T2's outlet blocked: every tank fills to the rim and stays there.
  Faults blocked;
  blocked.clog20 = 1.0;
  Levels h{0.5, 0.3, 0.4};
  for (int k = 0; k < 20000; ++k) {
    model.Step(h, {p.q_max, p.q_max}, blocked);
    ASSERT_TRUE(inside(h)) << "step " << k;
  }
  ExpectLevelsNear(h, {p.h_max, p.h_max, p.h_max}, 1e-6);
  EXPECT_EQ(h.h1, p.h_max);
  // Pumps off and large leaks in every tank: they empty and stop at 0.
  Faults leaks;
  leaks.leak1 = leaks.leak2 = leaks.leak3 = 3e-5;
  for (int k = 0; k < 20000; ++k) {
    model.Step(h, {}, leaks);
    ASSERT_TRUE(inside(h)) << "step " << k;
  }
  ExpectLevelsNear(h, {}, 1e-6);
  // Random commands, beyond the pump limits too, and random faults, changed every 5 s.
  std::mt19937_64 random(20240611);
  std::uniform_real_distribution<double> command(-0.5 * p.q_max, 2.0 * p.q_max);
  std::uniform_real_distribution<double> fraction(0.0, 1.0);
  Pumps q;
  Faults f;
  for (int k = 0; k < 200000; ++k) {
    if (k % 50 == 0) {
      q = {command(random), command(random)};
      f.leak1 = 3e-5 * fraction(random);
      f.leak3 = 3e-5 * fraction(random);
      f.clog13 = fraction(random);
      f.clog20 = fraction(random);
      f.pump_loss2 = fraction(random);
    }
    model.Step(h, q, f);
    ASSERT_TRUE(inside(h)) << "step " << k;
  }
}

TEST(TankModel, StepStopsLevelsAtTheBottomAndTheRim) {
  // One 1-s RK4 step would take levels past the limits: below 0 for nearly empty tanks with
  // large leaks (its stages overshoot where the outflow stops), above h_max for nearly full
  // tanks with both pumps full and T2's outlet blocked.
  const Parameters p;
  const Model coarse(p, 1);
  Faults leaks;
  leaks.leak1 = leaks.leak2 = leaks.leak3 = 1e-3;
  Levels h{1e-3, 1e-3, 1e-3};
  coarse.Step(h, {}, leaks);
  ExpectLevelsNear(h, {}, 0.0);
  Faults blocked;
  blocked.clog20 = 1.0;
  h = {p.h_max - 1e-3, p.h_max - 1e-3, 0.5};
  coarse.Step(h, {p.q_max, p.q_max}, blocked);
  EXPECT_EQ(h.h1, p.h_max);
  EXPECT_EQ(h.h2, p.h_max);
  EXPECT_LT(h.h3, p.h_max);
}

// One closed-loop run of the preset from its operating point, without noise; `fault` is
// present from t = 500 s. The levels and commands at 4000 s minus those before the fault, the
// largest departure of each level from its value before the fault (read at the 1-s ticks), and
// whether a pump reached a limit.
struct Response {
  Levels change, peak;
  Pumps command_change;
  bool saturated = false;
  Levels final_levels;
};

Response ClosedLoop(const Faults& fault) {
  const Model model(Parameters{}, kSubsteps);
  const Parameters& p = model.parameters();
  const Equilibrium e = model.EquilibriumAt(p.h1_set, p.h2_set);
  const SetPoints r{p.h1_set, p.h2_set};
  State x{e.h};
  Response out;
  Pumps q;
  for (int k = 0; k < 4000; ++k) {
    const double t = k * p.controller_period;
    const Faults f = t >= 500.0 ? fault : Faults{};
    q = model.Control(x, Model::Sense(x.h, f), r);
    out.saturated |= q.q1 <= 0.0 || q.q1 >= p.q_max || q.q2 <= 0.0 || q.q2 >= p.q_max;
    for (int s = 0; s < kSubsteps; ++s) model.Step(x.h, q, f);
    out.peak.h1 = std::max(out.peak.h1, std::abs(x.h.h1 - e.h.h1));
    out.peak.h2 = std::max(out.peak.h2, std::abs(x.h.h2 - e.h.h2));
    out.peak.h3 = std::max(out.peak.h3, std::abs(x.h.h3 - e.h.h3));
  }
  out.change = {x.h.h1 - e.h.h1, x.h.h2 - e.h.h2, x.h.h3 - e.h.h3};
  out.command_change = {q.q1 - e.q.q1, q.q2 - e.q.q2};
  out.final_levels = x.h;
  return out;
}

// A value of the table below and the unit of its last printed digit; unit 0 marks an exact
// zero (integral action leaves no offset), not a rounded one.
struct Printed {
  double value, unit;
};

// How far a steady state may lie from the table. The steady states depend only on the mass
// balances, not on the controller's timing or the integrator, so the printed value must hold
// to its rounding: half a unit in its last digit. The exact zeros must hold to what remains of
// the transient after 3500 s of closed-loop time constants under a minute: 1e-9 m and
// 1e-13 m^3/s.
void ExpectSteady(double got, const Printed& want, double zero, const std::string& what) {
  const double tolerance = want.unit == 0.0 ? zero : 0.5 * want.unit;
  EXPECT_NEAR(got, want.value, tolerance) << what;
}

// How far a transient peak may lie from the table: its rounding plus 5 %. The peaks depend on
// when within a 1-s tick the controller reads the levels and acts, which the separate
// simulation does not state; reading them one tick late moves every peak of the table by 1 to 2 %.
void ExpectPeak(double got, const Printed& want, const std::string& what) {
  EXPECT_NEAR(got, want.value, 0.5 * want.unit + 0.05 * want.value) << what;
}

struct ProcessFault {
  const char* name;
  Faults fault;
  Printed dh1, dh2, dh3, dq1, dq2, peak1, peak2, peak3;
};

Faults Leak(double a1, double a2, double a3) {
  Faults f;
  f.leak1 = a1;
  f.leak2 = a2;
  f.leak3 = a3;
  return f;
}

Faults Clog(double rho13, double rho32, double rho20) {
  Faults f;
  f.clog13 = rho13;
  f.clog32 = rho32;
  f.clog20 = rho20;
  return f;
}

Faults PumpLoss(double gamma1, double gamma2) {
  Faults f;
  f.pump_loss1 = gamma1;
  f.pump_loss2 = gamma2;
  return f;
}

// The separate simulation of abrupt faults in closed loop (preset, no noise, fault from 500 s):
// steady changes of h1, h2, h3 (m) and of the commands Q1, Q2 (m^3/s), and the peaks of |dh1|,
// |dh2|, |dh3| (m).
const std::vector<ProcessFault>& SeparateSimulationTable() {
  constexpr Printed z{0.0, 0.0};
  constexpr double u3 = 1e-3, u4 = 1e-4, u7 = 1e-7;
  // clang-format off
  static const std::vector<ProcessFault> table = {
      {"leak T1 2e-6 m^2", Leak(2e-6, 0, 0), z, z, z, {6.3e-6, u7}, z,
       {0.0069, u4}, {0.0004, u4}, {0.0027, u4}},
      {"leak T1 5e-6 m^2", Leak(5e-6, 0, 0), z, z, z, {1.57e-5, u7}, z,
       {0.017, u3}, {0.0009, u4}, {0.0067, u4}},
      {"leak T1 1e-5 m^2", Leak(1e-5, 0, 0), z, z, z, {3.13e-5, u7}, z,
       {0.034, u3}, {0.0018, u4}, {0.013, u3}},
      {"leak T2 5e-6 m^2", Leak(0, 5e-6, 0), z, z, z, z, {1.21e-5, u7},
       {0.0007, u4}, {0.012, u3}, {0.0043, u4}},
      {"leak T3 5e-6 m^2", Leak(0, 0, 5e-6), z, z, {-0.041, u3}, {6.1e-6, u7}, {7.2e-6, u7},
       {0.0054, u4}, {0.0054, u4}, {0.044, u3}},
      {"clog 13 0.3", Clog(0.3, 0, 0), z, z, {-0.0345, u4}, {-5.9e-6, u7}, {5.9e-6, u7},
       {0.0094, u4}, {0.0036, u4}, {0.036, u3}},
      {"clog 32 0.3", Clog(0, 0.3, 0), z, z, {0.034, u3}, {-6.1e-6, u7}, {6.1e-6, u7},
       {0.0043, u4}, {0.0084, u4}, {0.035, u3}},
      {"clog outflow 0.2", Clog(0, 0, 0.2), z, z, z, z, {-1.46e-5, u7},
       {0.0009, u4}, {0.015, u3}, {0.0055, u4}},
      {"pump 1 0.2", PumpLoss(0.2, 0), z, z, z, {8.0e-6, u7}, z,
       {0.0083, u4}, {0.0004, u4}, {0.0033, u4}},
      {"pump 2 0.2", PumpLoss(0, 0.2), z, z, z, z, {1.02e-5, u7},
       {0.0005, u4}, {0.0094, u4}, {0.0036, u4}},
  };
  // clang-format on
  return table;
}

TEST(TankModel, ClosedLoopFaultResponsesMatchTheSeparateSimulation) {
  for (const ProcessFault& c : SeparateSimulationTable()) {
    SCOPED_TRACE(c.name);
    const Response r = ClosedLoop(c.fault);
    ExpectSteady(r.change.h1, c.dh1, 1e-9, "dh1");
    ExpectSteady(r.change.h2, c.dh2, 1e-9, "dh2");
    ExpectSteady(r.change.h3, c.dh3, 1e-9, "dh3");
    ExpectSteady(r.command_change.q1, c.dq1, 1e-13, "dQ1");
    ExpectSteady(r.command_change.q2, c.dq2, 1e-13, "dQ2");
    ExpectPeak(r.peak.h1, c.peak1, "peak h1");
    ExpectPeak(r.peak.h2, c.peak2, "peak h2");
    ExpectPeak(r.peak.h3, c.peak3, "peak h3");
    EXPECT_FALSE(r.saturated);  // no run of the separate simulation reached a pump limit either
  }
}

TEST(TankModel, ClosedLoopFollowsABiasedSensorOfT1) {
  // The loop holds the measured h1 at its set-point, so the true level falls by the bias, and
  // h3 by its share of it.
  Faults f;
  f.bias1 = 0.01;
  const Response r = ClosedLoop(f);
  ExpectSteady(r.change.h1, {-0.010, 1e-3}, 0.0, "dh1");
  ExpectSteady(r.change.h2, {0.0, 0.0}, 1e-9, "dh2");
  ExpectSteady(r.change.h3, {-0.005, 1e-3}, 0.0, "dh3");
  ExpectSteady(r.command_change.q1, {-8e-7, 1e-7}, 0.0, "dQ1");
  ExpectSteady(r.command_change.q2, {8e-7, 1e-7}, 0.0, "dQ2");
}

TEST(TankModel, ABiasedSensorOfT3LeavesTheLoopAlone) {
  // No loop reads h3: the plant runs exactly as without the fault.
  Faults f;
  f.bias3 = 0.01;
  const Response faulty = ClosedLoop(f);
  const Response healthy = ClosedLoop({});
  EXPECT_EQ(faulty.final_levels.h1, healthy.final_levels.h1);
  EXPECT_EQ(faulty.final_levels.h2, healthy.final_levels.h2);
  EXPECT_EQ(faulty.final_levels.h3, healthy.final_levels.h3);
  EXPECT_EQ(faulty.command_change.q1, healthy.command_change.q1);
  EXPECT_EQ(faulty.command_change.q2, healthy.command_change.q2);
}

// A +5 cm set-point step on one loop at t = 100 s: the time to 63 % of the step, the peak and
// its time, the time after which the level stays within 1 mm of the new set-point, and the
// largest departure of the other controlled level (levels read at the 1-s ticks).
struct StepResponse {
  double rise, peak, peak_time, settle, other;
};

StepResponse SetPointStep(bool tank1) {
  const Model model(Parameters{}, kSubsteps);
  const Parameters& p = model.parameters();
  const Equilibrium e = model.EquilibriumAt(p.h1_set, p.h2_set);
  State x{e.h};
  StepResponse out{-1.0, 0.0, 0.0, 0.0, 0.0};
  constexpr double kStep = 0.05;
  for (int k = 0; k < 1500; ++k) {
    const double t = k * p.controller_period;
    SetPoints r{p.h1_set, p.h2_set};
    if (t >= 100.0) (tank1 ? r.h1 : r.h2) += kStep;
    const Pumps q = model.Control(x, Model::Sense(x.h, {}), r);
    for (int s = 0; s < kSubsteps; ++s) model.Step(x.h, q, {});
    const double since = t + p.controller_period - 100.0;  // the levels are those at t + 1 s
    const double rise = tank1 ? x.h.h1 - e.h.h1 : x.h.h2 - e.h.h2;
    const double other = tank1 ? x.h.h2 - e.h.h2 : x.h.h1 - e.h.h1;
    if (out.rise < 0.0 && rise >= 0.63 * kStep) out.rise = since;
    if (rise > out.peak) {
      out.peak = rise;
      out.peak_time = since;
    }
    if (since > 0.0 && std::abs(rise - kStep) > 1e-3) out.settle = since;
    out.other = std::max(out.other, std::abs(other));
  }
  return out;
}

TEST(TankModel, SetPointStepsMatchTheSeparateSimulation) {
  // The separate simulation's figures for +5 cm steps: 63 % after 26 s, a peak of 5.58 cm at
  // 117 s and within 1 mm after about 255 s on h1, with h2 moved by at most 2.7 mm; within 1 mm
  // after about 240 s on h2. It gives times in whole seconds without saying whether a level is
  // stamped with the tick that reads it or the one before, so they hold to one tick and its
  // rounding (1.5 s), the approximate settling times to 5 s. The overshoot of 5.8 mm and the
  // departure of h2 are transients like the peaks of the fault table, and hold to the same rule.
  const StepResponse one = SetPointStep(true);
  EXPECT_NEAR(one.rise, 26.0, 1.5);
  ExpectPeak(one.peak - 0.05, {0.0058, 1e-4}, "overshoot of h1");
  EXPECT_NEAR(one.peak_time, 117.0, 1.5);
  EXPECT_NEAR(one.settle, 255.0, 5.0);
  ExpectPeak(one.other, {0.0027, 1e-4}, "departure of h2");
  const StepResponse two = SetPointStep(false);
  EXPECT_NEAR(two.settle, 240.0, 5.0);
}

TEST(TankModel, ControlStartsAtTheFeedforwardWithoutABump) {
  const Model model(Parameters{}, kSubsteps);
  const Parameters& p = model.parameters();
  State x{model.EquilibriumAt(p.h1_set, p.h2_set).h};
  const Pumps q = model.Control(x, x.h, {p.h1_set, p.h2_set});
  EXPECT_EQ(q.q1, model.feedforward().q1);
  EXPECT_EQ(q.q2, model.feedforward().q2);
  EXPECT_EQ(x.integral1, 0.0);
  EXPECT_EQ(x.integral2, 0.0);
}

TEST(TankModel, ControlIsAPiLawThatStopsIntegratingAtAPumpLimit) {
  Parameters p;
  p.controller_period = 0.5;  // not 1, so that the period shows in the sums
  const Model model(p, kSubsteps);
  const Pumps ff = model.feedforward();
  const SetPoints r{0.5, 0.3};
  // Within the limits: the sum grows by e T and the command is Q0 + k_p (e + I / t_i).
  State x;
  x.integral1 = 0.2;
  x.integral2 = -0.1;
  Pumps q = model.Control(x, {0.49, 0.302, 0.0}, r);
  EXPECT_NEAR(x.integral1, 0.2 + 0.01 * 0.5, 1e-15);
  EXPECT_NEAR(x.integral2, -0.1 - 0.002 * 0.5, 1e-15);
  EXPECT_NEAR(q.q1, ff.q1 + 5e-4 * (0.01 + 0.205 / 60.0), 1e-18);
  EXPECT_NEAR(q.q2, ff.q2 + 5e-4 * (-0.002 - 0.101 / 60.0), 1e-18);
  // Far below the set-point of T1 and above that of T2: the commands sit at q_max and 0, and
  // errors that would drive them further leave the sums alone.
  x.integral1 = 5.0;
  x.integral2 = -5.0;
  q = model.Control(x, {0.3, 0.4, 0.0}, r);
  EXPECT_EQ(q.q1, p.q_max);
  EXPECT_EQ(q.q2, 0.0);
  EXPECT_EQ(x.integral1, 5.0);
  EXPECT_EQ(x.integral2, -5.0);
  // Errors of the other sign bring the commands back from the limits: the sums move again.
  q = model.Control(x, {0.52, 0.29, 0.0}, r);
  EXPECT_NEAR(x.integral1, 5.0 - 0.02 * 0.5, 1e-15);
  EXPECT_NEAR(x.integral2, -5.0 + 0.01 * 0.5, 1e-15);
}

// Pump 1 loses 80 % of its flow from 200 s to 1200 s: even at q_max it cannot hold h1, which
// falls while the command stays at q_max. Runs 2500 s with the model's controller, or with loop 1
// replaced by the same PI without the stop (loop 2 unchanged). The highest h1 after the pump
// recovers; the ticks at which the model's loop 1 sat at q_max with h1 below its set-point, and
// how many of them left its sum unchanged.
struct Windup {
  double highest = 0.0;
  int saturated = 0, frozen = 0;
};

Windup PumpLossBeyondReach(bool plain) {
  const Model model(Parameters{}, kSubsteps);
  const Parameters& p = model.parameters();
  const SetPoints r{p.h1_set, p.h2_set};
  State x{model.EquilibriumAt(p.h1_set, p.h2_set).h};
  Faults loss;
  loss.pump_loss1 = 0.8;
  Windup out;
  double plain_sum = 0.0;
  for (int k = 0; k < 2500; ++k) {
    const double t = k * p.controller_period;
    const Faults f = t >= 200.0 && t < 1200.0 ? loss : Faults{};
    const Levels y = Model::Sense(x.h, f);
    const double before = x.integral1;
    Pumps q = model.Control(x, y, r);
    if (q.q1 == p.q_max && y.h1 < r.h1) {
      ++out.saturated;
      out.frozen += x.integral1 == before;
    }
    if (plain) {
      const double e = r.h1 - y.h1;
      plain_sum += e * p.controller_period;
      q.q1 = std::clamp(model.feedforward().q1 + p.k_p * (e + plain_sum / p.t_i), 0.0, p.q_max);
    }
    for (int s = 0; s < kSubsteps; ++s) model.Step(x.h, q, f);
    if (t >= 1200.0) out.highest = std::max(out.highest, x.h.h1);
  }
  return out;
}

TEST(TankModel, IntegratorStopsGrowingWhileAPumpIsSaturated) {
  const Parameters p;
  const Windup stopped = PumpLossBeyondReach(false);
  // Saturated for most of the 1000 s of the fault, the sum unchanged at every such tick.
  EXPECT_GT(stopped.saturated, 900);
  EXPECT_EQ(stopped.frozen, stopped.saturated);
  // Without the stop the sum winds up by ~0.1 m s per tick, and once the pump recovers it
  // holds the command at q_max until T1 spills over; with it h1 overshoots by a few cm.
  EXPECT_EQ(PumpLossBeyondReach(true).highest, p.h_max);
  EXPECT_LT(stopped.highest, p.h1_set + 0.05);
}

TEST(TankModel, SenseAddsTheBiases) {
  Faults f;
  f.bias1 = 0.01;
  f.bias3 = -0.02;
  const Levels h{0.5, 0.3, 0.4};
  ExpectLevelsNear(Model::Sense(h, f), {0.51, 0.3, 0.38}, 1e-15);
  ExpectLevelsNear(Model::Sense(h, {}), h, 0.0);
}

}  // namespace
}  // namespace fdi::three_tank
