#include "tank_model.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

namespace fdi::three_tank {

namespace {

// A number for a message, in six significant digits: 4.78e-05, 0.5.
std::string Text(double v) {
  std::ostringstream out;
  out << v;
  return out.str();
}

}  // namespace

Model::Model(const Parameters& p, int substeps)
    : p_(p),
      h_(p.controller_period / substeps),
      half_(0.5 * h_),
      sixth_(h_ / 6.0),
      root_2g_(std::sqrt(2.0 * p.gravity)),
      k13_(p.az13 * p.pipe_area * root_2g_),
      k32_(p.az32 * p.pipe_area * root_2g_),
      k20_(p.az20 * p.pipe_area * root_2g_),
      inverse_area_(1.0 / p.area),
      inverse_root_zone_(1.0 / std::sqrt(p.linear_zone)) {
  if (substeps < 1) throw std::invalid_argument("substeps must be at least 1");
  const Equilibrium e = EquilibriumAt(p.h1_set, p.h2_set);
  if (!e.reachable) {
    throw std::invalid_argument(
        "the pumps cannot hold the operating point h1_set = " + Text(p.h1_set) +
        " m, h2_set = " + Text(p.h2_set) + " m: it needs Q1 = " + Text(e.q.q1) +
        " and Q2 = " + Text(e.q.q2) + " m^3/s, outside [0, " + Text(p.q_max) + "]");
  }
  feedforward_ = e.q;
}

double Model::Root(double d) const {
  const double a = std::abs(d);
  return a >= p_.linear_zone ? std::copysign(std::sqrt(a), d) : d * inverse_root_zone_;
}

double Model::RootSlope(double d) const {
  const double a = std::abs(d);
  return a >= p_.linear_zone ? 0.5 / std::sqrt(a) : inverse_root_zone_;
}

Flows Model::FlowsAt(const Levels& h, const Pumps& q, const Faults& f) const {
  // Torricelli: the flow through an opening grows with the square root of the level difference
  // across it, and through the pipes it reverses with that difference. The outlet and the leaks
  // discharge at the bottom into free air, so only a tank's own level (never negative) drives
  // them.
  const auto outlet = [&](double level) { return Root(std::max(level, 0.0)); };
  return {(1.0 - f.pump_loss1) * std::clamp(q.q1, 0.0, p_.q_max),
          (1.0 - f.pump_loss2) * std::clamp(q.q2, 0.0, p_.q_max),
          (1.0 - f.clog13) * k13_ * Root(h.h1 - h.h3),
          (1.0 - f.clog32) * k32_ * Root(h.h3 - h.h2),
          (1.0 - f.clog20) * k20_ * outlet(h.h2),
          f.leak1 * root_2g_ * outlet(h.h1),
          f.leak2 * root_2g_ * outlet(h.h2),
          f.leak3 * root_2g_ * outlet(h.h3)};
}

Levels Model::Derivative(const Levels& h, const Pumps& q, const Faults& f) const {
  // A dh/dt = inflow - outflow for each tank. A full tank spills over its rim instead of rising.
  // An empty one needs no such limit: its outlet and leak stop, and its pipes can only bring
  // water in.
  const Flows w = FlowsAt(h, q, f);
  const auto spilled = [&](double level, double rate) {
    return level >= p_.h_max && rate > 0.0 ? 0.0 : rate;
  };
  return {spilled(h.h1, (w.pump1 - w.q13 - w.leak1) * inverse_area_),
          spilled(h.h2, (w.pump2 + w.q32 - w.q20 - w.leak2) * inverse_area_),
          spilled(h.h3, (w.q13 - w.q32 - w.leak3) * inverse_area_)};
}

void Model::Step(Levels& h, const Pumps& q, const Faults& f) const {
  const auto moved = [](const Levels& x, const Levels& rate, double dt) {
    return Levels{x.h1 + dt * rate.h1, x.h2 + dt * rate.h2, x.h3 + dt * rate.h3};
  };
  const Levels k1 = Derivative(h, q, f);
  const Levels k2 = Derivative(moved(h, k1, half_), q, f);
  const Levels k3 = Derivative(moved(h, k2, half_), q, f);
  const Levels k4 = Derivative(moved(h, k3, h_), q, f);
  h.h1 = std::clamp(h.h1 + sixth_ * (k1.h1 + 2.0 * (k2.h1 + k3.h1) + k4.h1), 0.0, p_.h_max);
  h.h2 = std::clamp(h.h2 + sixth_ * (k1.h2 + 2.0 * (k2.h2 + k3.h2) + k4.h2), 0.0, p_.h_max);
  h.h3 = std::clamp(h.h3 + sixth_ * (k1.h3 + 2.0 * (k2.h3 + k3.h3) + k4.h3), 0.0, p_.h_max);
}

Jacobian Model::Linearise(const Levels& h, const Faults& f) const {
  // Each flow's slope with respect to the level difference across it, m^2/s; an outlet's is 0
  // below an empty tank, where its flow stays 0.
  const auto outlet = [&](double level) { return level >= 0.0 ? RootSlope(level) : 0.0; };
  const double g13 = (1.0 - f.clog13) * k13_ * RootSlope(h.h1 - h.h3);
  const double g32 = (1.0 - f.clog32) * k32_ * RootSlope(h.h3 - h.h2);
  const double g20 = (1.0 - f.clog20) * k20_ * outlet(h.h2);
  const double l1 = f.leak1 * root_2g_ * outlet(h.h1);
  const double l2 = f.leak2 * root_2g_ * outlet(h.h2);
  const double l3 = f.leak3 * root_2g_ * outlet(h.h3);
  Jacobian j;
  j.a << -(g13 + l1), 0.0, g13,     //
      0.0, -(g32 + g20 + l2), g32,  //
      g13, g32, -(g13 + g32 + l3);
  j.a *= inverse_area_;
  j.b << (1.0 - f.pump_loss1) * inverse_area_, 0.0,  //
      0.0, (1.0 - f.pump_loss2) * inverse_area_,     //
      0.0, 0.0;
  return j;
}

Equilibrium Model::EquilibriumAt(double h1, double h2, const Faults& f) const {
  if (!(h1 >= 0.0 && h1 <= p_.h_max && h2 >= 0.0 && h2 <= p_.h_max)) {
    throw std::invalid_argument("an equilibrium needs levels h1 = " + Text(h1) + " m and h2 = " +
                                Text(h2) + " m within [0, " + Text(p_.h_max) + "] m");
  }
  // T3's net inflow Q13 - Q32 - leak falls strictly as h3 rises; it is >= 0 at h3 = 0 and <= 0
  // at h3 = h_max, so one root lies between, found by bisection to double precision. (With both
  // pipes blocked and no leak, T3 rests at any level: the bisection returns 0.)
  const Pumps off;
  double lo = 0.0, hi = p_.h_max;
  for (int i = 0; i < 200 && hi - lo > 1e-16; ++i) {
    const double mid = 0.5 * (lo + hi);
    const Flows w = FlowsAt({h1, h2, mid}, off, f);
    (w.q13 - w.q32 - w.leak3 > 0.0 ? lo : hi) = mid;
  }
  Equilibrium e;
  e.h = {h1, h2, 0.5 * (lo + hi)};
  // The pumps make up what leaves T1 and T2; a pump that loses gamma of its flow needs the
  // command 1 / (1 - gamma) times larger (infinite for a dead pump that must deliver).
  const Flows w = FlowsAt(e.h, off, f);
  const auto command = [](double delivered, double loss) {
    return delivered == 0.0 ? 0.0 : delivered / (1.0 - loss);
  };
  e.q = {command(w.q13 + w.leak1, f.pump_loss1), command(w.q20 + w.leak2 - w.q32, f.pump_loss2)};
  e.reachable = e.q.q1 >= 0.0 && e.q.q1 <= p_.q_max && e.q.q2 >= 0.0 && e.q.q2 <= p_.q_max;
  return e;
}

Pumps Model::Control(State& x, const Levels& y, const SetPoints& r) const {
  const auto loop = [&](double& integral, double error, double feedforward) {
    const double sum = integral + error * p_.controller_period;
    const double unlimited = feedforward + p_.k_p * (error + sum / p_.t_i);
    const bool winds_up = (unlimited > p_.q_max && error > 0.0) || (unlimited < 0.0 && error < 0.0);
    if (!winds_up) integral = sum;
    return std::clamp(feedforward + p_.k_p * (error + integral / p_.t_i), 0.0, p_.q_max);
  };
  const double q1 = loop(x.integral1, r.h1 - y.h1, feedforward_.q1);
  const double q2 = loop(x.integral2, r.h2 - y.h2, feedforward_.q2);
  return {q1, q2};
}

}  // namespace fdi::three_tank
